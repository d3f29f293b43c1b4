"""Object-centric geometric anchors (paper Sec. "Object-Centric Geometric Anchoring").

Rigid objects: a representative point (robust point-cloud centroid or the foremost
object–table contact point), an optional yaw from image moments (Alg. 1,
:mod:`~vlbc.runtime.perception.orientation`) applied to a bird's-eye rasterisation of the
object's points (:mod:`~vlbc.runtime.perception.birdseye`), and a robust extent for size
changes. Deformable objects (Alg. 2, :mod:`~vlbc.runtime.perception.deformable`): four
ordered corners of a rectangular mask, or K points at arc-length quantiles along the
principal curve of a linear mask. The public names of those modules are importable from
here too.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from vlbc.runtime.perception.birdseye import (
    MIN_FOOTPRINT_POINTS,
    TABLE_CLEARANCE_M,
    BirdseyeMask,
    birdseye_mask,
    footprint_elongation,
    raised_points,
    yaw_estimate_from_points,
    yaw_from_points,
)
from vlbc.runtime.perception.deformable import (
    arc_length_quantiles,
    largest_component,
    linear_quantiles,
    order_corners,
    principal_path,
    rectangle_corners,
    smooth_mask,
    smooth_path,
)
from vlbc.runtime.perception.errors import ObjectLostError
from vlbc.runtime.perception.observation import CameraObservation
from vlbc.runtime.perception.orientation import (
    Array,
    Mask,
    largest_contour,
    orientation_from_mask,
    principal_axis,
)
from vlbc.runtime.perception.pointcloud import lift_mask, rays_to_plane, reliable_depth

__all__ = [
    "ANCHOR_KINDS",
    "FOOTPRINT_MODES",
    "MIN_FOOTPRINT_POINTS",
    "TABLE_CLEARANCE_M",
    "BirdseyeMask",
    "ObjectAnchor",
    "ObjectPoints",
    "arc_length_quantiles",
    "birdseye_mask",
    "centroid_anchor",
    "compute_anchor",
    "contact_point_anchor",
    "extent_m",
    "footprint_elongation",
    "footprint_mode",
    "height_range",
    "largest_component",
    "largest_contour",
    "linear_quantiles",
    "object_point_sets",
    "object_points",
    "order_corners",
    "orientation_from_mask",
    "plane_contact_point",
    "plane_footprint",
    "principal_axis",
    "principal_path",
    "raised_points",
    "rectangle_corners",
    "robust_range",
    "smooth_mask",
    "smooth_path",
    "yaw_estimate_from_points",
    "yaw_from_points",
]

ANCHOR_KINDS = ("centroid", "contact_point", "corner", "quantile")
BELOW_TABLE_TOLERANCE_M = 0.005
RESTING_BAND_M = 0.01  # an object seen this close to the table rests on it
OUTLIER_GAP_M = 0.03  # an empty slab this wide separates outliers from the object (> point spacing)
MIN_ELONGATION = 1.15  # below it a footprint is round: its principal axis (Alg. 1) is noise
CENTROID_CLOSE_PX = 6
"""The centroid's footprint is closed over gaps up to about 2 x 6 pixels (24 mm at 2 mm) before its
holes are filled: a bowl's rim ring, seen from P1's oblique camera, leaves gaps of 8-10 mm, and the
ring's visible far inner wall moved the demo bowl's centroid 7 mm from its centre."""
FLAT_MAX_HEIGHT_M = 0.03
"""With stereo depth, an object whose top is at most this high (a lying pen, a cap, a spoon) gets
its footprint from its mask carried onto a plane (:func:`plane_footprint`): stereo turned a
lying cap's bird's-eye axis by 30 degrees and moved a pen's contact point by 15 mm."""


def height_range(points: Array, table_z_m: float | None = None) -> tuple[float, float]:
    """Robust lowest and highest z of points (N, 3) (see :func:`robust_range`).

    With ``table_z_m``, an object whose lowest visible point is within
    :data:`RESTING_BAND_M` of the table is taken to rest on it, so its bottom is the table
    height itself rather than its lowest visible pixel row (which lies up to one pixel
    footprint higher, depending on the view).
    """
    z_lo, z_hi = robust_range(points[:, 2])
    if table_z_m is not None and z_lo <= table_z_m + RESTING_BAND_M:
        z_lo = table_z_m
    return z_lo, z_hi


