# Pouring (VLBiMan++ Table B, platform P1): the right arm pours the "water" from
# the bottle into the mug that the left arm holds. One recorded demo:
# pouring_demo.npz (record it again with `vlbc demo record pouring`).
version: 1
task: pouring
description: Pour the water from the bottle into the mug.
robot: p1
demo: pouring_demo.npz
objects:
  - name: bottle
    prompt: the white water bottle
    kind: rigid
    anchor: centroid        # round bottle: position only
  - name: mug
    prompt: the red mug
    kind: rigid
    anchor: centroid
    orientation: true       # Alg. 1: the handle gives the mug a direction
skills:
  # Before the grasps the motions depend on where the objects stand: state-conditioned.
  - {name: approach_bottle, arm: right, type: state_conditioned, object: bottle}
  - {name: approach_mug, arm: left, type: state_conditioned, object: mug}
  - {name: grasp_bottle, arm: right, type: state_conditioned, object: bottle}
  - {name: grasp_mug, arm: left, type: state_conditioned, object: mug}
  - {name: lift_bottle, arm: right, type: state_conditioned, object: bottle}
  - {name: lift_mug, arm: left, type: state_conditioned, object: mug}
  # Once both are held, the rest is reused as demonstrated: state-invariant.
  - {name: bring_together, arm: both, type: state_invariant, object: mug}
  - {name: pour, arm: both, type: state_invariant, object: mug}
tolerances:
  reobserve_m: 0.010      # Eq. 10: repair when an anchor moves more than 10 mm
  geometry_m: 0.010       # epsilon_g: size change that counts as a different geometry
interpolation_n: 6        # Eq. 8: progressive IK waypoints per approach
compensation:             # Eq. 9: pre-grasp clearance
  base_m: 0.02
  z_m: 0.01
