"""Perception: depth lifting, Alg. 1 orientation, rigid anchors and Alg. 2 deformable anchors.

Scenes are ray-cast analytically in numpy (table plane, yawed boxes, vertical cylinders) into a
640x480, 60 deg fovy camera 1.2 m above the table, looking down at the origin at an angle.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import cv2
import numpy as np
import pytest
from numpy.typing import NDArray

from vlbc.runtime.perception.anchors import (
    MASK_ANCHOR_SEEN_FRACTION,
    birdseye_mask,
    centroid_anchor,
    compute_anchor,
    contact_point_anchor,
    extent_m,
    linear_quantiles,
    object_point_sets,
    object_points,
    orientation_from_mask,
    rectangle_corners,
    resting_anchor,
    resting_plane_anchor,
    yaw_from_points,
)
from vlbc.runtime.perception.errors import ObjectLostError
from vlbc.runtime.perception.grounder import perturb_mask
from vlbc.runtime.perception.observation import (
    CameraObservation,
    StereoDepthErrors,
    intrinsics_from_fovy,
    look_at,
)
from vlbc.runtime.perception.orientation import axis_skew, orientation_estimate
from vlbc.runtime.perception.pointcloud import (
    backproject,
    lift_mask,
    lift_pixels,
    project_points,
    rays_to_plane,
    reliable_depth,
)

Array = NDArray[np.float64]
W, H = 640, 480
EYE_M = np.array([0.0, -0.7, 1.2])


# --------------------------------------------------------------------------- ray-cast scene


@dataclass(frozen=True)
class Box:
    center_m: tuple[float, float, float]
    half_m: tuple[float, float, float]
    yaw_rad: float = 0.0


@dataclass(frozen=True)
class Cylinder:
    center_xy_m: tuple[float, float]
    radius_m: float
    z_range_m: tuple[float, float]


def _rays(T_world_cam: Array, K: Array) -> Array:
    """World ray directions (H*W, 3) scaled so that the ray parameter equals the z-depth."""
    v, u = np.mgrid[0:H, 0:W]
    pix = np.stack([u.ravel(), v.ravel(), np.ones(H * W)], axis=1).astype(float)
    return (pix @ np.linalg.inv(K).T) @ T_world_cam[:3, :3].T


def _hit_box(o: Array, d: Array, box: Box) -> Array:
    c, s = np.cos(box.yaw_rad), np.sin(box.yaw_rad)
    R_world_box = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])
    o_l, d_l = (o - np.array(box.center_m)) @ R_world_box, d @ R_world_box
    half = np.array(box.half_m)
    with np.errstate(divide="ignore", invalid="ignore"):
        t1, t2 = (-half - o_l) / d_l, (half - o_l) / d_l
    t_near, t_far = np.minimum(t1, t2).max(axis=1), np.maximum(t1, t2).min(axis=1)
    return np.where((t_near <= t_far) & (t_near > 0), t_near, np.inf)


def _hit_cylinder(o: Array, d: Array, cyl: Cylinder) -> Array:
    rel = o[:2] - np.array(cyl.center_xy_m)
    a = d[:, 0] ** 2 + d[:, 1] ** 2
    b = 2 * (d[:, :2] @ rel)
    disc = b**2 - 4 * a * (rel @ rel - cyl.radius_m**2)
    t_side = (-b - np.sqrt(np.maximum(disc, 0))) / (2 * a)
    z_side = o[2] + t_side * d[:, 2]
    z0, z1 = cyl.z_range_m
    t_side = np.where((disc >= 0) & (z_side >= z0) & (z_side <= z1) & (t_side > 0), t_side, np.inf)
    t_cap = (z1 - o[2]) / d[:, 2]
    cap_xy = o[:2] + t_cap[:, None] * d[:, :2] - np.array(cyl.center_xy_m)
    t_cap = np.where((np.sum(cap_xy**2, axis=1) <= cyl.radius_m**2) & (t_cap > 0), t_cap, np.inf)
    return np.minimum(t_side, t_cap)


def render(objects: dict[int, list[Box | Cylinder]], eye_m: Array = EYE_M) -> tuple[CameraObservation, Array]:
    """Depth frame of the table (id 0) plus objects, and the (H, W) id image (-1 = no hit)."""
    K = intrinsics_from_fovy(W, H, 60.0)
    T_world_cam = look_at(eye_m, np.zeros(3))
    d = _rays(T_world_cam, K)
    o = T_world_cam[:3, 3]
    t_table = np.where(d[:, 2] < 0, -o[2] / d[:, 2], np.inf)
    depth, ids = t_table, np.where(np.isfinite(t_table), 0, -1)
    for obj_id, parts in objects.items():
        for part in parts:
            t = _hit_box(o, d, part) if isinstance(part, Box) else _hit_cylinder(o, d, part)
            closer = t < depth
            depth, ids = np.where(closer, t, depth), np.where(closer, obj_id, ids)
    depth_m = np.where(np.isfinite(depth), depth, 0.0).reshape(H, W).astype(np.float32)
    return CameraObservation(depth_m, K, T_world_cam, time_s=0.0), ids.reshape(H, W)


def mug(center_xy_m: tuple[float, float], yaw_rad: float) -> list[Box | Cylinder]:
    """A cylinder body (r 4 cm, h 10 cm) with a box handle (1.2 cm wide, 3 cm beyond the body) at yaw."""
    reach_m = 0.052  # handle centre from the body axis
    handle_xy = np.array(center_xy_m) + reach_m * np.array([np.cos(yaw_rad), np.sin(yaw_rad)])
    handle = Box((handle_xy[0], handle_xy[1], 0.06), (0.018, 0.006, 0.03), yaw_rad)
    return [Cylinder(center_xy_m, 0.04, (0.0, 0.10)), handle]


def angle_diff_deg(a: float, b: float) -> float:
    return float((a - b + 180.0) % 360.0 - 180.0)


# --------------------------------------------------------------------------- observation, lifting


def test_intrinsics_from_fovy_gives_focal_length_from_half_height_over_tan_half_fov() -> None:
    K = intrinsics_from_fovy(640, 480, 60.0)
    assert K[0, 0] == pytest.approx(240.0 / np.tan(np.radians(30.0)))
    assert K[1, 1] == pytest.approx(K[0, 0])
    assert (K[0, 2], K[1, 2]) == (319.5, 239.5)


def test_look_at_puts_the_target_on_the_optical_axis_with_image_y_pointing_down() -> None:
    T = look_at(EYE_M, np.zeros(3))
    assert np.allclose(T[:3, :3] @ T[:3, :3].T, np.eye(3))
    assert np.linalg.det(T[:3, :3]) == pytest.approx(1.0)
    obs = CameraObservation(np.ones((H, W), np.float32), intrinsics_from_fovy(W, H, 60.0), T, 0.0)
    assert np.allclose(project_points(np.zeros((1, 3)), obs), [[319.5, 239.5]])
    above, below = project_points(np.array([[0, 0, 0.1], [0, 0, -0.1]]), obs)
    assert above[1] < 239.5 < below[1]


def test_observation_reports_height_width_and_rejects_bad_shapes() -> None:
    obs, _ = render({})
    assert (obs.height, obs.width) == (480, 640)
    with pytest.raises(ValueError, match="rgb"):
        CameraObservation(obs.depth_m, obs.K, obs.T_world_cam, 0.0, rgb=np.zeros((4, 4, 3), np.uint8))


def test_lift_mask_recovers_table_points_at_zero_height_within_a_millimetre() -> None:
    obs, ids = render({})
    points = lift_mask(ids == 0, obs)
    assert len(points) == H * W - np.count_nonzero(ids == -1)
    assert np.abs(points[:, 2]).max() < 1e-3


def test_lift_mask_recovers_box_surface_points_within_two_millimetres() -> None:
    box = Box((0.05, 0.02, 0.05), (0.06, 0.03, 0.05), yaw_rad=np.radians(20))
    obs, ids = render({1: [box]})
    points = lift_mask(ids == 1, obs)
    c, s = np.cos(box.yaw_rad), np.sin(box.yaw_rad)
    local = (points - box.center_m) @ np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])
    outside = np.abs(local) - np.array(box.half_m)
    assert len(points) > 1000
    assert outside.max() < 2e-3
    assert np.abs(outside.max(axis=1)).max() < 2e-3  # every point lies on a face


def test_lift_mask_returns_every_masked_pixel_in_row_major_order_and_none_for_an_empty_mask() -> None:
    obs, ids = render({1: [Box((0.05, 0.02, 0.05), (0.06, 0.03, 0.05))]})
    mask = ids == 1
    rows, cols = np.nonzero(mask)
    expected = backproject(np.column_stack([cols, rows]).astype(float), obs.depth_m[rows, cols], obs)
    np.testing.assert_array_equal(lift_mask(mask, obs), expected)
    assert lift_mask(np.zeros_like(mask), obs).shape == (0, 3)


def test_lift_mask_skips_pixels_without_depth_return() -> None:
    obs, ids = render({})
    depth = obs.depth_m.copy()
    depth[:10] = 0.0
    depth[10:20] = np.inf
    holed = CameraObservation(depth, obs.K, obs.T_world_cam, 0.0)
    assert len(lift_mask(np.ones((H, W), bool), holed)) == np.count_nonzero(ids[20:] == 0)


def _dragged(
    obs: CameraObservation, mask: NDArray[np.bool_], band_px: int, nearer_m: float
) -> CameraObservation:
    """The observation as stereo matching leaves it next to an occluder: the leftmost ``band_px``
    columns of the mask get a depth ``nearer_m`` nearer than the occluder, as SGBM drags it."""
    depth = obs.depth_m.copy()
    cols = np.nonzero(mask.any(axis=0))[0]
    band = mask & (np.arange(W)[None, :] < cols.min() + band_px)
    depth[band] -= nearer_m
    # the occluder itself, just left of the mask, at that nearer depth
    rows = np.nonzero(mask.any(axis=1))[0]
    left = np.zeros_like(mask)
    left[rows.min() : rows.max() + 1, cols.min() - 8 : cols.min()] = True
    depth[left] = np.median(obs.depth_m[mask]) - nearer_m
    return CameraObservation(depth, obs.K, obs.T_world_cam, 0.0, stereo_errors=StereoDepthErrors())


def test_reliable_depth_is_every_valid_pixel_of_an_exact_depth_image() -> None:
    obs, _ = render({1: [Box((0.0, 0.0, 0.05), (0.05, 0.05, 0.05))]})
    assert np.array_equal(reliable_depth(obs), obs.valid_depth)


def test_reliable_stereo_depth_drops_the_near_side_of_a_depth_jump_and_keeps_the_far_side() -> None:
    obs, ids = render({1: [Box((0.0, 0.0, 0.05), (0.05, 0.05, 0.05))]})
    noisy = _dragged(obs, ids == 1, band_px=3, nearer_m=0.06)
    reliable = reliable_depth(noisy)
    rows = np.nonzero((ids == 1).any(axis=1))[0]
    first_col = np.nonzero((ids == 1).any(axis=0))[0].min()
    row = rows[len(rows) // 2]
    assert not reliable[row, first_col : first_col + 3].any()  # the dragged band
    last_col = np.nonzero(ids[row] == 1)[0].max()
    assert reliable[row, first_col + 8 : last_col - 3].all()  # the box beyond it, off its own far-side rim
    assert reliable[~noisy.valid_depth | (ids == 0)].sum() > 0.9 * np.count_nonzero(ids == 0)


def test_object_points_of_stereo_depth_keep_an_objects_height_despite_an_occluders_dragged_depth() -> None:
    box = Box((0.0, 0.0, 0.05), (0.05, 0.05, 0.05))
    obs, ids = render({1: [box]})
    noisy = _dragged(obs, ids == 1, band_px=3, nearer_m=0.06)
    hardened = extent_m(object_points(ids == 1, noisy, min_points=30), table_z_m=0.0)
    raw = extent_m(object_points(ids == 1, replace(noisy, stereo_errors=None)), table_z_m=0.0)
    assert abs(hardened[2] - 0.1) < 0.005
    assert raw[2] > 0.12  # what the dragged band did before


def test_project_points_inverts_lift_mask_to_the_exact_pixels() -> None:
    obs, ids = render({1: [Cylinder((0.0, 0.0), 0.05, (0.0, 0.08))]})
    mask = ids == 1
    uv = project_points(lift_mask(mask, obs), obs)
    rows, cols = np.nonzero(mask)
    assert np.abs(uv - np.column_stack([cols, rows])).max() < 1e-3


def test_lift_pixels_returns_the_world_point_under_a_pixel_and_nan_without_depth() -> None:
    obs, _ = render({})
    depth = obs.depth_m.copy()
    depth[:20, :20] = 0.0
    obs = CameraObservation(depth, obs.K, obs.T_world_cam, 0.0)
    points = lift_pixels(np.array([[319.5, 239.5], [5.0, 5.0]]), obs)
    assert np.allclose(points[0], [0.0, 0.0, 0.0], atol=2e-3)
    assert np.isnan(points[1]).all()


# --------------------------------------------------------------------------- grounder noise


def test_perturb_mask_with_zero_max_px_returns_the_same_mask() -> None:
    mask = np.zeros((100, 100), bool)
    mask[30:70, 20:80] = True
    assert np.array_equal(perturb_mask(mask, np.random.default_rng(0), 0), mask)


def test_perturb_mask_changes_only_pixels_within_max_px_of_the_boundary() -> None:
    mask = np.zeros((100, 100), bool)
    mask[30:70, 20:80] = True
    rng = np.random.default_rng(1)
    results = [perturb_mask(mask, rng, 3) for _ in range(20)]
    for noisy in results:
        assert noisy[33:67, 23:77].all()
        assert not noisy[:27].any() and not noisy[73:].any()
    sizes = {int(m.sum()) for m in results}
    assert max(sizes) > mask.sum() > min(sizes)


# --------------------------------------------------------------------------- Alg. 1


def disc_with_handle(theta_deg: float, center: tuple[int, int] = (320, 240)) -> NDArray[np.bool_]:
    """Disc (r 60 px) with a 90 px long, 14 px wide handle in image direction theta (x = col, y = row)."""
    img = np.zeros((H, W), np.uint8)
    cv2.circle(img, center, 60, 1, -1)
    a = np.array([np.cos(np.radians(theta_deg)), np.sin(np.radians(theta_deg))])
    n = np.array([-a[1], a[0]])
    c = np.array(center, float)
    quad = np.array([c + 40 * a + 7 * n, c + 150 * a + 7 * n, c + 150 * a - 7 * n, c + 40 * a - 7 * n])
    cv2.fillPoly(img, [np.rint(quad).astype(np.int32)], 1)
    return img.astype(bool)


@pytest.mark.parametrize("theta_deg", [0.0, 30.0, 135.0, 270.0])
def test_orientation_from_mask_points_along_the_narrow_handle_within_3_deg(theta_deg: float) -> None:
    assert abs(angle_diff_deg(orientation_from_mask(disc_with_handle(theta_deg)), theta_deg)) < 3.0


@pytest.mark.parametrize("theta_deg", [10.0, 100.0, 200.0, 300.0])
def test_orientation_from_mask_flips_with_the_object_when_rotated_by_180_deg(theta_deg: float) -> None:
    forward = orientation_from_mask(disc_with_handle(theta_deg))
    backward = orientation_from_mask(disc_with_handle(theta_deg + 180.0))
    assert abs(angle_diff_deg(backward, forward + 180.0)) < 3.0


@pytest.mark.parametrize("theta_deg", [0.0, 60.0, 225.0])
def test_orientation_from_mask_points_to_the_tip_of_a_wedge(theta_deg: float) -> None:
    a = np.array([np.cos(np.radians(theta_deg)), np.sin(np.radians(theta_deg))])
    n = np.array([-a[1], a[0]])
    c = np.array([320.0, 240.0])
    tri = np.array([c + 120 * a, c - 80 * a + 50 * n, c - 80 * a - 50 * n])
    img = np.zeros((H, W), np.uint8)
    cv2.fillPoly(img, [np.rint(tri).astype(np.int32)], 1)
    assert abs(angle_diff_deg(orientation_from_mask(img.astype(bool)), theta_deg)) < 3.0


def test_orientation_from_mask_returns_degrees_in_0_to_360() -> None:
    theta = orientation_from_mask(disc_with_handle(-45.0))
    assert 0.0 <= theta < 360.0
    assert theta == pytest.approx(315.0, abs=3.0)


def test_orientation_from_mask_raises_object_lost_on_an_empty_mask() -> None:
    with pytest.raises(ObjectLostError, match="empty"):
        orientation_from_mask(np.zeros((H, W), bool))


# --------------------------------------------------------------------------- rigid anchors


def test_birdseye_mask_columns_follow_world_x_and_rows_follow_world_y() -> None:
    xs, ys = np.meshgrid(np.linspace(0.0, 0.2, 101), np.linspace(0.0, 0.05, 26))
    points = np.column_stack([xs.ravel(), ys.ravel(), np.zeros(xs.size)])
    bev = birdseye_mask(points, resolution_m=0.002)
    rows, cols = np.nonzero(bev.mask)
    assert (cols.max() - cols.min() + 1) * 0.002 == pytest.approx(0.2, abs=0.005)
    assert (rows.max() - rows.min() + 1) * 0.002 == pytest.approx(0.05, abs=0.005)
    assert np.allclose(bev.pixel_to_world_xy(np.array([[cols.min(), rows.min()]])), [[0.0, 0.0]], atol=0.002)


def test_birdseye_mask_closes_holes_between_sparse_points() -> None:
    xs, ys = np.meshgrid(np.arange(0.0, 0.1, 0.006), np.arange(0.0, 0.1, 0.006))
    points = np.column_stack([xs.ravel(), ys.ravel(), np.zeros(xs.size)])
    bev = birdseye_mask(points, resolution_m=0.002)
    rows, cols = np.nonzero(bev.mask)
    assert bev.mask[rows.min() + 3 : rows.max() - 3, cols.min() + 3 : cols.max() - 3].all()


def _ring_with_far_wall_and_gap(centre_xy: tuple[float, float]) -> Array:
    """Points (N, 3) of a bowl's rim seen from an oblique camera: a 4 mm wide ring with an 8 mm
    gap, plus the visible far half of its inner wall (its near half and floor hidden)."""
    angles = np.linspace(0.0, 2 * np.pi, 720, endpoint=False)
    ring = angles[np.abs(angles - np.pi / 2) > 0.08]  # (M,) the gap: 8 mm at r = 0.05 m
    wall = angles[(angles > np.pi) & (angles < 2 * np.pi)]
    rim = np.vstack([r * np.column_stack([np.cos(ring), np.sin(ring)]) for r in (0.05, 0.048, 0.046)])
    inner = np.vstack([r * np.column_stack([np.cos(wall), np.sin(wall)]) for r in (0.044, 0.04, 0.036)])
    xy = np.vstack([rim, inner]) + np.array(centre_xy)
    return np.column_stack([xy, np.full(len(xy), 0.03)])


def test_birdseye_mask_filled_fills_the_hole_inside_a_closed_outline() -> None:
    angles = np.linspace(0.0, 2 * np.pi, 400, endpoint=False)
    ring = np.column_stack([0.05 * np.cos(angles), 0.05 * np.sin(angles), np.zeros(len(angles))])
    bev = birdseye_mask(ring, resolution_m=0.002)
    filled = bev.filled()
    assert bev.mask.sum() < 0.2 * filled.mask.sum()
    assert filled.mask.sum() * 0.002**2 == pytest.approx(np.pi * 0.05**2, rel=0.1)


def test_centroid_anchor_of_a_bowl_rim_with_a_gap_is_its_centre_not_its_visible_far_wall() -> None:
    centre = centroid_anchor(_ring_with_far_wall_and_gap((0.1, -0.2)))
    assert np.abs(centre[:2] - [0.1, -0.2]).max() < 1.5e-3


@pytest.mark.parametrize("yaw_deg", [0.0, 30.0, 135.0, 270.0])
def test_yaw_from_points_recovers_a_rendered_mug_handle_direction_within_3_deg(yaw_deg: float) -> None:
    obs, ids = render({1: mug((0.03, 0.05), np.radians(yaw_deg))})
    points = lift_mask(ids == 1, obs)
    yaw = yaw_from_points(points)
    assert -np.pi < yaw <= np.pi
    assert abs(angle_diff_deg(np.degrees(yaw), yaw_deg)) < 3.0


def test_centroid_anchor_moves_by_the_object_translation_within_3_mm() -> None:
    def centroid(xy: tuple[float, float]) -> Array:
        obs, ids = render({1: [Cylinder(xy, 0.04, (0.0, 0.12))]})
        return centroid_anchor(lift_mask(ids == 1, obs))

    before, after = centroid((0.0, 0.0)), centroid((0.12, 0.08))
    assert np.abs((after - before) - [0.12, 0.08, 0.0]).max() < 3e-3
    assert np.abs(before[:2]).max() < 3e-3  # on the cylinder's axis, not pulled towards the camera
    assert before[2] == pytest.approx(0.06, abs=5e-3)


def test_contact_point_anchor_lies_on_the_table_at_the_objects_front() -> None:
    obs, ids = render({1: [Cylinder((0.05, 0.02), 0.04, (0.0, 0.10))]})
    point = contact_point_anchor(lift_mask(ids == 1, obs), np.array([0.0, -1.0]))
    assert point[2] == 0.0
    assert np.abs(point[:2] - [0.05, 0.02 - 0.04]).max() < 3e-3


def test_contact_point_anchor_falls_back_to_the_lowest_points_above_a_raised_base() -> None:
    obs, ids = render({1: [Box((0.0, 0.0, 0.08), (0.05, 0.05, 0.03))]})  # floating 5 cm above the table
    point = contact_point_anchor(lift_mask(ids == 1, obs), np.array([0.0, -1.0]), table_z_m=0.0)
    assert point[1] == pytest.approx(-0.05, abs=3e-3)
    assert point[2] == 0.0


def test_extent_m_measures_a_box_size_along_x_y_z_within_5_mm() -> None:
    obs, ids = render({1: [Box((0.0, 0.0, 0.06), (0.08, 0.04, 0.06))]})
    size = extent_m(lift_mask(ids == 1, obs))
    assert np.abs(size[:2] - [0.16, 0.08]).max() < 5e-3
    # The front face is seen at a grazing angle: its lowest pixel row lies 6.7 mm above the table.
    assert size[2] == pytest.approx(0.12, abs=8e-3)


def test_compute_anchor_measures_a_resting_objects_height_from_the_table_within_1_mm() -> None:
    obs, ids = render({1: [Box((0.0, 0.0, 0.06), (0.08, 0.04, 0.06))]})
    anchor = compute_anchor(ids == 1, obs, "centroid", orientation=False)
    assert anchor.extent_m[2] == pytest.approx(0.12, abs=1e-3)
    assert anchor.position_m[2] == pytest.approx(0.06, abs=1e-3)


def test_compute_anchor_measures_a_lifted_objects_height_from_its_visible_points() -> None:
    obs, ids = render({1: [Box((0.0, 0.0, 0.10), (0.08, 0.04, 0.04))]})  # 6 cm above the table
    anchor = compute_anchor(ids == 1, obs, "centroid", orientation=False)
    assert anchor.extent_m[2] == pytest.approx(0.08, abs=8e-3)
    assert anchor.extent_m[2] < 0.08 + 1e-6


def test_extent_m_ignores_isolated_outlier_points() -> None:
    obs, ids = render({1: [Box((0.0, 0.0, 0.06), (0.08, 0.04, 0.06))]})
    points = lift_mask(ids == 1, obs)
    outliers = np.array([[0.3, 0.3, 0.3], [0.31, -0.3, 0.35], [-0.5, 0.0, 0.2]])
    assert np.array_equal(extent_m(np.vstack([points, outliers])), extent_m(points))


def test_compute_anchor_returns_centroid_yaw_extent_and_point_count() -> None:
    obs, ids = render({1: mug((-0.05, 0.03), np.radians(60.0))})
    anchor = compute_anchor(ids == 1, obs, "centroid", orientation=True)
    assert anchor.yaw_rad is not None
    assert abs(angle_diff_deg(np.degrees(anchor.yaw_rad), 60.0)) < 3.0
    assert np.linalg.norm(anchor.position_m[:2] - [-0.05, 0.03]) < 0.02
    assert anchor.n_points == np.count_nonzero(ids == 1)
    assert anchor.extent_m[2] == pytest.approx(0.10, abs=5e-3)


def test_compute_anchor_without_orientation_leaves_yaw_none_and_contact_point_on_table() -> None:
    obs, ids = render({1: [Cylinder((0.0, 0.1), 0.03, (0.0, 0.08))]})
    anchor = compute_anchor(ids == 1, obs, "contact_point", orientation=False, toward_xy=(0.0, -1.0))
    assert anchor.yaw_rad is None
    assert np.abs(anchor.position_m - [0.0, 0.07, 0.0]).max() < 3e-3


@pytest.mark.parametrize("yaw_deg", [0.0, 135.0, 270.0])
def test_compute_anchor_under_1_px_mask_noise_keeps_yaw_within_4_deg_and_contact_within_3_mm(
    yaw_deg: float,
) -> None:
    obs, ids = render({1: mug((0.03, 0.05), np.radians(yaw_deg))})
    rng = np.random.default_rng(7)
    for _ in range(6):
        mask = perturb_mask(ids == 1, rng, 1)
        oriented = compute_anchor(mask, obs, "centroid", orientation=True)
        contact = compute_anchor(mask, obs, "contact_point", orientation=False)
        assert oriented.yaw_rad is not None
        assert abs(angle_diff_deg(np.degrees(oriented.yaw_rad), yaw_deg)) < 4.0
        assert np.abs(contact.position_m - [0.03, 0.05 - 0.04, 0.0]).max() < 3e-3


def test_contact_point_ignores_table_pixels_bled_into_a_dilated_mask() -> None:
    obs, ids = render({1: [Cylinder((0.0, 0.05), 0.04, (0.0, 0.10))]})
    dilated = cv2.dilate((ids == 1).astype(np.uint8), np.ones((7, 7), np.uint8)).astype(bool)
    anchor = compute_anchor(dilated, obs, "contact_point", orientation=False)
    exact = compute_anchor(ids == 1, obs, "contact_point", orientation=False)
    assert np.abs(anchor.position_m - [0.0, 0.01, 0.0]).max() < 3e-3
    assert np.abs(anchor.extent_m - exact.extent_m).max() < 1e-3  # the table ring is not counted


def test_contact_point_of_a_mug_is_under_its_body_not_under_a_handle_pointing_forward() -> None:
    obs, ids = render({1: mug((0.03, 0.05), np.radians(270.0))})
    dilated = cv2.dilate((ids == 1).astype(np.uint8), np.ones((5, 5), np.uint8)).astype(bool)
    anchor = compute_anchor(dilated, obs, "contact_point", orientation=False)
    assert np.abs(anchor.position_m - [0.03, 0.01, 0.0]).max() < 3e-3


def test_compute_anchor_ignores_points_below_the_table() -> None:
    obs, ids = render({1: [Cylinder((0.0, 0.0), 0.03, (0.0, 0.08))]})
    mask = (ids == 1) | (ids == 0)
    depth = np.where(ids == 0, obs.depth_m * 1.1, obs.depth_m).astype(np.float32)  # table pushed below z=0
    sunk = CameraObservation(depth, obs.K, obs.T_world_cam, 0.0)
    anchor = compute_anchor(mask, sunk, "centroid", orientation=False)
    assert anchor.n_points == np.count_nonzero(ids == 1)


def test_compute_anchor_raises_object_lost_naming_the_empty_mask() -> None:
    obs, _ = render({})
    with pytest.raises(ObjectLostError, match="the mask is empty") as info:
        compute_anchor(np.zeros((H, W), bool), obs, "centroid", orientation=False, prompt="red mug")
    assert info.value.prompt == "red mug"
    assert str(info.value).startswith("object 'red mug' lost")


def test_compute_anchor_raises_object_lost_when_too_few_points_have_depth() -> None:
    obs, _ = render({})
    mask = np.zeros((H, W), bool)
    mask[240, 300:310] = True
    with pytest.raises(ObjectLostError, match=r"only 10 valid 3-D point\(s\) in the mask, need 30"):
        compute_anchor(mask, obs, "centroid", orientation=False)


def test_compute_anchor_rejects_an_unknown_anchor_kind() -> None:
    obs, ids = render({1: [Cylinder((0.0, 0.0), 0.03, (0.0, 0.08))]})
    with pytest.raises(ValueError, match="contact_point"):
        compute_anchor(ids == 1, obs, "top", orientation=False)


# --------------------------------------------------------------------------- Alg. 2


def _expected_order(corners: Array) -> Array:
    d = corners - corners.mean(axis=0)
    ordered = corners[np.argsort(np.arctan2(d[:, 1], d[:, 0]))]
    return np.roll(ordered, -int(np.argmin(np.linalg.norm(ordered, axis=1))), axis=0)


@pytest.mark.parametrize("angle_deg", [0.0, 25.0, 70.0])
def test_rectangle_corners_returns_four_ordered_corners_of_a_rotated_rectangle_within_3_px(
    angle_deg: float,
) -> None:
    true = cv2.boxPoints(((320.0, 240.0), (220.0, 130.0), angle_deg)).astype(np.float64)
    img = np.zeros((H, W), np.uint8)
    cv2.fillPoly(img, [np.rint(true).astype(np.int32)], 1)
    mask = img.astype(bool)
    mask[200:204, 300:304] = False  # a small segmentation hole
    corners = rectangle_corners(mask)
    assert corners.shape == (4, 2)
    assert np.abs(corners - _expected_order(true)).max() < 3.0


def test_rectangle_corners_start_near_the_image_origin_and_turn_by_increasing_polar_angle() -> None:
    true = cv2.boxPoints(((300.0, 260.0), (180.0, 100.0), 15.0)).astype(np.float64)
    img = np.zeros((H, W), np.uint8)
    cv2.fillPoly(img, [np.rint(true).astype(np.int32)], 1)
    corners = rectangle_corners(img.astype(bool))
    d = corners - corners.mean(axis=0)
    angles = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
    assert np.all(np.diff(angles) > 0)
    assert np.argmin(np.linalg.norm(corners, axis=1)) == 0


def _polyline_arc_position(points: Array, polyline: Array) -> tuple[Array, Array]:
    """Distance of each point (N, 2) to a polyline and its arc-length coordinate on it."""
    seg_start, seg_vec = polyline[:-1], np.diff(polyline, axis=0)
    seg_len = np.linalg.norm(seg_vec, axis=1)
    offsets = np.concatenate([[0.0], np.cumsum(seg_len)])
    t = np.clip(np.einsum("nsk,sk->ns", points[:, None] - seg_start, seg_vec) / seg_len**2, 0, 1)
    closest = seg_start + t[..., None] * seg_vec  # (N, S, 2)
    dist = np.linalg.norm(points[:, None] - closest, axis=2)
    best = np.argmin(dist, axis=1)
    rows = np.arange(len(points))
    return dist[rows, best], offsets[best] + t[rows, best] * seg_len[best]


POLYLINE = np.array([[60.0, 400.0], [250.0, 120.0], [420.0, 330.0], [580.0, 90.0]])


def _cable_mask() -> NDArray[np.bool_]:
    img = np.zeros((H, W), np.uint8)
    cv2.polylines(img, [POLYLINE.astype(np.int32)], False, 1, thickness=7)
    return img.astype(bool)


def test_linear_quantiles_with_endpoint_returns_both_endpoints_and_even_spacing() -> None:
    points = linear_quantiles(_cable_mask(), 7, endpoint=True)
    dist, arc = _polyline_arc_position(points, POLYLINE)
    length = float(np.sum(np.linalg.norm(np.diff(POLYLINE, axis=0), axis=1)))
    assert points.shape == (7, 2)
    assert np.linalg.norm(points[0] - POLYLINE[0]) < 6.0
    assert np.linalg.norm(points[-1] - POLYLINE[-1]) < 6.0
    assert dist.max() < 4.0
    assert np.abs(np.diff(arc) - length / 6).max() < 8.0


def test_linear_quantiles_follow_the_paper_fractions_k_minus_1_over_k() -> None:
    points = linear_quantiles(_cable_mask(), 4)
    _, arc = _polyline_arc_position(points, POLYLINE)
    length = float(np.sum(np.linalg.norm(np.diff(POLYLINE, axis=0), axis=1)))
    assert np.linalg.norm(points[0] - POLYLINE[0]) < 6.0
    assert np.abs(arc - np.arange(4) / 4 * length).max() < 8.0


def test_linear_quantiles_start_at_the_end_nearest_the_image_origin() -> None:
    img = np.zeros((H, W), np.uint8)
    cv2.line(img, (600, 450), (40, 30), 1, thickness=5)
    points = linear_quantiles(img.astype(bool), 3, endpoint=True)
    assert np.linalg.norm(points[0] - [40, 30]) < 5.0
    assert np.linalg.norm(points[1] - [320, 240]) < 5.0
    assert np.linalg.norm(points[2] - [600, 450]) < 5.0


def test_linear_quantiles_ignore_short_skeleton_spurs() -> None:
    img = np.zeros((H, W), np.uint8)
    cv2.line(img, (50, 240), (590, 240), 1, thickness=9)
    cv2.line(img, (320, 240), (320, 215), 1, thickness=5)  # a bump on the cable
    points = linear_quantiles(img.astype(bool), 5, endpoint=True)
    assert np.abs(points[:, 1] - 240).max() < 3.0
    assert np.abs(np.diff(points[:, 0]) - 135.0).max() < 6.0


def test_linear_quantiles_ignore_a_separate_noise_blob() -> None:
    img = np.zeros((H, W), np.uint8)
    cv2.line(img, (100, 100), (500, 100), 1, thickness=7)
    cv2.circle(img, (300, 350), 12, 1, -1)
    points = linear_quantiles(img.astype(bool), 3, endpoint=True)
    assert np.abs(points[:, 1] - 100).max() < 2.0
    assert np.abs(points[:, 0] - [100, 300, 500]).max() < 5.0


def test_linear_quantiles_raise_object_lost_on_an_empty_mask() -> None:
    with pytest.raises(ObjectLostError):
        linear_quantiles(np.zeros((H, W), bool), 4)


@pytest.mark.parametrize("theta_deg", [0.0, 135.0])
def test_a_narrow_handle_decides_the_front(theta_deg: float) -> None:
    estimate = orientation_estimate(disc_with_handle(theta_deg))
    assert estimate.front_decided and abs(angle_diff_deg(estimate.theta_deg, theta_deg)) < 3.0


def test_an_ellipse_leaves_the_front_undecided_but_finds_its_axis() -> None:
    img = np.zeros((H, W), np.uint8)
    cv2.ellipse(img, (320, 240), (120, 50), 30.0, 0, 360, 1, -1)
    estimate = orientation_estimate(img.astype(bool))
    assert not estimate.front_decided
    assert min(abs(angle_diff_deg(estimate.theta_deg, a)) for a in (30.0, 210.0)) < 3.0


def test_the_area_of_a_disc_with_a_handle_trails_off_towards_the_handle() -> None:
    mask = disc_with_handle(0.0)
    assert axis_skew(mask, np.array([1.0, 0.0])) > 0.2
    assert axis_skew(mask, np.array([-1.0, 0.0])) < -0.2


def test_rays_to_plane_meet_the_table_where_the_depth_image_does() -> None:
    obs, _ = render({})
    uv = np.array([[100.0, 400.0], [320.0, 240.0], [600.0, 300.0]])
    np.testing.assert_allclose(rays_to_plane(uv, 0.0, obs), lift_pixels(uv, obs, window_px=0), atol=2e-3)


def _noisy_stereo(obs: CameraObservation, noise_m: float, seed: int = 0) -> CameraObservation:
    """The observation's depth with Gaussian noise, marked as stereo depth."""
    rng = np.random.default_rng(seed)
    depth = (obs.depth_m + rng.normal(0.0, noise_m, obs.depth_m.shape)).astype(np.float32)
    return CameraObservation(depth, obs.K, obs.T_world_cam, 0.0, stereo_errors=StereoDepthErrors())


