# Coil the cable (VLBiMan++ deformables, platform P2): a limp cable lies across the table in
# front of the robot; each arm pinches the end on its side. The left arm lifts its end and lays
# its half around a 4.5 cm circle from the cable's middle outwards, past the far point (four
# waypoints, descending as the cable touches down), lets go and backs off, while the right arm
# holds its end on the table; then the right arm lays its half the other way round, over the
# left half's end: one coil that crosses itself. Each arm, done, parks at home.
# One recorded demo: coil_cable_demo.npz (record it again with
# `vlbc demo record coil_cable --robot p2 -o specs/coil_cable_demo.npz`).
# The cable is anchored at quantile points (Alg. 2 on its mask: the skeleton's principal curve,
# points by arc length from the end on the robot's left, 0, to the other, 1): each skill names
# the quantile whose change adapts it (pinch the cable here, lay it around its middle).
version: 1
task: coil_cable
description: Lay the cable in a coil around one centre.
robot: p2
demo: coil_cable_demo.npz
objects:
  - name: cable
    prompt: the cable
    kind: deformable
    anchor: quantile        # Alg. 2, linear: points along its principal curve by arc length
skills:
  # Until each arm holds its end, its motions depend on where that end lies. Neither arm closes
  # before both stand at their ends: a pinch moves the cable, and with it the other end.
  - {name: approach_left, arm: left, type: state_conditioned, object: cable, quantile: 0.04}
  - {name: approach_right, arm: right, type: state_conditioned, object: cable, quantile: 0.96}
  - {name: grasp_left, arm: left, type: state_conditioned, object: cable, quantile: 0.04, after: approach_right}
  - {name: grasp_right, arm: right, type: state_conditioned, object: cable, quantile: 0.96, after: approach_left}
  # Laid around a circle through the cable's middle, tangent to it there: the middle's change
  # (seen once, with both ends held), for every waypoint; no faster than demonstrated (a cable
  # whipped round is not laid). The left half first; the last waypoint ends on the table and
  # the gripper opens at its end.
  - {name: lay_1_left, arm: left, type: state_conditioned, object: cable, quantile: 0.5, pace: demonstrated, after: grasp_right}
  - {name: lay_2_left, arm: left, type: state_conditioned, object: cable, quantile: 0.5, pace: demonstrated}
  - {name: lay_3_left, arm: left, type: state_conditioned, object: cable, quantile: 0.5, pace: demonstrated}
  - {name: lay_4_left, arm: left, type: state_conditioned, object: cable, quantile: 0.5, pace: demonstrated}
  - {name: withdraw_left, arm: left, type: state_conditioned, object: cable, quantile: 0.5}
  # Home, out of the camera's view of the coil.
  - {name: park_left, arm: left, type: state_invariant, object: cable}
  # Then the right half, over the left half's end.
  - {name: lay_1_right, arm: right, type: state_conditioned, object: cable, quantile: 0.5, pace: demonstrated, after: park_left}
  - {name: lay_2_right, arm: right, type: state_conditioned, object: cable, quantile: 0.5, pace: demonstrated}
  - {name: lay_3_right, arm: right, type: state_conditioned, object: cable, quantile: 0.5, pace: demonstrated}
  - {name: lay_4_right, arm: right, type: state_conditioned, object: cable, quantile: 0.5, pace: demonstrated}
  - {name: withdraw_right, arm: right, type: state_conditioned, object: cable, quantile: 0.5}
  - {name: park_right, arm: right, type: state_invariant, object: cable}
tolerances:
  reobserve_m: 0.010
  geometry_m: 0.010
interpolation_n: 6
compensation:
  base_m: 0.02
  z_m: 0.01
