"""The cranked scoop spoon (like a cake server) and the beads it scoops.

The spoon's head is a dustpan built from boxes (a thin floor plate, side walls and a back
wall, open at the front); a post at the back wall (the crank) raises the handle
:attr:`ScoopSpoonShape.crank_height_m` above the head, and a foot under the handle end
carries it, so the spoon lies steady on head and foot, its head floor level whenever the
handle is level. Beads are free spheres with sliding friction and no rolling friction:
grains that heap rather than flow.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vlbc.compiler.geometry import Array, invert_transform, make_transform, rot_z
from vlbc.runtime.sim.props.containers import SETTLE_GAP_M
from vlbc.runtime.sim.props.variants import Novel, Variants
from vlbc.runtime.sim.scene import BodySpec, GeomSpec

SPOON_RGBA = (0.9, 0.75, 0.2, 1.0)
BEAD_RGBA = (0.2, 0.45, 0.95, 1.0)
BEAD_RADIUS_M = 0.005
BEAD_MASS_KG = 0.003
BEAD_FRICTION = 0.4
BEAD_CONDIM = 4  # sliding and torsional friction: grains that slide stiffly but roll freely
BEAD_DAMPING = 0.002


@dataclass(frozen=True)
class ScoopSpoonShape:
    """A cranked spoon lying on the table: a dustpan head low, the handle raised on a crank.

    Body frame: x from the head (front, ``-head_length_m``) to the handle end, z up, origin on
    the table plane below the back edge of the head. The head is open at the front (body -x).
    """

    head_length_m: float
    head_width_m: float
    wall_height_m: float
    handle_length_m: float
    crank_height_m: float = 0.05
    handle_width_m: float = 0.018
    handle_height_m: float = 0.018
    plate_m: float = 0.002
    post_m: float = 0.008
    head_mass_kg: float = 0.03
    handle_mass_kg: float = 0.04


SPOONS: Variants[ScoopSpoonShape] = Variants(
    # A head of 40 x 65 mm with 20 mm walls carries a fifth of the 80 beads (a 35 x 50 mm one
    # carried about ten).
    ScoopSpoonShape(0.04, 0.065, 0.02, 0.16),
    # Each novel one differs by >= 25 % in a main dimension.
    wide_head=Novel(
        ScoopSpoonShape(0.04, 0.082, 0.02, 0.16, head_mass_kg=0.04), "head_width_m", "+26 % head width"
    ),
    deep_head=Novel(ScoopSpoonShape(0.04, 0.065, 0.026, 0.16), "wall_height_m", "+30 % wall height"),
    thick_handle=Novel(
        ScoopSpoonShape(0.04, 0.065, 0.02, 0.16, handle_width_m=0.024, handle_mass_kg=0.05),
        "handle_width_m",
        "+33 % handle width",
    ),
    # The handle's length moves the head away from (or towards) the footprint centroid.
    long_handle=Novel(
        ScoopSpoonShape(0.04, 0.065, 0.02, 0.21, handle_mass_kg=0.05),
        "handle_length_m",
        "handle 0.21 m: +31 %; the head 2.3 cm farther from the footprint centroid",
    ),
    short_handle=Novel(
        ScoopSpoonShape(0.04, 0.065, 0.02, 0.12, handle_mass_kg=0.03),
        "handle_length_m",
        "handle 0.12 m: -25 %; the head 2 cm nearer the footprint centroid",
    ),
)


def spoon_geoms(shape: ScoopSpoonShape) -> tuple[GeomSpec, ...]:
    """Head (plate, side walls, back wall), crank post, handle and foot in the body frame."""
    L, W, t, h = shape.head_length_m, shape.head_width_m, shape.plate_m, shape.wall_height_m
    m = shape.head_mass_kg / 4
    rgba = SPOON_RGBA
    plate = GeomSpec("box", (L / 2, W / 2, t / 2), pos=(-L / 2, 0.0, t / 2), mass_kg=m, rgba=rgba)
    walls = tuple(
        GeomSpec("box", (L / 2, t / 2, h / 2), pos=(-L / 2, y, h / 2), mass_kg=m, rgba=rgba)
        for y in (W / 2 - t / 2, -(W / 2 - t / 2))
    )
    back = GeomSpec("box", (t / 2, W / 2, h / 2), pos=(-t / 2, 0.0, h / 2), mass_kg=m, rgba=rgba)
    H, hw, hh, p = shape.crank_height_m, shape.handle_width_m / 2, shape.handle_height_m / 2, shape.post_m / 2
    post_mass = 0.2 * shape.handle_mass_kg
    crank = GeomSpec("box", (p, hw, H / 2), pos=(p, 0.0, H / 2), mass_kg=post_mass / 2, rgba=rgba)
    handle = GeomSpec(
        "box",
        (shape.handle_length_m / 2, hw, hh),
        pos=(shape.handle_length_m / 2, 0.0, H + hh),
        mass_kg=shape.handle_mass_kg - post_mass,
        rgba=rgba,
    )
    foot = GeomSpec(
        "box", (p, hw, H / 2), pos=(shape.handle_length_m - p, 0.0, H / 2), mass_kg=post_mass / 2, rgba=rgba
    )
    return (plate, *walls, back, crank, handle, foot)


def spoon(name: str, xy_m: tuple[float, float], yaw_rad: float, shape: ScoopSpoonShape) -> BodySpec:
    """The spoon lying on the table, its handle along the body's +x."""
    return BodySpec(name, spoon_geoms(shape), (xy_m[0], xy_m[1], SETTLE_GAP_M), yaw_rad)


