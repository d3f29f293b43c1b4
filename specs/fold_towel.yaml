# Fold the towel (VLBiMan++ deformables, platform P2): a towel lies flat in front of the robot;
# each arm pinches the near corner on its side, carries it over the towel's middle along three
# chords of a half circle, lays it on the far corner on its side and backs off: a half fold.
# One recorded demo: fold_towel_demo.npz (record it again with
# `vlbc demo record fold_towel --robot p2 -o specs/fold_towel_demo.npz`).
# The towel is anchored at its corners (Alg. 2 on its mask: the convex hull's four corners):
# each skill names the corner whose change adapts it (grasp this corner, put it on that one).
version: 1
task: fold_towel
description: Fold the towel in half, bringing its near corners onto its far corners.
robot: p2
demo: fold_towel_demo.npz
objects:
  - name: towel
    prompt: the towel
    kind: deformable
    anchor: corner          # Alg. 2: the four corners of its mask; the yaw of its sides
skills:
  # Until each arm holds its corner, its motions depend on where that corner lies. Neither arm
  # closes before both stand at their corners, nor lifts before both hold theirs: a pinch or a
  # lift moves the towel's outline, and with it the other arm's corner.
  - {name: approach_right, arm: right, type: state_conditioned, object: towel, corner: near_right}
  - {name: approach_left, arm: left, type: state_conditioned, object: towel, corner: near_left}
  - {name: grasp_right, arm: right, type: state_conditioned, object: towel, corner: near_right, after: approach_left}
  - {name: grasp_left, arm: left, type: state_conditioned, object: towel, corner: near_left, after: approach_right}
  # Held by its corner, lifted a little: with the grasped corner's change.
  - {name: lift_right, arm: right, type: state_conditioned, object: towel, corner: near_right, after: grasp_left}
  - {name: lift_left, arm: left, type: state_conditioned, object: towel, corner: near_left, after: grasp_right}
  # Carried over the middle to the far corner: the far corner's change (seen once, after the lift).
  - {name: fold_up_right, arm: right, type: state_conditioned, object: towel, corner: far_right}
  - {name: fold_up_left, arm: left, type: state_conditioned, object: towel, corner: far_left}
  - {name: fold_over_right, arm: right, type: state_conditioned, object: towel, corner: far_right}
  - {name: fold_over_left, arm: left, type: state_conditioned, object: towel, corner: far_left}
  - {name: fold_down_right, arm: right, type: state_conditioned, object: towel, corner: far_right}
  - {name: fold_down_left, arm: left, type: state_conditioned, object: towel, corner: far_left}
  - {name: over_corner_right, arm: right, type: state_conditioned, object: towel, corner: far_right}
  - {name: over_corner_left, arm: left, type: state_conditioned, object: towel, corner: far_left}
  # Laid on the far corner (the grippers open at its end).
  - {name: lay_down_right, arm: right, type: state_conditioned, object: towel, corner: far_right}
  - {name: lay_down_left, arm: left, type: state_conditioned, object: towel, corner: far_left}
  # Back off along the approach.
  - {name: withdraw_right, arm: right, type: state_conditioned, object: towel, corner: far_right}
  - {name: withdraw_left, arm: left, type: state_conditioned, object: towel, corner: far_left}
tolerances:
  reobserve_m: 0.010
  geometry_m: 0.010
interpolation_n: 6
compensation:
  base_m: 0.02
  z_m: 0.01
