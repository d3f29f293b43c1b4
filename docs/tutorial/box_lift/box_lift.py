"""Box lift (the tutorial's task): both arms take a box by its two handles and lift it together.

A user's task file, a plugin (``export VLBC_TASKS=$PWD/box_lift.py``, docs/tutorial.md), in three
parts: the declaration, the success predicate, the teacher's script.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from vlbc.compiler.geometry import Array, make_transform, tilt_rad
from vlbc.runtime.sim.props.boxes import HANDLED_BOXES, handled_box
from vlbc.runtime.sim.tasks import demo_steps as steps
from vlbc.runtime.sim.tasks.base import ObjectPlacement, Outcome, Placement
from vlbc.runtime.sim.tasks.declaration import DeclaredTask, Prop, TaskDeclaration

DEMO_AT = ObjectPlacement((0.06, 0.0), np.pi / 2)  # the table centre, the narrow handle towards the left arm
BOX = Prop("box", handled_box, HANDLED_BOXES, ("box", "crate", "carton"), DEMO_AT, approached_by="right")
MIN_RISE_M = 0.10  # the box's centre must end at least this far above its start
MAX_TILT_DEG = 15.0  # and its up axis less than this far from vertical (not dangling from one gripper)
GRASP_IN_M = 0.04  # the TCP sits over the handle, this far out from the box's end face
GRASP_TILT_RAD = np.deg2rad(45.0)  # the approach leans from vertical towards the box
PREGRASP_M = 0.12  # the pre-grasp: this far straight above the grasp (the fingers hide no handle)
LIFT_M = 0.15


def box_lifted(T_world_box: Array, start_z_m: float) -> Outcome:
    """The success predicate from the box's true final pose (4, 4) and its start height."""
    rise_m = float(T_world_box[2, 3] - start_z_m)
    tilt_deg = float(np.degrees(tilt_rad(T_world_box)))
    checks = {
        f"centre {rise_m * 100:.1f} cm above its start (min {MIN_RISE_M * 100:.0f})": rise_m >= MIN_RISE_M,
        f"tilted {tilt_deg:.1f} deg (max {MAX_TILT_DEG:.0f})": tilt_deg < MAX_TILT_DEG,
    }
    ok = all(checks.values())
    reason = "; ".join(checks if ok else (k for k, v in checks.items() if not v))
    metrics = {"rise_m": rise_m, "tilt_deg": tilt_deg}
    return Outcome(ok, ("box lifted: " if ok else "box not lifted: ") + reason, metrics)


def judge(poses: Mapping[str, Array], placement: Placement) -> Outcome:
    """:func:`box_lifted` on the box's true pose, as the evaluator reads it after the episode."""
    return box_lifted(poses["box"], start_z_m=BOX.shape(placement).height_m / 2)


def box_lift_demo_script(poses: Mapping[str, Array]) -> Sequence[steps.DemoStep]:
    """The teacher's lift from the box's true pose (4, 4): down onto both handles, close, lift."""
    T_world_box = poses["box"]
    shape, axis = HANDLED_BOXES.demo, np.array([*steps.horizontal_axis(T_world_box), 0.0])
    centre = T_world_box[:3, 3] + np.array([0.0, 0.0, shape.handle_z_m - shape.height_m / 2])
    sides = {"left": 1.0, "right": -1.0}  # the narrow handle (+x) faces the left arm
    grasp = {arm: centre + s * (shape.length_m / 2 + GRASP_IN_M) * axis for arm, s in sides.items()}
    R = {arm: steps.leaning_grasp_rotation(-s * axis[:2], GRASP_TILT_RAD) for arm, s in sides.items()}

    def both(offset_m: Array) -> dict[str, Array]:
        return {arm: make_transform(grasp[arm] + offset_m, R[arm]) for arm in sides}

    return [
        *steps.approach_and_grasp(both(PREGRASP_M * steps.UP), both(np.zeros(3))),  # approach_*, grasp_*
        *steps.move_and_hold(both(LIFT_M * steps.UP), 1.6, 1.0),  # lift
    ]


class BoxLiftTask(DeclaredTask):
    """A box with two handles between the arms."""

    declaration = TaskDeclaration(
        "box_lift", (BOX,), judge, box_lift_demo_script, time_limit_s=30.0, settle_s=1.5
    )


TASK = BoxLiftTask
