# Upright (VLBiMan++ rearrangement, platform P2): a mug lies on its side, its handle up; the
# arm on its side grasps the handle from above, lifts the mug, turns it upright and sets it
# down, its opening up. `arm: either`: the demo is the left arm's; on the right side the
# runtime picks the right arm and mirrors the demo for it. One recorded demo:
# upright_demo.npz (record it again with
# `vlbc demo record upright --robot p2 -o specs/upright_demo.npz`).
version: 1
task: upright
description: Set the lying mug upright, its opening up.
robot: p2
demo: upright_demo.npz
objects:
  - name: mug
    prompt: the red mug
    kind: rigid
    anchor: centroid
    orientation: true       # Alg. 1: lying, its footprint is long (its ends alike: the axis, modulo 180 deg)
skills:
  # Until the arm holds the mug, its motions depend on where and how it lies.
  - {name: approach_mug, arm: either, type: state_conditioned, object: mug}
  - {name: grasp_mug, arm: either, type: state_conditioned, object: mug}
  - {name: lift_mug, arm: either, type: state_conditioned, object: mug}
  # Held by its handle with the demonstrated grasp: turned upright and set down as demonstrated
  # (the set-down opens the gripper at its end). Explicit segments: the detector reads the
  # slowing of the arm where the turned object's weight swings, or where the hand clears it, as
  # keyposes of their own.
  - {name: turn_mug, arm: either, type: state_invariant, object: mug, segment: {start_s: 7.4, end_s: 10.1}}
  - {name: set_down_mug, arm: either, type: state_invariant, object: mug, segment: {start_s: 10.2, end_s: 12.0}}
  - {name: withdraw, arm: either, type: state_invariant, object: mug, segment: {start_s: 12.8, end_s: 14.2}}
tolerances:
  reobserve_m: 0.010
  geometry_m: 0.010
interpolation_n: 6
compensation:
  base_m: 0.02
  z_m: 0.01
