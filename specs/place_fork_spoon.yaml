# Place fork_spoon (VLBiMan++ rearrangement, platform P2): a fork lies on the right arm's side,
# a spoon on the left arm's, each handle pointing at its arm; both arms take theirs by the
# handle at once, then in turn lay them side by side and parallel on the green mat at the
# table's centre. One recorded demo: place_fork_spoon_demo.npz (record it again with
# `vlbc demo record place_fork_spoon --robot p2 -o specs/place_fork_spoon_demo.npz`).
# The spoon and its grasp are handover's (there the right arm's, here the left's); the mat is
# place_bottle_mug's.
version: 1
task: place_fork_spoon
description: Lay the fork and the spoon side by side and parallel on the mat.
robot: p2
demo: place_fork_spoon_demo.npz
include:
  handover: handover.yaml
  bottle_mug: place_bottle_mug.yaml
objects:
  - name: fork
    prompt: the fork
    kind: rigid
    anchor: centroid
    orientation: true         # Alg. 1: the long handle gives the fork a direction (front = narrow end)
  - use: handover.spoon       # Alg. 1 likewise
  - use: bottle_mug.mat       # round: position only (the goal's yaw is the world's)
skills:
  # The right arm first rises 3 cm from its home, from where the mat lies: the mat is seen
  # first while both arms are at home (its size, kept for the episode, is then clean).
  - {name: ready_right, arm: right, type: state_conditioned, object: mat}
  # Until each arm holds its tool, its motions depend on where and how the tool lies.
  - {name: approach_fork, arm: right, type: state_conditioned, object: fork}
  - {use: handover.approach_spoon, arm: left}
  - {name: grasp_fork, arm: right, type: state_conditioned, object: fork}
  - {use: handover.grasp_spoon, arm: left}
  - {name: lift_fork, arm: right, type: state_conditioned, object: fork}
  - {use: handover.lift_spoon, arm: left}
  # Held with the demonstrated grasps: laid on the mat (one straight move; the gripper opens at
  # its end) where the mat lies, first the fork, then, once the right hand is clear, the spoon.
  - {name: place_fork, arm: right, type: state_conditioned, object: mat}
  # Withdrawals: straight up from where the mat lies (the tool's own anchor, seen under the open
  # hand, turns its yaw half round at times, and the hand with it).
  - {name: withdraw_right, arm: right, type: state_conditioned, object: mat}
  - {name: place_spoon, arm: left, type: state_conditioned, object: mat, after: withdraw_right}
  - {name: withdraw_left, arm: left, type: state_conditioned, object: mat}
tolerances:
  reobserve_m: 0.010
  geometry_m: 0.010
interpolation_n: 6
compensation:
  base_m: 0.02
  z_m: 0.01
