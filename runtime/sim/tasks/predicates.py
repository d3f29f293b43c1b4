"""Placing and releasing checks shared by the tasks' success predicates.

A task that ends with an object put down judges, from the final sim state, that the
object rests (low and level on what carries it) and that it is released (no arm touches
it). These helpers compute those facts; the task chooses the thresholds and states them
in its docstring. :func:`arms_touching` reads the simulator's contacts, so call it only
inside ``sim.privileged("evaluator")`` (the runtime never sees contacts).
"""

from __future__ import annotations

import mujoco
import numpy as np

from vlbc.compiler.geometry import Array, tilt_rad
from vlbc.runtime.sim.physics import Simulation

ARM_PREFIXES = ("left/", "right/")  # body-name prefixes of the two arms' bodies in the scene


def arms_touching(sim: Simulation, body: str) -> tuple[str, ...]:
    """Which arms (``left``/``right``) have a geom in contact with ``body``.

    Any geom of an arm counts (fingers, pads, links). Reads the simulator's contacts: call
    it only inside ``sim.privileged("evaluator")``.

    Args:
        sim: the simulation at the episode's end.
        body: the object's body name (``"spoon"``).

    Returns:
        The touching arms, sorted; empty when the object is released.
    """
    model, data = sim.model, sim.data
    target = model.body(body).id
    arms: set[str] = set()
    for i in range(data.ncon):
        contact = data.contact[i]
        b1, b2 = model.geom_bodyid[contact.geom1], model.geom_bodyid[contact.geom2]
        if target not in (b1, b2):
            continue
        other = b2 if b1 == target else b1
        root = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, model.body_rootid[other]) or ""
        arms.update(p.rstrip("/") for p in ARM_PREFIXES if root.startswith(p))
    return tuple(sorted(arms))


def resting_flat(T_world_object: Array, max_height_m: float, max_tilt_deg: float) -> bool:
    """Whether an object lies flat on the table: its frame low and its up axis near vertical.

    Args:
        T_world_object: the object's true pose (4, 4); its origin at its bottom, z up.
        max_height_m: the highest its origin may be above the table top (z = 0).
        max_tilt_deg: the largest angle between its z axis and the world vertical.

    Returns:
        True when both hold.
    """
    tilt_deg = float(np.degrees(tilt_rad(T_world_object)))
    return float(T_world_object[2, 3]) <= max_height_m and tilt_deg <= max_tilt_deg


def flex_touching_arms(sim: Simulation, flex_name: str) -> tuple[str, ...]:
    """Which arms have a geom in contact with the flex (the simulator's contacts: privileged)."""
    model, data = sim.model, sim.data
    flex = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_FLEX, flex_name)
    arms: set[str] = set()
    for i in range(data.ncon):
        contact = data.contact[i]
        if flex not in (int(contact.flex[0]), int(contact.flex[1])):
            continue
        for geom in (int(contact.geom[0]), int(contact.geom[1])):
            if geom < 0:
                continue
            root = model.body_rootid[model.geom_bodyid[geom]]
            name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, root) or ""
            arms.update(p.rstrip("/") for p in ARM_PREFIXES if name.startswith(p))
    return tuple(sorted(arms))