def centroid_anchor(
    points: Array,
    table_z_m: float | None = None,
    footprint_points: Array | None = None,
    camera_xy_m: Array | None = None,
    resolution_m: float = 0.002,
) -> Array:
    """Robust, viewpoint-stable centroid (3,) of an object's visible points (N, 3).

    (x, y) is the centroid of the object's bird's-eye footprint with its holes filled (the
    top-down analogue of the paper's 2-D mask centroid: the visible sides project onto the
    footprint's rim, so the point does not drift towards the camera as a median of the points
    would, nor away from it when a bowl's far inner wall is the only inside seen); z is the
    middle of the robust height range (see :func:`height_range`). With ``table_z_m`` the
    footprint leaves out points on the table (see :func:`raised_points`). ``footprint_points``
    (M, 3), when given, are the points whose (x, y) make the footprint (see
    :class:`ObjectPoints`); by default ``points``. With ``camera_xy_m`` (2,), the camera's
    position on the table plane, the object is taken to be round and its centre comes from
    its footprint's near edge and width (:func:`round_centre_xy`), independent of the view;
    without it, the area centroid, whose pull towards the camera cancels in a change between
    two views from one camera (Eq. 7).
    """
    xy_points = points if footprint_points is None else footprint_points
    footprint = xy_points if table_z_m is None else raised_points(xy_points, table_z_m)
    bev = birdseye_mask(footprint, resolution_m, close_px=CENTROID_CLOSE_PX).filled()
    m = cv2.moments(bev.mask.astype(np.uint8), binaryImage=True)
    xy_m = bev.pixel_to_world_xy(np.array([[m["m10"] / m["m00"], m["m01"] / m["m00"]]]))[0]  # (2,)
    if camera_xy_m is not None:
        xy_m = round_centre_xy(bev, xy_m, camera_xy_m)
    z_lo, z_hi = height_range(points, table_z_m)
    return np.array([xy_m[0], xy_m[1], 0.5 * (z_lo + z_hi)])


def round_centre_xy(bev: BirdseyeMask, centroid_xy_m: Array, camera_xy_m: Array) -> Array:
    """The centre (2,) of a round footprint from its near edge and its width, not its area.

    A camera sees a round object's near side and little of its far side, so the filled
    footprint's centroid lies towards the camera: 1.2-1.8 cm for the unscrew bottle, from
    P1's camera and from P2's head, on opposite sides. Across the line of sight the footprint
    spans the full diameter (its half is the radius); along it the near edge is the object's
    own rim. So the centre is the lateral middle, one radius beyond the near edge. Edge
    fattening by stereo widens both alike and cancels.

    Args:
        bev: the filled bird's-eye footprint.
        centroid_xy_m: (2,) its area centroid (gives the line of sight).
        camera_xy_m: (2,) the camera's position on the table plane.
    """
    rows, cols = np.nonzero(bev.mask)
    xy_m = bev.pixel_to_world_xy(np.column_stack([cols, rows]))  # (P, 2)
    along = centroid_xy_m - camera_xy_m
    along = along / max(float(np.linalg.norm(along)), 1e-9)
    across = np.array([-along[1], along[0]])
    a_m, b_m = xy_m @ along, xy_m @ across  # (P,), (P,)
    half = 0.5 * bev.resolution_m  # pixel centres stand half a pixel inside the edge
    radius_m = 0.5 * float(b_m.max() - b_m.min()) + half
    return (float(a_m.min()) - half + radius_m) * along + 0.5 * float(b_m.max() + b_m.min()) * across


def _table_band(points: Array, table_z_m: float, band_m: float) -> Array:
    """Points (M, 3) within ``band_m`` above the table, or the lowest 5% when none are."""
    near = points[points[:, 2] <= table_z_m + band_m]
    if len(near):
        return near
    return points[points[:, 2] <= np.quantile(points[:, 2], 0.05)]


