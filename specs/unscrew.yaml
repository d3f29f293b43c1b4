# Unscrew (VLBiMan++ Table B, platform P1): the left arm holds an upright bottle, the
# right arm unscrews its cap (turns it past the thread's end) and lifts it off.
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
    kind: articulated       # body + cap on a thread (the cap counts as part of the bottle)
    anchor: centroid        # round bottle: position only
skills:
  # The left arm's motions until it holds the bottle depend on where it stands.
  - {name: approach_bottle, arm: left, type: state_conditioned, object: bottle}
  - {name: grasp_bottle, arm: left, type: state_conditioned, object: bottle}
  - {name: lift_bottle, arm: left, type: state_conditioned, object: bottle}
  # Held bottle to the demo's spot (the bridge carries it), while the right arm turns its
  # gripper downwards: reused as demonstrated.
  - {name: present_bottle, arm: both, type: state_invariant, object: bottle}
  # The cap is where the bottle (now standing at the demo's spot) is seen: adapted.
  - {name: approach_cap, arm: right, type: state_conditioned, object: bottle}
  - {name: grasp_cap, arm: right, type: state_conditioned, object: bottle}
  # Twist and lift-off follow the grasped cap (the change measured before the grasp).
  - {name: twist_cap, arm: right, type: state_conditioned, object: bottle}
  - {name: lift_cap, arm: right, type: state_conditioned, object: bottle}
tolerances:
  reobserve_m: 0.010
  geometry_m: 0.010
interpolation_n: 6
compensation:
  base_m: 0.02
  z_m: 0.01
