"""What lies inside an open container: within the walls (round or square), between floor and rim."""

from __future__ import annotations

import numpy as np

from vlbc.compiler.geometry import make_transform, rot_z
from vlbc.runtime.sim.props.contents import inside_container


def test_points_count_inside_only_between_floor_rim_and_walls() -> None:
    T = make_transform(np.array([0.2, -0.1, 0.0]), rot_z(0.7))
    local = np.array(
        [
            [0.0, 0.0, 0.01],  # on the floor
            [0.029, 0.0, 0.05],  # near the wall
            [0.0, 0.0, -0.001],  # under the bottom
            [0.0, 0.0, 0.11],  # above the rim
            [0.0, 0.031, 0.05],  # beyond the wall
        ]
    )
    world = (T[:3, :3] @ local.T).T + T[:3, 3]
    assert inside_container(world, T, 0.03, 0.1).tolist() == [True, True, False, False, False]


def test_a_square_section_holds_its_corners() -> None:
    corner = np.array([[0.025, 0.025, 0.05]])
    T = np.eye(4)
    assert inside_container(corner, T, 0.03, 0.1, square=True).tolist() == [True]
    assert inside_container(corner, T, 0.03, 0.1).tolist() == [False]
