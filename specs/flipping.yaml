# Flipping (VLBiMan++ rearrangement, platform P2): a mug stands upside down on its rim; the
# arm on its side grasps it from the side (the handle on the far side), lifts it, rolls it over
# and sets it down, its opening up. `arm: either`: the demo is the right arm's; on the left
# side the runtime picks the left arm and mirrors the demo for it. One recorded demo:
# flipping_demo.npz (record it again with
# `vlbc demo record flipping --robot p2 -o specs/flipping_demo.npz`).
version: 1
task: flipping
description: Set the upside-down mug upright, its opening up.
robot: p2
demo: flipping_demo.npz
objects:
  - name: mug
    prompt: the red mug
    kind: rigid
    anchor: centroid        # round seen from above: position only, no orientation estimate
skills:
  # Until the arm holds the mug, its motions depend on where it stands.
  - {name: approach_mug, arm: either, type: state_conditioned, object: mug}
  # one motion (the fingers brushing the mug slow it, which the keypose detector reads as two)
  - {name: grasp_mug, arm: either, type: state_conditioned, object: mug, segment: {start_s: 3.1, end_s: 4.5}}
  - {name: lift_mug, arm: either, type: state_conditioned, object: mug}
  # Held with the demonstrated grasp: rolled over in two quarter turns and set down as demonstrated.
  - {name: tip_mug, arm: either, type: state_invariant, object: mug}
  - {name: turn_mug, arm: either, type: state_invariant, object: mug}
  - {name: set_down_mug, arm: either, type: state_invariant, object: mug}   # opens at its end
  - {name: withdraw, arm: either, type: state_invariant, object: mug}
tolerances:
  reobserve_m: 0.010
  geometry_m: 0.010
interpolation_n: 6
compensation:
  base_m: 0.02
  z_m: 0.01
