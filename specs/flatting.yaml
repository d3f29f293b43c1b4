# Flatting (VLBiMan++ rearrangement, platform P2): a bottle stands upside down on its mouth;
# the arm on its side grasps it from the side, lifts it, rolls it over and sets it down on its
# base. `arm: either`: the demo is the right arm's; on the left side the runtime picks the left
# arm and mirrors the demo for it. One recorded demo: flatting_demo.npz (record it again with
# `vlbc demo record flatting --robot p2 -o specs/flatting_demo.npz`).
version: 1
task: flatting
description: Set the upside-down bottle the right way up.
robot: p2
demo: flatting_demo.npz
objects:
  - name: bottle
    prompt: the bottle
    kind: rigid
    anchor: centroid        # round seen from above: position only, no orientation estimate
skills:
  # Until the arm holds the bottle, its motions depend on where it stands.
  - {name: approach_bottle, arm: either, type: state_conditioned, object: bottle}
  - {name: grasp_bottle, arm: either, type: state_conditioned, object: bottle}
  - {name: lift_bottle, arm: either, type: state_conditioned, object: bottle}
  # Held with the demonstrated grasp: rolled over in two quarter turns and set down as demonstrated.
  - {name: tip_bottle, arm: either, type: state_invariant, object: bottle}
  - {name: turn_bottle, arm: either, type: state_invariant, object: bottle}
  - {name: set_down_bottle, arm: either, type: state_invariant, object: bottle}   # opens at its end
  - {name: withdraw, arm: either, type: state_invariant, object: bottle}
tolerances:
  reobserve_m: 0.010
  geometry_m: 0.010
interpolation_n: 6
compensation:
  base_m: 0.02
  z_m: 0.01
