# Plugpen (VLBiMan++ Table B, platform P1): the right arm puts the cap onto the pen
# that the left arm holds up. One recorded demo: plugpen_demo.npz (record it again
# with `vlbc demo record plugpen -o specs/plugpen_demo.npz`).
version: 1
task: plugpen
description: Put the cap onto the pen.
robot: p1
demo: plugpen_demo.npz
objects:
  - name: pen
    prompt: the blue pen
    kind: rigid
    anchor: contact_point   # the foremost point towards the right arm: the tip end, whatever the length
    orientation: true       # Alg. 1: the lying pen is elongated; its narrow tip is the front
  - name: cap
    prompt: the red cap
    kind: rigid
    anchor: centroid
    orientation: true       # Alg. 1: the cap's narrow crown (closed end) is the front
skills:
  # Before the grasps the motions depend on where the objects lie: state-conditioned.
  - {name: approach_pen, arm: left, type: state_conditioned, object: pen}
  - {name: approach_cap, arm: right, type: state_conditioned, object: cap}
  - {name: grasp_pen, arm: left, type: state_conditioned, object: pen}
  - {name: grasp_cap, arm: right, type: state_conditioned, object: cap}
  - {name: lift_pen, arm: left, type: state_conditioned, object: pen}
  - {name: lift_cap, arm: right, type: state_conditioned, object: cap}
  # Once both are held, the rest is reused as demonstrated: state-invariant.
  - {name: bring_together, arm: both, type: state_invariant, object: cap}
  - {name: push_cap, arm: right, type: state_invariant, object: pen}
  - {name: retreat, arm: right, type: state_invariant, object: pen}
tolerances:
  reobserve_m: 0.010      # Eq. 10: repair when an anchor moves more than 10 mm
  geometry_m: 0.010       # epsilon_g: size change that counts as a different geometry
interpolation_n: 6        # Eq. 8: progressive IK waypoints per approach
compensation:             # Eq. 9: pre-grasp clearance
  base_m: 0.02
  z_m: 0.01
