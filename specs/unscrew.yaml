# Unscrew (VLBiMan++ Table B, platform P1): the left arm holds an upright bottle, the
# right arm unscrews its cap (a full turn, in four twists with regrasps) and lifts it off.
# One recorded demo: unscrew_demo.npz (record it again with `vlbc demo record unscrew`).
# The demonstrator stood the bottle where the right arm reaches the cap from above; in a
# trial the bottle stands elsewhere, so the left arm first grasps it and sets it down there.
version: 1
task: unscrew
description: Unscrew the cap of the bottle.
robot: p1
demo: unscrew_demo.npz
objects:
  - name: bottle
    prompt: the capped bottle
    kind: rigid             # the body (the cap is a body of its own once seen)
    anchor: centroid        # round bottle: position only
  - name: bottle_cap
    prompt: the green cap
    kind: rigid             # on a thread until it has turned a full turn, then free
    anchor: centroid        # the cap's own centre: its height follows the bottle's
    part_of: bottle         # its demo anchor moves with the bottle's (carried by the left arm)
skills:
  # The left arm's motions until it holds the bottle depend on where it stands.
  - {name: approach_bottle, arm: left, type: state_conditioned, object: bottle}
  - {name: grasp_bottle, arm: left, type: state_conditioned, object: bottle}
  - {name: lift_bottle, arm: left, type: state_conditioned, object: bottle}
  # Held bottle to the demo's spot (the bridge carries it), while the right arm turns its
  # gripper downwards: reused as demonstrated.
  - {name: present_bottle, arm: both, type: state_invariant, object: bottle}
  # The cap is where it is seen (grounded as an object of its own): adapted to it.
  - {name: approach_cap, arm: right, type: state_conditioned, object: bottle_cap}
  - {name: grasp_cap, arm: right, type: state_conditioned, object: bottle_cap}
  # A full turn takes four twists of the wrist: each twist follows the grasped cap (the change
  # measured before the grasp) and ends by opening; each release lifts the open hand off the cap
  # turning the wrist back; each regrasp comes down on the cap, seen again from above (it rose
  # on the thread; the fingers around it no longer hide part of it), and ends by closing on it.
  - {name: twist_cap, arm: right, type: state_conditioned, object: bottle_cap}
  - {name: release_cap, arm: right, type: state_conditioned, object: bottle_cap}
  - {name: regrasp_cap, arm: right, type: state_conditioned, object: bottle_cap}
  - {name: twist_cap_2, arm: right, type: state_conditioned, object: bottle_cap}
  - {name: release_cap_2, arm: right, type: state_conditioned, object: bottle_cap}
  - {name: regrasp_cap_2, arm: right, type: state_conditioned, object: bottle_cap}
  - {name: twist_cap_3, arm: right, type: state_conditioned, object: bottle_cap}
  - {name: release_cap_3, arm: right, type: state_conditioned, object: bottle_cap}
  - {name: regrasp_cap_3, arm: right, type: state_conditioned, object: bottle_cap}
  - {name: twist_cap_4, arm: right, type: state_conditioned, object: bottle_cap}
  # Off the thread the cap is free: lifted off the neck, held by the fingers.
  - {name: lift_cap, arm: right, type: state_conditioned, object: bottle_cap}
tolerances:
  reobserve_m: 0.010
  geometry_m: 0.010
interpolation_n: 6
compensation:
  base_m: 0.02
  z_m: 0.01