def _under_footprint(band: Array, above: Array, resolution_m: float) -> Array:
    """Band points (M, 3) under the (1-pixel dilated) bird's-eye footprint of the points above them."""
    if len(above) < MIN_FOOTPRINT_POINTS:
        return band
    bev = birdseye_mask(above, resolution_m)
    inside = bev.contains(band[:, :2], dilate_px=1)  # (M,)
    return band[inside] if inside.any() else band


def _foremost_xy(xy_m: Array, direction: Array, tolerance_m: float) -> Array:
    """Foremost (x, y) (2,) of points (M, 2) along a unit direction (2,).

    The points within ``tolerance_m`` of the most advanced one form the front set: its mean
    advance, and the middle of its sideways range (insensitive to uneven point density).
    """
    sideways = np.array([-direction[1], direction[0]])  # (2,)
    advance = xy_m @ direction  # (M,)
    front = advance >= advance.max() - tolerance_m  # (M,)
    across = xy_m[front] @ sideways  # (F,)
    return advance[front].mean() * direction + 0.5 * (across.min() + across.max()) * sideways


def contact_point_anchor(
    points: Array,
    toward_xy: Array,
    table_z_m: float = 0.0,
    band_m: float = 0.01,
    front_tolerance_m: float = 0.002,
    resolution_m: float = 0.002,
) -> Array:
    """Foremost object–table contact point (3,), on the table plane.

    Takes the points (N, 3) near the table (within ``band_m`` above it, else the lowest 5%)
    that lie under the footprint of the object's body just above that band (which drops table
    pixels that bled into the mask, but not those under an overhang such as a mug's handle),
    and returns their foremost point along ``toward_xy`` (2,) (see :func:`_foremost_xy`) at
    ``z = table_z_m``.
    """
    band = _table_band(points, table_z_m, band_m)  # (M, 3)
    band_top_m = band[:, 2].max()
    lower_body = points[(points[:, 2] > band_top_m) & (points[:, 2] <= band_top_m + 2 * band_m)]  # (K, 3)
    band = _under_footprint(band, lower_body, resolution_m)
    direction = np.asarray(toward_xy, float) / np.linalg.norm(toward_xy)  # (2,)
    return np.array([*_foremost_xy(band[:, :2], direction, front_tolerance_m), table_z_m])


def plane_contact_point(
    footprint: Array, toward_xy: Array, table_z_m: float = 0.0, front_tolerance_m: float = 0.002
) -> Array:
    """Foremost point (3,) along ``toward_xy`` (2,) of a plane footprint (N, 3), on the table plane.

    The contact point of a flat object whose footprint is its mask carried onto a plane
    (:func:`plane_footprint`): the whole object lies within its height of the table.
    """
    direction = np.asarray(toward_xy, float) / np.linalg.norm(toward_xy)  # (2,)
    return np.array([*_foremost_xy(footprint[:, :2], direction, front_tolerance_m), table_z_m])


def robust_range(values_m: Array, gap_m: float = OUTLIER_GAP_M) -> tuple[float, float]:
    """Min and max of the largest run of values (N,) with no empty gap wider than ``gap_m``.

    Isolated outliers (flying pixels, background that bled into the mask) are cut off by the
    gap, while the extremes of the dense object surface are kept exactly — unlike
    percentiles, whose bias depends on how many points each face happens to contribute.
    """
    s = np.sort(values_m)  # (N,)
    breaks = np.nonzero(np.diff(s) > gap_m)[0]  # (B,) last index of each run but the final one
    starts, ends = np.concatenate([[0], breaks + 1]), np.concatenate([breaks, [len(s) - 1]])
    best = int(np.argmax(ends - starts))
    return float(s[starts[best]]), float(s[ends[best]])


def extent_m(
    points: Array,
    gap_m: float = OUTLIER_GAP_M,
    table_z_m: float | None = None,
    footprint_points: Array | None = None,
) -> Array:
    """Robust size (3,) in metres of points (N, 3) along world x, y, z (see :func:`robust_range`).

    With ``table_z_m`` the x and y sizes leave out points on the table (see
    :func:`raised_points`) and the height of a resting object starts at the table (see
    :func:`height_range`). ``footprint_points`` (M, 3), when given, give the x and y sizes
    (see :class:`ObjectPoints`); by default ``points``.
    """
    xy_points = points if footprint_points is None else footprint_points
    footprint = xy_points if table_z_m is None else raised_points(xy_points, table_z_m)
    ranges = [robust_range(footprint[:, 0], gap_m), robust_range(footprint[:, 1], gap_m)]
    ranges.append(height_range(points, table_z_m))
    return np.array([hi - lo for lo, hi in ranges])


