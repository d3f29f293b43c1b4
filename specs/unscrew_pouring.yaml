# Unscrew + pouring (VLBiMan++ long-horizon task, platform P1): unscrew the cap of a bottle
# of "water", then pour the water into the mug standing on the table.
# One recorded demo: unscrew_pouring_demo.npz (record it again with
# `vlbc demo record unscrew+pouring -o specs/unscrew_pouring_demo.npz`).
# The unscrew half is performed exactly as in unscrew.yaml and reuses its skills; the left
# arm then pours with the bottle it still holds, into the mug on the table (pouring.yaml's
# arms do it the other way round: its right arm pours into the mug its left arm holds, so
# only its mug object is reused, not its skills).
version: 1
task: unscrew+pouring
description: Unscrew the cap of the water bottle, then pour the water into the mug.
robot: p1
demo: unscrew_pouring_demo.npz
include:
  unscrew: unscrew.yaml
  pouring: pouring.yaml
objects:
  - use: unscrew.bottle
  - use: unscrew.bottle_cap
  - use: pouring.mug
    orientation: false      # the mug is poured into from above: its handle's direction does not matter
skills:
  # Unscrew: the left arm grasps the bottle, lifts it and presents it at the unscrew spot;
  # the right arm grasps the cap, twists it four times (regrasping between) and lifts it off.
  - use: unscrew.approach_bottle
  - use: unscrew.grasp_bottle
  - use: unscrew.lift_bottle
  - use: unscrew.present_bottle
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
  # The cap is carried aside and dropped while the left arm raises the bottle off the table:
  # reused as demonstrated (the bottle stands at the demo's spot, so the cap is where it was
  # in the demo). A both-arm skill: the left arm leaves only after the cap is let go.
  - {name: drop_cap, arm: both, type: state_invariant, object: bottle}
  # The held bottle goes above the mug and tilts: both depend on where the mug stands.
  - {name: carry_bottle, arm: left, type: state_conditioned, object: mug}
  - {name: pour_water, arm: left, type: state_conditioned, object: mug}
tolerances:
  reobserve_m: 0.010
  geometry_m: 0.010
interpolation_n: 6
compensation:
  base_m: 0.02
  z_m: 0.01
