# Tool-use scoop (VLBiMan++ long-horizon task, platform P1): the right arm takes the cranked
# spoon (the atomic skills of handover.yaml: same tilted handle grasp), scoops beads from the
# white bowl (lip first, pushed along the floor, lifted level) and turns the spoon over the
# green bowl, which stands on the table.
# One recorded demo: tool_use_scoop_demo.npz (record it again with
# `vlbc demo record tool-use-scoop -o specs/tool_use_scoop_demo.npz`).
version: 1
task: tool-use-scoop
description: Scoop the beads from the white bowl with the spoon and drop them into the green bowl.
robot: p1
demo: tool_use_scoop_demo.npz
include:
  handover: handover.yaml
objects:
  - use: handover.spoon
  - name: source_bowl
    prompt: the white bowl
    kind: rigid
    anchor: centroid        # round bowl: position only
  - name: target_bowl
    prompt: the green bowl
    kind: rigid
    anchor: centroid
skills:
  # The spoon is taken as in handover.
  - use: handover.approach_spoon
  - use: handover.grasp_spoon
  - use: handover.lift_spoon
  # The held spoon follows the white bowl wherever it stands: SC on the bowl (not the spoon).
  # The dip and the push go through the bead bed at the demonstrated pace: at the fastest
  # timing the lip met the bed at 0.2 m/s, the spoon turned in the pads and scooped nothing.
  - {name: reach_source, arm: right, type: state_conditioned, object: source_bowl}
  - {name: dip, arm: right, type: state_conditioned, object: source_bowl, pace: demonstrated}
  - {name: push, arm: right, type: state_conditioned, object: source_bowl, pace: demonstrated}
  - {name: scoop_up, arm: right, type: state_conditioned, object: source_bowl}
  # The green bowl stands on the table: the spoon is carried over it and turned over it in
  # two straight motions (tip, dump); the dump's end is split off by a velocity dip, hence the span.
  - {name: carry, arm: right, type: state_conditioned, object: target_bowl}
  - {name: tip, arm: right, type: state_conditioned, object: target_bowl}
  - {name: dump, arm: right, type: state_conditioned, object: target_bowl, segment: {start_s: 19.8, end_s: 21.0}}
tolerances:
  reobserve_m: 0.010
  geometry_m: 0.010
interpolation_n: 6
compensation:
  base_m: 0.02
  z_m: 0.01
