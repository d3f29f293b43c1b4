# Zip the pen bag (VLBiMan++ articulated objects, platform P2): the left arm holds a pen bag by
# its left end while the right arm pinches the zipper's pull tab and pulls it along the track to
# the stop; both let go and back off. One recorded demo: zip_penbag_demo.npz (record it again
# with `vlbc demo record zip_penbag --robot p2 -o specs/zip_penbag_demo.npz`).
# The zipper pull and the end loop are parts of the bag, grounded as objects of their own: the
# pull's anchor adapts its grasp, the end loop's the zip stroke (a longer bag, a longer stroke);
# both take the bag's yaw (part_of + orientation: Alg. 1 on the bag's mask, the track's direction).
version: 1
task: zip_penbag
description: Hold the pen bag and pull its zipper closed.
robot: p2
demo: zip_penbag_demo.npz
objects:
  - name: pen_bag
    prompt: the blue pen bag
    kind: articulated       # a zipper slider on a track along its top
    anchor: centroid
    orientation: true       # Alg. 1: its long side is the track (the ends look alike: the yaw is known mod 180 deg)
  - name: pen_bag_pull
    prompt: the zipper pull
    kind: articulated
    anchor: centroid
    orientation: true       # the bag's yaw: the pull moves along the bag's long side
    part_of: pen_bag
  - name: pen_bag_end
    prompt: the red end loop of the zipper
    kind: rigid
    anchor: centroid
    orientation: true
    part_of: pen_bag
skills:
  # Until the arms hold the bag and the pull, their motions depend on where those lie.
  - {name: approach_bag, arm: left, type: state_conditioned, object: pen_bag}
  - {name: approach_pull, arm: right, type: state_conditioned, object: pen_bag_pull}
  - {name: grasp_bag, arm: left, type: state_conditioned, object: pen_bag}
  # The left hand's pinch may nudge the bag: the right closes on the pull once the bag is held.
  - {name: grasp_pull, arm: right, type: state_conditioned, object: pen_bag_pull, after: grasp_bag}
  # The stroke ends at the track's end, wherever the end loop is seen (the gripper opens there).
  - {name: zip, arm: right, type: state_conditioned, object: pen_bag_end}
  # Back off from the let-go pull: with the bag (the hand over the stroke's end hides the loop and the pull).
  - {name: withdraw_pull, arm: right, type: state_conditioned, object: pen_bag}
  # The left hand lets go only once the zip is done: it lifts the held end a little, opens, backs off.
  - {name: lift_end, arm: left, type: state_conditioned, object: pen_bag, after: zip}
  - {name: withdraw_bag, arm: left, type: state_conditioned, object: pen_bag}
tolerances:
  reobserve_m: 0.010
  geometry_m: 0.015        # the pull and the loop are small: their stereo heights vary more than 1 cm
interpolation_n: 6
compensation:
  base_m: 0.02
  z_m: 0.01