@dataclass(frozen=True)
class ObjectAnchor:
    """A rigid object's anchor in the world frame.

    Attributes:
        position_m: (3,) representative point (centroid or contact point).
        yaw_rad: front-direction yaw about world +z, or None when orientation was not asked for.
        extent_m: (3,) robust size along world x, y, z.
        n_points: number of 3-D points the anchor was computed from.
        front_decided: whether Alg. 1 told the front end from the back one; when False,
            ``yaw_rad`` is only known modulo pi (the ends looked alike).
        from_mask: whether the anchor comes from the mask alone, carried onto a plane
            (:func:`resting_plane_anchor`): a part of the object hidden in the image moves it,
            as no depth tells the occluder apart (see :data:`MASK_ANCHOR_SEEN_FRACTION`).
        mask_view: the same view's anchor from the mask alone, where one was made: a demo
            anchor keeps it, so that a run anchor from the mask alone is compared with its
            like (the two ways differ by 10-18 mm and up to 11 deg on the same view).
    """

    position_m: Array
    yaw_rad: float | None
    extent_m: Array
    n_points: int
    front_decided: bool = True
    from_mask: bool = False
    mask_view: ObjectAnchor | None = None

    def like(self, seen: ObjectAnchor) -> ObjectAnchor:
        """This (demo) anchor made as ``seen`` was: its :attr:`mask_view` for one from the mask alone."""
        return self.mask_view if seen.from_mask and self.mask_view is not None else self

    def seen_fraction(self, default: float) -> float:
        """The share of this view's points a later view of the object must show to be trusted to
        locate it: ``default``, or :data:`MASK_ANCHOR_SEEN_FRACTION` for an anchor from the mask alone."""
        return max(default, MASK_ANCHOR_SEEN_FRACTION) if self.from_mask else default


@dataclass(frozen=True)
class ObjectPoints:
    """An object's world points, split by what each set is trusted for.

    Attributes:
        footprint: (N, 3) the points whose (x, y) give the bird's-eye footprint: every valid
            point of the mask not below the table; for stereo depth, only the reliable pixels'
            (an occluder's dragged depth, e.g. a held mug's in front of the funnel, would move
            the footprint: taking every pixel cost the funnel 4 of 5 ID successes) and without
            the points within ``table_clearance_m`` of the table.
            For stereo depth and a flat object (see :data:`FLAT_MAX_HEIGHT_M`), the mask's
            pixels carried by their camera rays onto the plane through the object's
            mid-height instead (see :func:`plane_footprint`).
        heights: (M, 3) the points whose z is trusted: for stereo depth, without the pixels
            on the near side of a depth jump and the points above the top height quantile
            (see :func:`object_points`); for an exact depth sensor, the same as ``footprint``.
        on_plane: whether ``footprint`` is the mask carried onto a plane (no depth in it).
    """

    footprint: Array
    heights: Array
    on_plane: bool = False


FOOTPRINT_MODES = ("points", "plane")
"""How a stereo footprint is made: from the reliable depth points, or from the mask on a plane."""
SPARSE_FOOTPRINT_FRACTION = 0.5
"""A stereo footprint keeping fewer of its mask's pixels than this is sparse (see :func:`footprint_mode`)."""


def footprint_mode(sets: ObjectPoints, mask: Mask) -> str:
    """How an object's stereo footprint should be made, judged once on one view of it.

    ``"plane"`` (the mask carried onto a plane, see :func:`plane_footprint`) for an object
    that view found flat, or whose reliable stereo points kept less than
    :data:`SPARSE_FOOTPRINT_FRACTION` of its mask's pixels: the scoop's cranked spoon (a thin
    raised handle, a textureless head) kept 36 % in its demo frame, and its points' centroid
    moved 18-30 mm along the spoon between views, its mask's 1-5 mm. ``"points"`` otherwise.
    Deciding once (on the demo's first frame) keeps the demo's anchor and the run's made
    alike: the scoop's white bowl, 30 mm high, is flat in some views and not in others.
    """
    if sets.on_plane or len(sets.footprint) < SPARSE_FOOTPRINT_FRACTION * int(mask.sum()):
        return "plane"
    return "points"