def test_a_flat_object_under_stereo_depth_gets_its_footprint_from_its_mask_on_a_plane() -> None:
    pen = Box((0.02, 0.05, 0.008), (0.07, 0.008, 0.008), yaw_rad=np.radians(-60.0))
    obs, ids = render({1: [pen]})
    sets = object_point_sets(ids == 1, _noisy_stereo(obs, 0.004))
    assert sets.on_plane
    np.testing.assert_allclose(sets.footprint[:, 2], sets.footprint[0, 2])  # one plane
    assert 0.004 < sets.footprint[0, 2] < 0.012  # about the pen's mid-height


def test_a_lying_pens_axis_and_tip_survive_stereo_depth_noise() -> None:
    pen = Box((0.02, 0.05, 0.008), (0.07, 0.008, 0.008), yaw_rad=np.radians(-60.0))
    obs, ids = render({1: [pen]})
    anchor = compute_anchor(ids == 1, _noisy_stereo(obs, 0.004), "contact_point", True, toward_xy=(0.0, -1.0))
    axis_deg = np.degrees(anchor.yaw_rad)
    assert min(abs(angle_diff_deg(axis_deg, a)) for a in (-60.0, 120.0)) < 3.0
    tip = np.array([0.02, 0.05]) + 0.07 * np.array([np.cos(np.radians(-60.0)), np.sin(np.radians(-60.0))])
    assert np.linalg.norm(anchor.position_m[:2] - tip) < 0.012  # the foremost corner, within the half-width


