"""The put-back between two trials of a consecutive evaluation: a person sets the objects out again.

``vlbc eval --consecutive N`` runs N trials in one scene without resetting the simulation.
Between two trials a person picks the task's objects up from wherever the last trial left
them (standing where the robot set them down, knocked over, still in a gripper's hold) and
puts them back as a trial starts them: at a placement drawn by the task's own trial sampler
(:meth:`~vlbc.runtime.sim.tasks.base.Task.sample_placement`, the ID or OOD region of the
trials, from the next trial's seed), each object the same instance as before (the person
puts back the same things), in its start rest state (a reorient bottle lying on its side),
at rest. The person does not touch the robot: its joints, its commands (a gripper left
closed stays closed) and the clock go on. A drawn placement is used only where every object
keeps :data:`CLEARANCE_M` from every robot link (a person does not push a bottle into the
arm, nor slide it under a hand close enough to touch); otherwise another is drawn, at most
:data:`MAX_DRAWS` times.

It is part of the evaluator, not of the runtime: it writes object poses (the ``put_back``
privilege, :meth:`~vlbc.runtime.sim.physics.Simulation.place_objects`) only between two
trials, while no tree runs, and reads only where the robot's links are and whether a
gripper still holds an object. The next trial's tree knows the new placement only from
what its camera sees.

Simplifications: the objects are set at their new poses at once (not carried there by a
person's hands through the scene); an object a gripper still holds is taken out of it in
the same instant (the fingers, still commanded closed, then close on nothing).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace

import numpy as np

from vlbc.compiler.errors import VlbcError
from vlbc.runtime.sim.physics import Simulation
from vlbc.runtime.sim.tasks.base import ObjectPlacement, Placement, Task

CLEARANCE_M = 0.03
"""Least distance from a put-back object to any robot link."""
MAX_DRAWS = 100
"""Placements drawn before the put-back gives up."""


class PutBackError(VlbcError):
    """No drawn placement keeps the objects clear of the robot where it stopped.

    Args:
        task: the task.
        draws: placements drawn.
        clearance_m: the best least clearance found (m).
    """

    def __init__(self, task: str, draws: int, clearance_m: float) -> None:
        self.task = task
        self.draws = draws
        self.clearance_m = clearance_m
        super().__init__(
            f"task {task}: none of {draws} drawn placements keeps the objects {CLEARANCE_M * 100:.0f} cm"
            f" clear of the robot where it stopped (best {clearance_m * 100:.1f} cm): the arms end in the"
            " objects' trial region; run the trials apart (`vlbc eval` without --consecutive)"
        )


@dataclass(frozen=True)
class PutBackEvent:
    """One put-back: where the objects went, how many draws it took, what was in a gripper.

    Attributes:
        placement: per object, its new position (m), yaw (rad) and instance.
        draws: placements drawn until one was clear of the robot.
        clearance_m: the least distance from an object to a robot link at the new placement,
            capped at :data:`CLEARANCE_M` (it is at least that).
        taken_from_gripper: the objects a gripper still touched before the put-back.
    """

    placement: Mapping[str, ObjectPlacement]
    draws: int
    clearance_m: float
    taken_from_gripper: tuple[str, ...]

    def summary(self) -> dict[str, object]:
        """The JSON record of a trial's put-back."""
        return {
            "placement": {
                name: {"xy_m": [round(float(v), 4) for v in at.xy_m], "yaw_rad": round(at.yaw_rad, 4)}
                for name, at in self.placement.items()
            },
            "draws": self.draws,
            "clearance_m": round(self.clearance_m, 4),
            "taken_from_gripper": list(self.taken_from_gripper),
        }


def put_back(
    sim: Simulation, task: Task, current: Placement, rng: np.random.Generator, setting: str
) -> tuple[Placement, PutBackEvent]:
    """Set the scene's objects out again at a new trial placement, clear of the robot.

    Args:
        sim: the running simulation (between two trials: no tree runs).
        task: the task (its trial sampler and scene builder).
        current: the placement the scene was built or last put back with (its instances stay).
        rng: the next trial's randomness (its first draws).
        setting: ``id`` or ``ood``: the trial region the sampler draws from.

    Returns:
        The new placement (the next trial's, for its success predicate) and the event.

    Raises:
        PutBackError: no placement of :data:`MAX_DRAWS` keeps every object clear of the robot.
    """
    names = list(current)
    with sim.privileged("put_back"):
        held = _held(sim, names)
        best_m = -np.inf
        for draw in range(1, MAX_DRAWS + 1):
            drawn = task.sample_placement(rng, setting)
            placement = {name: replace(drawn[name], variant=current[name].variant) for name in names}
            sim.place_objects(task.build_scene(placement))
            clearance_m = min(sim.clearance_to_robot_m(name, CLEARANCE_M) for name in names)
            if clearance_m >= CLEARANCE_M:
                return placement, PutBackEvent(placement, draw, clearance_m, held)
            best_m = max(best_m, clearance_m)
    raise PutBackError(task.name, MAX_DRAWS, float(best_m))


def _held(sim: Simulation, names: Sequence[str]) -> tuple[str, ...]:
    """The objects that touch a gripper's (an arm's) bodies."""
    arms = tuple(sim.description.arms)
    return tuple(name for name in names if any(sim.touching(name, f"{arm}/") for arm in arms))
