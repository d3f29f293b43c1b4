# Pressing (VLBiMan++ Table B, platform P1): the left arm holds a cup under the nozzle
# of a pump bottle while the right arm presses the pump's head down. One recorded demo:
# pressing_demo.npz (record it again with `vlbc demo record pressing`).
version: 1
task: pressing
description: Hold the cup under the pump's nozzle and press the pump.
robot: p1
demo: pressing_demo.npz
objects:
  - name: pump
    prompt: the soap pump
    kind: articulated       # a sprung head on the bottle
    anchor: centroid
    orientation: true       # Alg. 1: the nozzle gives the pump a direction (its narrow end)
  - name: cup
    prompt: the blue cup
    kind: rigid
    anchor: contact_point   # its base on the table: grasp heights scale exactly with its height
skills:
  # Before the grasps the motions depend on where the objects stand: state-conditioned.
  - {name: approach_cup, arm: left, type: state_conditioned, object: cup}
  - {name: approach_head, arm: right, type: state_conditioned, object: pump}
  - {name: grasp_cup, arm: left, type: state_conditioned, object: cup}
  - {name: grasp_head, arm: right, type: state_conditioned, object: pump}
  - {name: lift_cup, arm: left, type: state_conditioned, object: cup}
  # The held cup must go under the nozzle, wherever the pump stands and points: it
  # follows the pump (an SC skill of an arm holding another object).
  - {name: place_cup_under_nozzle, arm: left, type: state_conditioned, object: pump}
  # Both arms, so the press waits for the cup: the right arm pushes the head down
  # while the left arm keeps the cup under the nozzle.
  - {name: press, arm: both, type: state_conditioned, object: pump}
tolerances:
  reobserve_m: 0.010      # Eq. 10: repair when an anchor moves more than 10 mm
  geometry_m: 0.010       # epsilon_g: size change that counts as a different geometry
interpolation_n: 6        # Eq. 8: progressive IK waypoints per approach
compensation:             # Eq. 9: pre-grasp clearance
  base_m: 0.02
  z_m: 0.01