def object_point_sets(
    mask: Mask,
    observation: CameraObservation,
    table_z_m: float = 0.0,
    min_points: int = 30,
    prompt: str = "",
    footprint_from: str | None = None,
) -> ObjectPoints:
    """The footprint and height point sets of a mask (see :class:`ObjectPoints`).

    Args:
        mask: (H, W) bool object mask.
        observation: the frame the mask belongs to.
        table_z_m: height of the table plane.
        min_points: fewest valid 3-D points for the object to count as seen.
        prompt: object prompt, only used in error messages.
        footprint_from: for stereo depth, one of :data:`FOOTPRINT_MODES` (see
            :func:`footprint_mode`); None decides from this view (a flat object's footprint is
            its mask on a plane, any other's its points).

    Raises:
        ObjectLostError: when the mask is empty or has fewer than ``min_points`` valid points.
    """
    if not mask.any():
        raise ObjectLostError(prompt, "the mask is empty")
    footprint = _above_table(lift_mask(mask, observation), table_z_m)  # (N, 3)
    if len(footprint) < min_points:
        raise _too_few(prompt, len(footprint), min_points)
    errors = observation.stereo_errors
    if errors is None:
        return ObjectPoints(footprint, footprint)
    reliable = _above_table(lift_mask(mask & reliable_depth(observation), observation), table_z_m)
    heights = reliable if len(reliable) >= min_points else footprint
    heights = heights[heights[:, 2] <= np.quantile(heights[:, 2], errors.top_quantile)]
    if len(heights) < min_points:
        raise _too_few(prompt, len(heights), min_points)
    if len(reliable) >= min_points:
        footprint = reliable
    z_lo, z_hi = height_range(heights, table_z_m)
    flat = z_hi - table_z_m <= FLAT_MAX_HEIGHT_M
    if footprint_from == "plane" or (footprint_from is None and flat):
        return ObjectPoints(plane_footprint(mask, observation, 0.5 * (z_lo + z_hi)), heights, on_plane=True)
    raised = footprint[footprint[:, 2] > table_z_m + errors.table_clearance_m]
    if len(raised) >= MIN_FOOTPRINT_POINTS:
        footprint = raised
    return ObjectPoints(footprint, heights)


def plane_footprint(mask: Mask, observation: CameraObservation, plane_z_m: float) -> Array:
    """Points (N, 3) where the camera rays of a mask's pixels meet the plane ``z = plane_z_m``.

    A flat object's footprint without its depth: the segmenter's mask is more precise than
    stereo depth (a pixel of boundary error is 1.5 mm on the table at P1's range, SGBM's
    depth noise several millimetres, and the lower half of a lying pen falls under the
    stereo table clearance), and a flat object's top and sides lie within half its height of
    that plane.
    """
    rows, cols = np.nonzero(mask)
    return rays_to_plane(np.column_stack([cols, rows]).astype(np.float64), plane_z_m, observation)


def object_points(
    mask: Mask, observation: CameraObservation, table_z_m: float = 0.0, min_points: int = 30, prompt: str = ""
) -> Array:
    """World points (N, 3) of a mask whose heights are trusted; ObjectLostError if too few.

    With stereo depth (``observation.stereo_errors``) the pixels on the near side of a depth
    jump are left out (unless too few points would remain: then every valid pixel counts),
    and so are the points above the top height quantile (see
    :class:`~vlbc.runtime.perception.observation.StereoDepthErrors`). These are
    :attr:`ObjectPoints.heights` of :func:`object_point_sets`.
    """
    return object_point_sets(mask, observation, table_z_m, min_points, prompt).heights


def _too_few(prompt: str, n_points: int, min_points: int) -> ObjectLostError:
    return ObjectLostError(prompt, f"only {n_points} valid 3-D point(s) in the mask, need {min_points}")


