# Handover (VLBiMan++ Table B, platform P1): the right arm picks up the spoon, hands it
# to the left arm over the table centre, and the left arm puts it down on the target
# spot on its side. One recorded demo: handover_demo.npz (record it again with
# `vlbc demo record handover -o specs/handover_demo.npz`).
version: 1
task: handover
description: Hand the spoon from the right gripper to the left and put it down on the left.
robot: p1
demo: handover_demo.npz
objects:
  - name: spoon
    prompt: the spoon
    kind: rigid
    anchor: centroid
    orientation: true       # Alg. 1: the long handle gives the spoon a direction (front = narrow end)
skills:
  # Before and while the right arm takes the spoon, its motions depend on where the spoon lies.
  - {name: approach_spoon, arm: right, type: state_conditioned, object: spoon}
  - {name: grasp_spoon, arm: right, type: state_conditioned, object: spoon}
  - {name: lift_spoon, arm: right, type: state_conditioned, object: spoon}
  # Once held with the demonstrated grasp, the rest is reused as demonstrated.
  - {name: bring_together, arm: both, type: state_invariant, object: spoon}
  - {name: handover, arm: both, type: state_invariant, object: spoon}     # left closes, right opens
  - {name: retreat_right, arm: right, type: state_invariant, object: spoon}
  - {name: carry_spoon, arm: left, type: state_invariant, object: spoon}
  - {name: place_spoon, arm: left, type: state_invariant, object: spoon}
  - {name: withdraw_left, arm: left, type: state_invariant, object: spoon}
tolerances:
  reobserve_m: 0.010
  geometry_m: 0.010
interpolation_n: 6
compensation:
  base_m: 0.02
  z_m: 0.01
