# Inserting (VLBiMan++ Table B, platform P1): the right arm puts the pen into the
# cup that the left arm holds up. One recorded demo: inserting_demo.npz (record it
# again with `vlbc demo record inserting -o specs/inserting_demo.npz`).
version: 1
task: inserting
description: Put the pen into the cup.
robot: p1
demo: inserting_demo.npz
objects:
  - name: pen
    prompt: the blue pen
    kind: rigid
    anchor: centroid
    orientation: true       # Alg. 1: the lying pen is elongated; its narrow tip is the front
  - name: cup
    prompt: the yellow cup
    kind: rigid
    anchor: centroid        # round cup: position only
skills:
  # Before the grasps the motions depend on where the objects lie: state-conditioned.
  - {name: approach_pen, arm: right, type: state_conditioned, object: pen}
  - {name: approach_cup, arm: left, type: state_conditioned, object: cup}
  - {name: grasp_pen, arm: right, type: state_conditioned, object: pen}
  - {name: grasp_cup, arm: left, type: state_conditioned, object: cup}
  - {name: lift_pen, arm: right, type: state_conditioned, object: pen}
  - {name: lift_cup, arm: left, type: state_conditioned, object: cup}
  # Once both are held, the rest is reused as demonstrated: state-invariant.
  - {name: bring_together, arm: both, type: state_invariant, object: cup}
  - {name: insert_pen, arm: right, type: state_invariant, object: cup}
  - {name: retreat, arm: right, type: state_invariant, object: cup}
tolerances:
  reobserve_m: 0.010      # Eq. 10: repair when an anchor moves more than 10 mm
  geometry_m: 0.010       # epsilon_g: size change that counts as a different geometry
interpolation_n: 6        # Eq. 8: progressive IK waypoints per approach
compensation:             # Eq. 9: pre-grasp clearance. The demo's cup pre-grasp is tight (fingers already
  base_m: 0.02            # around the cup); without these 2 cm back and 1 cm up, an approach from a new
  z_m: 0.01               # placement sweeps a finger over a wide cup's rim and knocks the cup over
