# Place bottle_mug (VLBiMan++ rearrangement, platform P2): a bottle stands on the right arm's
# side, a mug on the left arm's; both arms grasp theirs from the side at once, carry them to
# the green mat in front and set them down side by side, upright, the mug's handle pointing as
# demonstrated. One recorded demo: place_bottle_mug_demo.npz (record it again with
# `vlbc demo record place_bottle_mug --robot p2 -o specs/place_bottle_mug_demo.npz`).
# The bottle's grasp is flatting's and the mug's pouring's: the same skills, reused.
version: 1
task: place_bottle_mug
description: Put the bottle and the mug side by side on the mat, upright, the mug's handle as shown.
robot: p2
demo: place_bottle_mug_demo.npz
include:
  flatting: flatting.yaml
  pouring: pouring.yaml
objects:
  - use: flatting.bottle      # round seen from above: position only
  - use: pouring.mug          # Alg. 1: the handle gives the mug a direction
  - name: mat
    prompt: the green mat
    kind: rigid
    anchor: centroid          # round: position only (the goal's yaw is the world's)
skills:
  # Until each arm holds its object, its motions depend on where the object stands.
  # flatting's skills are `arm: either` there; here the bottle stands on the right arm's side.
  - {use: flatting.approach_bottle, arm: right}
  - use: pouring.approach_mug
  - {use: flatting.grasp_bottle, arm: right}
  - use: pouring.grasp_mug
  - {use: flatting.lift_bottle, arm: right}
  - use: pouring.lift_mug
  # Held with the demonstrated grasps: carried to the mat and set down there (one straight
  # move; the grippers open at its end): where the mat lies. Grounded once, while the mat is
  # in plain view (over it, the held objects hide part of it).
  - {name: place_bottle, arm: right, type: state_conditioned, object: mat}
  - {name: place_mug, arm: left, type: state_conditioned, object: mat}
  # Back off up and away from what was just set down.
  - {name: withdraw_right, arm: right, type: state_conditioned, object: bottle}
  - {name: withdraw_left, arm: left, type: state_conditioned, object: mug}
tolerances:
  reobserve_m: 0.010
  geometry_m: 0.010
interpolation_n: 6
compensation:
  base_m: 0.02
  z_m: 0.01
