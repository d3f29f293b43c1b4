# Tool-use funnel (VLBiMan++ long-horizon task, platform P1): the right arm puts the
# funnel onto the open bottle, then the left arm pours the "water" from the mug through
# the funnel into the bottle. One recorded demo: tool_use_funnel_demo.npz (record it
# again with `vlbc demo record tool-use-funnel -o specs/tool_use_funnel_demo.npz`).
version: 1
task: tool-use-funnel
description: Put the funnel on the bottle and pour the water from the mug through it.
robot: p1
demo: tool_use_funnel_demo.npz
include:
  pouring: pouring.yaml     # reuses pouring's bottle, mug and mug grasp (same side grasp from +y)
objects:
  - name: funnel
    prompt: the green funnel
    kind: rigid
    anchor: centroid        # round funnel: position only
  - {use: pouring.bottle, prompt: the empty bottle}   # round bottle: position only
  - use: pouring.mug        # Alg. 1: the handle gives the mug a direction
skills:
  # Grasps and lifts depend on where funnel and mug stand: state-conditioned.
  - {name: approach_funnel, arm: right, type: state_conditioned, object: funnel}
  - use: pouring.approach_mug
  - {name: grasp_funnel, arm: right, type: state_conditioned, object: funnel}
  - use: pouring.grasp_mug
  - {name: lift_funnel, arm: right, type: state_conditioned, object: funnel}
  - use: pouring.lift_mug
  # The held funnel goes wherever the bottle stands: state-conditioned on the bottle.
  - {name: carry_funnel, arm: right, type: state_conditioned, object: bottle}
  - {name: place_funnel, arm: right, type: state_conditioned, object: bottle}
  # Together (so the mug comes only once the funnel is placed): the right arm backs off,
  # the left brings the mug above the funnel on the bottle.
  - {name: retreat_and_bring_mug, arm: both, type: state_conditioned, object: bottle}
  - {name: pour, arm: left, type: state_conditioned, object: bottle}
tolerances:
  reobserve_m: 0.010      # Eq. 10: repair when an anchor moves more than 10 mm
  geometry_m: 0.015       # epsilon_g: the funnel hides up to ~1 cm of the bottle's top when pouring
interpolation_n: 6        # Eq. 8: progressive IK waypoints per approach
compensation:             # Eq. 9: pre-grasp clearance
  base_m: 0.02
  z_m: 0.01
