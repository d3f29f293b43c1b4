# Reorient (VLBiMan++ rearrangement, platform P2): a capped bottle lies on its side; the arm
# on its side grasps it from above, lifts it, turns it upright and sets it down on its base.
# `arm: either`: the demo is the right arm's; on the left side the runtime picks the left arm
# and mirrors the demo for it. One recorded demo: reorient_demo.npz (record it again with
# `vlbc demo record reorient --robot p2 -o specs/reorient_demo.npz`).
version: 1
task: reorient
description: Set the lying bottle upright, standing on its base.
robot: p2
demo: reorient_demo.npz
objects:
  - name: bottle
    prompt: the white capped bottle
    kind: rigid
    anchor: centroid
    orientation: true       # Alg. 1: lying, its footprint is long; the narrow cap end is the front
skills:
  # Until the arm holds the bottle, its motions depend on where and how it lies.
  - {name: approach_bottle, arm: either, type: state_conditioned, object: bottle}
  - {name: grasp_bottle, arm: either, type: state_conditioned, object: bottle}
  - {name: lift_bottle, arm: either, type: state_conditioned, object: bottle}
  # Held with the demonstrated grasp: turned upright and set down as demonstrated
  # (the set-down opens the gripper at its end). Explicit segments: the detector reads the
  # slowing of the arm where the turned object's weight swings, or where the hand clears it, as
  # keyposes of their own.
  - {name: turn_bottle, arm: either, type: state_invariant, object: bottle, segment: {start_s: 7.4, end_s: 10.1}}
  - {name: set_down_bottle, arm: either, type: state_invariant, object: bottle, segment: {start_s: 10.2, end_s: 12.0}}
  - {name: withdraw, arm: either, type: state_invariant, object: bottle, segment: {start_s: 12.8, end_s: 14.2}}
tolerances:
  reobserve_m: 0.010
  geometry_m: 0.010
interpolation_n: 6
compensation:
  base_m: 0.02
  z_m: 0.01