def _above_table(points: Array, table_z_m: float) -> Array:
    """Points (M, 3) of points (N, 3) not below the table (within :data:`BELOW_TABLE_TOLERANCE_M`)."""
    return points[points[:, 2] >= table_z_m - BELOW_TABLE_TOLERANCE_M]


def compute_anchor(
    mask: Mask,
    observation: CameraObservation,
    anchor: str,
    orientation: bool,
    toward_xy: tuple[float, float] = (0.0, -1.0),
    table_z_m: float = 0.0,
    min_points: int = 30,
    prompt: str = "",
    footprint_from: str | None = None,
    corner: str | None = None,
    quantile: float | None = None,
    view_independent: bool = False,
) -> ObjectAnchor:
    """Anchor of a rigid object from its mask in one depth frame (or of a rectangular deformable
    one's ``corner``: see :func:`corner_anchor`; of a linear one's point at ``quantile``: see
    :func:`quantile_anchor`).

    Args:
        mask: (H, W) bool object mask from the grounder.
        observation: the frame the mask belongs to.
        anchor: "centroid" or "contact_point".
        orientation: whether to estimate the yaw (Alg. 1); only for direction-sensitive skills.
        toward_xy: (2,) world direction that "foremost" refers to (e.g. towards the robot).
        table_z_m: height of the table plane.
        min_points: fewest valid 3-D points for the object to count as seen.
        prompt: object prompt, only used in error messages.
        footprint_from: how a stereo footprint is made (see :func:`object_point_sets`).
        corner: for ``anchor="corner"``: which corner (near_left, near_right, far_left, far_right).
        quantile: for ``anchor="quantile"``: the arc-length fraction along the cable (0 to 1).
        view_independent: the object is round: its centroid from its footprint's near edge and
            width (see :func:`centroid_anchor`), for a change between views from two cameras.

    Raises:
        ObjectLostError: when the mask is empty or has fewer than ``min_points`` valid points.
        ValueError: for an unknown ``anchor`` kind, or a corner anchor without a known corner.
    """
    if anchor not in ANCHOR_KINDS:
        raise ValueError(f"unknown anchor kind '{anchor}'; valid choices: {', '.join(ANCHOR_KINDS)}")
    if anchor == "corner":
        return corner_anchor(mask, observation, corner, min_points, prompt, table_z_m)
    if anchor == "quantile":
        return quantile_anchor(mask, observation, quantile, min_points, prompt, table_z_m)
    sets = object_point_sets(mask, observation, table_z_m, min_points, prompt, footprint_from)
    points, footprint = sets.heights, sets.footprint  # (N, 3), (M, 3)
    if anchor == "centroid":
        camera_xy_m = observation.T_world_cam[:2, 3] if view_independent else None
        position_m = centroid_anchor(
            points, table_z_m=table_z_m, footprint_points=footprint, camera_xy_m=camera_xy_m
        )
    elif sets.on_plane:
        position_m = plane_contact_point(footprint, np.asarray(toward_xy, float), table_z_m)
    else:
        position_m = contact_point_anchor(points, np.asarray(toward_xy, float), table_z_m)
    yaw_rad, front_decided = None, True
    if orientation and footprint_elongation(footprint, table_z_m) >= MIN_ELONGATION:
        yaw_rad, front_decided = yaw_estimate_from_points(footprint, table_z_m=table_z_m)
    extent = extent_m(points, table_z_m=table_z_m, footprint_points=footprint)
    return ObjectAnchor(position_m, yaw_rad, extent, len(points), front_decided)


