# Reorient + unscrew (VLBiMan++ long-horizon task, platform P1): a capped bottle lies on
# its side; the left arm grasps it from above, stands it up at the unscrew spot and holds
# it, then the right arm unscrews its cap. One recorded demo: reorient_unscrew_demo.npz
# (record it again with `vlbc demo record reorient+unscrew -o specs/reorient_unscrew_demo.npz`).
# The bottle and the skills are unscrew's (include + use); the lying bottle adds
# orientation (Alg. 1) and the reorientation skill.
version: 1
task: reorient+unscrew
description: Set the lying bottle upright, then unscrew its cap.
robot: p1
demo: reorient_unscrew_demo.npz
include:
  unscrew: unscrew.yaml
objects:
  # Lying, its footprint is elongated: Alg. 1 gives its axis, the narrower cap end is the front
  # (this task's bottles have a long, narrow cap so that the end test is unambiguous).
  - {use: unscrew.bottle, orientation: true}
  # The cap, grounded as an object of its own; part_of the bottle, so its demo anchor is carried
  # with the bottle the left arm stands up (it starts where the lying cap was).
  - use: unscrew.bottle_cap
skills:
  # The left arm's motions until it holds the bottle depend on where and how it lies.
  - use: unscrew.approach_bottle
  - use: unscrew.grasp_bottle
  - use: unscrew.lift_bottle
  # Held bottle turned cap-up while it is carried above the unscrew spot: reused as demonstrated.
  - {name: reorient_bottle, arm: left, type: state_invariant, object: bottle}
  # Set down at the spot while the right arm turns its gripper downwards (as in unscrew).
  - use: unscrew.present_bottle
  # unscrew's cap skills (four twists with regrasps), on the cap as an object of its own.
  - use: unscrew.approach_cap
  - use: unscrew.grasp_cap
  - use: unscrew.twist_cap
  - use: unscrew.release_cap
  - use: unscrew.regrasp_cap
  - use: unscrew.twist_cap_2
  - use: unscrew.release_cap_2
  - use: unscrew.regrasp_cap_2
  - use: unscrew.twist_cap_3
  - use: unscrew.release_cap_3
  - use: unscrew.regrasp_cap_3
  - use: unscrew.twist_cap_4
  - use: unscrew.lift_cap
tolerances:
  reobserve_m: 0.010
  geometry_m: 0.010
interpolation_n: 6
compensation:
  base_m: 0.02
  z_m: 0.01
