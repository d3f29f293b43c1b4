"""What lies inside an open container: particle centres within its walls, between floor and rim."""

from __future__ import annotations

import numpy as np

from vlbc.compiler.geometry import Array, invert_transform


def inside_container(
    points_m: Array, T_world_container: Array, inner_radius_m: float, height_m: float, square: bool = False
) -> np.ndarray:
    """Which points (n, 3) lie inside an upright open container at pose ``T_world_container`` (4, 4).

    Args:
        points_m: world points (n, 3), e.g. particle centres.
        T_world_container: the container's pose; its frame's origin is on the bottom's underside.
        inner_radius_m: radius inside the walls (half width when ``square``).
        height_m: the rim's height above the bottom's underside.
        square: an axis-aligned square section (walls at body x = ±r, y = ±r) instead of a round one.

    Returns:
        A boolean mask (n,).
    """
    T_container_world = invert_transform(T_world_container)
    local = (T_container_world[:3, :3] @ points_m.T).T + T_container_world[:3, 3]  # (n, 3)
    if square:
        within = np.max(np.abs(local[:, :2]), axis=1) < inner_radius_m
    else:
        within = np.linalg.norm(local[:, :2], axis=1) < inner_radius_m
    result: np.ndarray = within & (local[:, 2] > 0.0) & (local[:, 2] < height_m)
    return result