def corner_anchor(
    mask: Mask,
    observation: CameraObservation,
    corner: str | None,
    min_points: int = 30,
    prompt: str = "",
    table_z_m: float = 0.0,
) -> ObjectAnchor:
    """A rectangular deformable object's corner as an anchor (Alg. 2 on the mask of its current state).

    The position is the point of the table under the corner
    (:func:`~vlbc.runtime.perception.deformable.rectangle_state`): a contact point, whose goals
    Eq. 7 lifts by half the change of the cloth's height, not by the stereo noise of its top;
    the yaw is the direction of the object's near-to-far sides (so Eq. 7 turns the goals with
    the object about the corner), the extent its sides seen from above and its top's height.

    Raises:
        ObjectLostError: when the mask has fewer than ``min_points`` valid points.
        ValueError: when ``corner`` is not one of the four.
    """
    from vlbc.runtime.perception.deformable import CORNER_ROLES, rectangle_state

    if corner not in CORNER_ROLES:
        raise ValueError(f"unknown corner {corner!r}; valid choices: {', '.join(CORNER_ROLES)}")
    try:
        state = rectangle_state(mask, observation, min_points)
    except ObjectLostError as exc:
        raise ObjectLostError(prompt, exc.reason) from exc
    c = state.corners_m
    length_m = 0.5 * float(
        np.linalg.norm(c["far_right"] - c["near_right"]) + np.linalg.norm(c["far_left"] - c["near_left"])
    )
    width_m = 0.5 * float(
        np.linalg.norm(c["near_left"] - c["near_right"]) + np.linalg.norm(c["far_left"] - c["far_right"])
    )
    extent = np.array([length_m, width_m, max(state.top_z_m - table_z_m, 1e-3)])
    position = np.array([c[corner][0], c[corner][1], table_z_m])  # the table under the corner
    return ObjectAnchor(position, state.yaw_rad, extent, int(mask.sum()), True)


MASK_ANCHOR_SEEN_FRACTION = 0.95
"""A view of an object whose anchor came from its mask alone (:func:`resting_plane_anchor`) locates
it only while it shows this share of that view's pixels: upright seed 0, the right hand coming
in front of the mug hid 10 % of its mask and moved the mask's centroid 15 mm, 27 % and 25 mm."""
STEREO_PLANE_GAP_M = 0.03
"""A resting object's stereo centroid this far (in x-y) from its mask's on the plane of its height's
middle is not the object's (see :func:`resting_anchor`)."""
RESTING_TOL_M = 1e-6
"""A resting object's robust bottom is the table height itself (see :func:`height_range`)."""


def rests_on_table(anchor: ObjectAnchor, table_z_m: float = 0.0) -> bool:
    """Whether a centroid anchor's object was seen resting on the table (its bottom at the table)."""
    z_bottom_m = float(anchor.position_m[2] - 0.5 * anchor.extent_m[2])
    return abs(z_bottom_m - table_z_m) <= RESTING_TOL_M and anchor.position_m[2] > table_z_m + RESTING_TOL_M


def resting_plane_anchor(
    mask: Mask,
    observation: CameraObservation,
    height_m: float,
    orientation: bool,
    table_z_m: float = 0.0,
    min_points: int = 30,
    prompt: str = "",
) -> ObjectAnchor:
    """A resting object's centroid anchor from its mask alone, its height known: the mask's pixels
    carried along their rays onto the plane through the middle of that height
    (:func:`plane_footprint`); its footprint gives x, y, the yaw and the size across, the height
    the rest.

    Raises:
        ObjectLostError: when fewer than ``min_points`` of the mask's rays meet the plane.
    """
    plane_z_m = table_z_m + 0.5 * height_m
    footprint = plane_footprint(mask, observation, plane_z_m)
    footprint = footprint[np.isfinite(footprint).all(axis=1)]  # (N, 3)
    if len(footprint) < min_points:
        raise _too_few(prompt, len(footprint), min_points)
    position_m = centroid_anchor(footprint)  # z: the plane's
    yaw_rad, front_decided = None, True
    if orientation and footprint_elongation(footprint, None) >= MIN_ELONGATION:
        yaw_rad, front_decided = yaw_estimate_from_points(footprint)
    extent = extent_m(footprint)
    extent[2] = height_m
    return ObjectAnchor(position_m, yaw_rad, extent, len(footprint), front_decided, from_mask=True)


IMPLAUSIBLE_ABOVE_M = 0.03
IMPLAUSIBLE_ABOVE_FRACTION = 0.5
"""An object's stereo points standing over its demo top by more than this share of that top's
height (and at least :data:`IMPLAUSIBLE_ABOVE_M`) are not its own (an occluded lens)."""