def test_a_tall_object_under_stereo_depth_keeps_its_depth_footprint() -> None:
    obs, ids = render({1: mug((0.0, 0.0), 0.0)})
    assert not object_point_sets(ids == 1, _noisy_stereo(obs, 0.002)).on_plane


# --------------------------------------------------------------------------- an occluded lens


def _lying_bottle() -> list[Box | Cylinder]:
    """A lying bottle-sized box (20 x 8 x 8 cm) turned 30 deg, resting on the table."""
    return [Box((0.05, 0.02, 0.04), (0.10, 0.04, 0.04), yaw_rad=np.radians(30.0))]


def _occluded_in_the_other_lens(obs: CameraObservation, mask: NDArray[np.bool_]) -> CameraObservation:
    """Stereo depth where the other lens saw an arm in front of the object: its mask's far half
    takes the arm's depth, 0.35 m nearer the camera."""
    depth = obs.depth_m.copy()
    rows = np.nonzero(mask.any(axis=1))[0]
    far_half = mask & (np.arange(H)[:, None] < np.median(rows))
    depth[far_half] -= 0.35
    return CameraObservation(depth, obs.K, obs.T_world_cam, 0.0, stereo_errors=StereoDepthErrors())


def test_a_resting_objects_mask_on_the_plane_of_its_mid_height_finds_its_centre_and_axis() -> None:
    obs, ids = render({1: _lying_bottle()})
    anchor = resting_plane_anchor(ids == 1, obs, 0.08, True)
    assert anchor.from_mask and anchor.extent_m[2] == 0.08 and anchor.position_m[2] == pytest.approx(0.04)
    assert np.linalg.norm(anchor.position_m[:2] - [0.05, 0.02]) < 0.006
    assert min(abs(angle_diff_deg(np.degrees(anchor.yaw_rad), a)) for a in (30.0, -150.0)) < 6.0


