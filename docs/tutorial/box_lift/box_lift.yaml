# Box lift (the tutorial's task, docs/tutorial.md): both arms take the box by its
# handles and lift it together. The task itself lives in box_lift.py, loaded with
# `export VLBC_TASKS=$PWD/box_lift.py`; record the demo with
# `vlbc demo record box_lift -o box_lift_demo.npz`.
version: 1
task: box_lift
description: Lift the box by its two handles with both arms.
robot: p1
demo: box_lift_demo.npz
objects:
  - name: box
    prompt: the cardboard box
    kind: rigid
    anchor: centroid        # the middle of the box's footprint
    orientation: true       # Alg. 1: the long axis, pointing at the narrower handle
skills:
  # Every motion depends on where the box stands: all are state-conditioned,
  # anchored on the box (Eq. 7 moves and turns the demo's poses with it).
  - {name: approach_left, arm: left, type: state_conditioned, object: box}
  - {name: approach_right, arm: right, type: state_conditioned, object: box}
  - {name: grasp_left, arm: left, type: state_conditioned, object: box}    # closes the left gripper
  - {name: grasp_right, arm: right, type: state_conditioned, object: box}  # closes the right gripper
  # Both arms hold the box: planned and timed together, with the change measured before the grasp.
  - {name: lift, arm: both, type: state_conditioned, object: box}
tolerances:
  reobserve_m: 0.010      # Eq. 10: rebuild an approach when the box moves more than 10 mm
  geometry_m: 0.010       # epsilon_g: a size change below this counts as the same box
interpolation_n: 6        # Eq. 8: progressive IK waypoints per approach
compensation:             # Eq. 9: pre-grasp clearance (back along the approach, up)
  base_m: 0.02
  z_m: 0.01
