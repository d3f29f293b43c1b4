"""Pictures of the anchor constructions on grounded masks (runtime/debug/anchor_images.py)."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest
from numpy.typing import NDArray

from vlbc.runtime.debug.anchor_images import _BGR, AnchorImages, anchor_picture
from vlbc.runtime.perception.observation import CameraObservation, intrinsics_from_fovy, look_at

H, W = 480, 640


def _observation(time_s: float = 0.0) -> CameraObservation:
    """A camera looking down at a flat object 0.8 m away (a constant depth frame)."""
    T_world_cam = look_at(np.array([-0.3, 0.0, 0.8]), np.zeros(3))
    depth_m = np.full((H, W), 0.8, np.float32)
    return CameraObservation(depth_m, intrinsics_from_fovy(W, H, 60.0), T_world_cam, time_s)


def _towel_mask() -> NDArray[np.bool_]:
    mask = np.zeros((H, W), np.uint8)
    corners = np.array([[220, 150], [430, 170], [420, 330], [210, 310]], np.int32)
    cv2.fillPoly(mask, [corners], 1)
    return mask.astype(bool)


def _cable_mask() -> NDArray[np.bool_]:
    t = np.linspace(-np.pi, np.pi, 400)
    curve = np.column_stack([320 + 40 * t - 90 * np.sin(t), 240 - 90 * np.cos(t)])
    mask = np.zeros((H, W), np.uint8)
    cv2.polylines(mask, [np.round(curve).astype(np.int32)], False, 1, thickness=7)
    return mask.astype(bool)


def _has_colour(picture: NDArray[np.uint8], bgr: tuple[int, int, int]) -> bool:
    return bool(np.all(picture == np.array(bgr, np.uint8), axis=2).any())


@pytest.mark.parametrize(
    ("mask", "kind", "anchor", "drawn"),
    [
        (_towel_mask(), "deformable", "corner", ("hull", "quad", "corner")),
        (_cable_mask(), "deformable", "quantile", ("skeleton", "curve", "corner")),
        (_towel_mask(), "rigid", "centroid", ("outline", "axis")),
    ],
    ids=["towel corners", "cable quantiles", "rigid axis"],
)
def test_each_anchor_kind_draws_its_own_construction(
    mask: NDArray[np.bool_], kind: str, anchor: str, drawn: tuple[str, ...]
) -> None:
    picture = anchor_picture(mask, _observation(), kind, anchor)
    assert picture.ndim == 3 and min(picture.shape[:2]) >= 360  # cropped to the mask, enlarged
    for part in drawn:
        assert _has_colour(picture, _BGR[part]), part


def test_the_writer_keeps_one_picture_per_object_per_period(tmp_path: Path) -> None:
    writer = AnchorImages(tmp_path / "pictures", period_s=1.0)
    writer.folder.mkdir(parents=True)
    for t_s in (0.0, 0.4, 1.1, 1.5, 2.2):
        writer.on_mask("the towel", _towel_mask(), _observation(t_s))
    names = sorted(p.name for p in (tmp_path / "pictures").iterdir())
    assert names == ["000000_the_towel.png", "001100_the_towel.png", "002200_the_towel.png"]
    assert writer.written == [tmp_path / "pictures" / n for n in names]


def test_an_empty_mask_writes_nothing(tmp_path: Path) -> None:
    writer = AnchorImages(tmp_path, period_s=0.0)
    writer.on_mask("the towel", np.zeros((H, W), bool), _observation())
    assert writer.written == [] and list(tmp_path.iterdir()) == []
