# Tool-use scoop (VLBiMan++ long-horizon task, platform P1): the right arm takes the spoon
# (the atomic skills of handover.yaml), scoops beads from the white bowl, and the left arm
# brings the green bowl over the table centre, where the right arm turns the spoon over it.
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
  # The spoon is taken as in handover; meanwhile the left arm takes the green bowl.
  - use: handover.approach_spoon
  - {name: approach_bowl, arm: left, type: state_conditioned, object: target_bowl}
  - use: handover.grasp_spoon
  - {name: grasp_bowl, arm: left, type: state_conditioned, object: target_bowl, segment: {start_s: 2.9, end_s: 4.4}}
  - use: handover.lift_spoon
  - {name: lift_bowl, arm: left, type: state_conditioned, object: target_bowl, segment: {start_s: 5.1, end_s: 6.5}}
  # The held spoon follows the white bowl wherever it stands: SC on the bowl (not the spoon).
  - {name: reach_source, arm: right, type: state_conditioned, object: source_bowl}
  - {name: dip, arm: right, type: state_conditioned, object: source_bowl}
  - {name: push, arm: right, type: state_conditioned, object: source_bowl}
  - {name: scoop_up, arm: right, type: state_conditioned, object: source_bowl}
  # Both held: the green bowl meets the spoon as demonstrated, and the spoon is turned over it.
  - {name: bring_together, arm: both, type: state_invariant, object: target_bowl}
  - {name: dump, arm: right, type: state_invariant, object: target_bowl}
tolerances:
  reobserve_m: 0.010
  geometry_m: 0.010
interpolation_n: 6
compensation:
  base_m: 0.02
  z_m: 0.01