def lip_body_m(shape: ScoopSpoonShape) -> Array:
    """Body-frame point (3,) at the bottom of the head's open front edge."""
    return np.array([-shape.head_length_m, 0.0, 0.0])


def head_centre_body_m(shape: ScoopSpoonShape) -> Array:
    """Body-frame point (3,) at the centre of the head."""
    return np.array([-shape.head_length_m / 2, 0.0, shape.wall_height_m / 2])


def spoon_pose(
    yaw_rad: float, pitch_deg: float, point_m: Array, point_body: Array, roll_deg: float = 0.0
) -> Array:
    """The spoon's body pose (4, 4) that puts the body point ``point_body`` (3,) at ``point_m`` (3,).

    ``pitch_deg`` > 0 lowers the head (the front) below the handle; ``roll_deg`` then turns
    the spoon about its own head-to-handle axis.
    """
    b, r = np.deg2rad(pitch_deg), np.deg2rad(roll_deg)
    # body x (head -> handle) tilts up by b: rotate about body y by -b
    R_pitch = np.array([[np.cos(b), 0.0, -np.sin(b)], [0.0, 1.0, 0.0], [np.sin(b), 0.0, np.cos(b)]])
    R_roll = np.array([[1.0, 0.0, 0.0], [0.0, np.cos(r), -np.sin(r)], [0.0, np.sin(r), np.cos(r)]])
    R = rot_z(yaw_rad) @ R_pitch @ R_roll
    return make_transform(point_m - R @ point_body, R)


def beads(centers_m: Array) -> tuple[BodySpec, ...]:
    """Free beads ``bead<i>`` at the given world positions (n, 3)."""
    geom = GeomSpec(
        "sphere",
        (BEAD_RADIUS_M,),
        mass_kg=BEAD_MASS_KG,
        rgba=BEAD_RGBA,
        friction=BEAD_FRICTION,
        condim=BEAD_CONDIM,
        priority=1,  # the beads' friction governs their contacts with the spoon and the bowls
        solref_s=0.02,
    )
    return tuple(
        BodySpec(f"bead{i}", (geom,), tuple(c), damping=BEAD_DAMPING) for i, c in enumerate(centers_m)
    )


def beads_on_head(points_m: Array, T_world_spoon: Array, shape: ScoopSpoonShape) -> np.ndarray:
    """Which bead centres (n, 3) lie on the spoon's head: over its plate, below its walls' tops."""
    T_spoon_world = invert_transform(T_world_spoon)
    local = (T_spoon_world[:3, :3] @ points_m.T).T + T_spoon_world[:3, 3]  # (n, 3)
    margin = BEAD_RADIUS_M
    result: np.ndarray = (
        (local[:, 0] > -shape.head_length_m - margin)
        & (local[:, 0] < margin)
        & (np.abs(local[:, 1]) < shape.head_width_m / 2)
        & (local[:, 2] > 0.0)
        & (local[:, 2] < shape.wall_height_m + 2 * BEAD_RADIUS_M)
    )
    return result