def test_a_resting_objects_stereo_anchor_through_an_occluder_gives_way_to_its_mask_on_a_plane() -> None:
    obs, ids = render({1: _lying_bottle()})
    occluded = _occluded_in_the_other_lens(obs, ids == 1)
    stereo = compute_anchor(ids == 1, occluded, "centroid", True)
    assert np.linalg.norm(stereo.position_m[:2] - [0.05, 0.02]) > 0.03  # the arm's depth pulls it off
    chosen = resting_anchor(stereo, ids == 1, occluded, 0.08, True)
    assert chosen.from_mask and np.linalg.norm(chosen.position_m[:2] - [0.05, 0.02]) < 0.006


def test_a_resting_objects_stereo_anchor_is_kept_where_both_lenses_see_it() -> None:
    obs, ids = render({1: _lying_bottle()})
    stereo_obs = _noisy_stereo(obs, 0.002)
    stereo = compute_anchor(ids == 1, stereo_obs, "centroid", True)
    assert resting_anchor(stereo, ids == 1, stereo_obs, 0.08, True) is stereo


def test_an_anchor_from_the_mask_alone_asks_later_views_to_show_nearly_all_of_it() -> None:
    obs, ids = render({1: _lying_bottle()})
    from_mask = resting_plane_anchor(ids == 1, obs, 0.08, False)
    stereo = compute_anchor(ids == 1, obs, "centroid", False)
    assert from_mask.seen_fraction(0.6) == MASK_ANCHOR_SEEN_FRACTION and stereo.seen_fraction(0.6) == 0.6
    demo = replace(stereo, mask_view=from_mask)
    assert demo.like(from_mask) is from_mask and demo.like(stereo) is demo