def implausible_height_m(demo: ObjectAnchor | None) -> float:
    """The height above which an object's stereo points are not its own: its demo anchor's top
    plus :data:`IMPLAUSIBLE_ABOVE_FRACTION` of it (at least :data:`IMPLAUSIBLE_ABOVE_M`);
    infinite without a demo anchor."""
    if demo is None:
        return float("inf")
    top_m = float(demo.position_m[2] + 0.5 * demo.extent_m[2])
    return top_m + max(IMPLAUSIBLE_ABOVE_M, IMPLAUSIBLE_ABOVE_FRACTION * top_m)


def resting_anchor(
    seen: ObjectAnchor,
    mask: Mask,
    observation: CameraObservation,
    height_m: float,
    orientation: bool,
    table_z_m: float = 0.0,
    prompt: str = "",
    max_top_m: float = float("inf"),
) -> ObjectAnchor:
    """A resting object's stereo anchor ``seen``, or its :func:`resting_plane_anchor` where the two
    lie more than :data:`STEREO_PLANE_GAP_M` apart in x-y, or where the stereo top stands above
    ``max_top_m`` (:func:`implausible_height_m`).

    Stereo depth is only the object's where both cameras see it. On P2 the right arm in its
    ready posture stands between the head camera's right lens and the right half of the table:
    a lying mug there showed ~30 pixels in the right image against ~2 260 in the left, SGBM
    gave much of its mask the arm's depth and its centroid came out 55-63 mm towards the camera
    (upright, seeds 0 and 2), while its mask on the plane of its height's middle put it within
    6 mm. Where both cameras see the object the two agree within 10-18 mm (P1's bottles, mugs,
    pump and cups, where the plane's estimate is the worse: a tall object's top carries beyond
    the plane), so the stereo anchor is kept. The same lens made handover's lying spoon (2 cm
    tall) 5.2 cm tall on P2, and Eq. 7's height ratio of 2.5 sent the grasp 5 cm over its handle
    (cross-embodiment seed 0), though the two agreed in x-y: a stereo top that high is not the
    object's either.
    """
    try:
        plane = resting_plane_anchor(mask, observation, height_m, orientation, table_z_m, prompt=prompt)
    except ObjectLostError:
        return seen
    gap_m = float(np.linalg.norm(plane.position_m[:2] - seen.position_m[:2]))
    top_m = float(seen.position_m[2] + 0.5 * seen.extent_m[2])
    return plane if gap_m > STEREO_PLANE_GAP_M or top_m > max_top_m else seen


def quantile_anchor(
    mask: Mask,
    observation: CameraObservation,
    quantile: float | None,
    min_points: int = 30,
    prompt: str = "",
    table_z_m: float = 0.0,
) -> ObjectAnchor:
    """A linear deformable object's point at arc-length fraction ``quantile`` as an anchor (Alg. 2,
    linear prior, on the mask of its current state).

    The position is the point of the table under the principal curve at that fraction
    (:func:`~vlbc.runtime.perception.deformable.linear_state`; quantile 0 the end on the robot's
    left): a contact point, lifted by Eq. 7 by half the change of the cable's thickness; the yaw
    is the curve's tangent there (towards quantile 1: Eq. 7 turns the goals with the cable's
    local direction about the point), the extent the curve's length and the height of the
    cable's top (as its width: a round cable).

    Raises:
        ObjectLostError: when the mask has fewer than ``min_points`` valid points.
        ValueError: when ``quantile`` is missing or outside [0, 1].
    """
    from vlbc.runtime.perception.deformable import linear_state

    if quantile is None or not 0.0 <= quantile <= 1.0:
        raise ValueError(f"a quantile anchor needs a quantile in [0, 1], got {quantile!r}")
    try:
        state = linear_state(mask, observation, min_points)
    except ObjectLostError as exc:
        raise ObjectLostError(prompt, exc.reason) from exc
    point, yaw_rad = state.at(quantile)
    height_m = max(state.top_z_m - table_z_m, 1e-3)
    extent = np.array([state.length_m, height_m, height_m])  # a round cable: as wide as high
    position = np.array([point[0], point[1], table_z_m])
    return ObjectAnchor(position, yaw_rad, extent, int(mask.sum()), True)