BOTTLE_XY_M = (0.05, 0.02)
BOTTLE = [Cylinder(BOTTLE_XY_M, 0.037, (0.0, 0.08)), Cylinder(BOTTLE_XY_M, 0.015, (0.08, 0.11))]  # body, neck


@pytest.mark.parametrize("eye_m", [(0.0, -0.7, 1.2), (0.0, 0.7, 1.2), (-0.6, 0.0, 0.9), (0.6, 0.3, 0.8)])
def test_a_view_independent_centroid_finds_a_bottles_axis_from_any_side_within_2_mm(
    eye_m: tuple[float, float, float],
) -> None:
    obs, ids = render({1: BOTTLE}, np.array(eye_m))
    anchor = compute_anchor(ids == 1, obs, "centroid", False, view_independent=True)
    assert np.abs(anchor.position_m[:2] - BOTTLE_XY_M).max() < 2e-3


def test_the_area_centroid_of_a_bottle_seen_from_low_down_lies_towards_the_camera() -> None:
    obs, ids = render({1: BOTTLE}, np.array([-0.6, 0.0, 0.9]))
    anchor = compute_anchor(ids == 1, obs, "centroid", False)
    assert anchor.position_m[0] - BOTTLE_XY_M[0] < -3e-3  # the camera stands at -x


def test_a_resting_anchor_with_an_implausibly_high_stereo_top_comes_from_its_mask_on_a_plane() -> None:
    obs, ids = render({1: [Cylinder((0.05, 0.02), 0.03, (0.0, 0.02))]})  # a 2 cm tall lying object
    seen = compute_anchor(ids == 1, obs, "centroid", False)
    tall = replace(
        seen, position_m=seen.position_m + np.array([0.0, 0.0, 0.02]), extent_m=seen.extent_m * 2.5
    )
    assert resting_anchor(tall, ids == 1, obs, 0.02, False) is tall  # x-y agree: stereo kept
    from_mask = resting_anchor(tall, ids == 1, obs, 0.02, False, max_top_m=0.05)  # top at 5.5 cm
    assert from_mask.from_mask and from_mask.extent_m[2] == 0.02
    assert np.abs(from_mask.position_m[:2] - [0.05, 0.02]).max() < 5e-3
