"""What the runtime knows about the scene: one calibrated depth camera frame.

Conventions: OpenCV camera frame (x right, y down, z forward along the optical axis),
pixel ``(u, v)`` = (column, row) with integer coordinates at pixel centres, depth is the
z-coordinate in the camera frame in metres (0 or inf where the sensor got no return).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

# Flips a camera frame between the OpenGL/MuJoCo convention (x right, y up, z backward)
# and the OpenCV convention (x right, y down, z forward); it is its own inverse.
T_CVCAM_GLCAM = np.diag([1.0, -1.0, -1.0, 1.0])


@dataclass(frozen=True)
class StereoDepthErrors:
    """Where a depth image from stereo block matching is unreliable, for the anchors' outlier rejection.

    Attributes:
        edge_window_px: half-side of the window in which a depth jump is looked for: block
            matching drags the nearer surface's depth up to half a block (plus the median
            filter) across a jump (SGBM's foreground fattening).
        edge_jump_m: a pixel this much nearer than the farthest pixel in its window lies on
            the near side of a jump, where that dragged depth lands.
        top_quantile: an object's points above this quantile of their heights are dropped
            (the highest of many noisy depths is their noise, not the object's top).
        table_clearance_m: an object's footprint leaves out its points this close to the table
            (the exact-depth footprint's 4 mm clearance plus stereo's height noise near the
            table: SGBM's smoothing lifts the table-level end of a leaning object, e.g. a
            spoon's, by several millimetres, so a 4 mm cut would keep a random part of it).
    """

    edge_window_px: int = 3
    edge_jump_m: float = 0.03
    top_quantile: float = 0.95
    table_clearance_m: float = 0.008


@dataclass(frozen=True)
class CameraObservation:
    """One depth frame of a calibrated pinhole camera.

    Attributes:
        depth_m: (H, W) float32 z-depth along the optical axis in metres; 0 or inf = no return.
        K: (3, 3) pinhole intrinsics.
        T_world_cam: (4, 4) camera pose in the world, OpenCV camera convention.
        time_s: capture time in seconds.
        rgb: optional (H, W, 3) uint8 colour image registered to the depth image.
        stereo_errors: set when the depth comes from stereo matching (None: an exact depth
            sensor, whose every valid pixel is kept).
    """

    depth_m: NDArray[np.float32]
    K: NDArray[np.float64]
    T_world_cam: NDArray[np.float64]
    time_s: float
    rgb: NDArray[np.uint8] | None = None
    stereo_errors: StereoDepthErrors | None = None

    def __post_init__(self) -> None:
        if self.depth_m.ndim != 2:
            raise ValueError(f"depth_m must be (H, W), got shape {self.depth_m.shape}")
        if self.K.shape != (3, 3) or self.T_world_cam.shape != (4, 4):
            shapes = f"{self.K.shape}, {self.T_world_cam.shape}"
            raise ValueError(f"K must be (3, 3) and T_world_cam (4, 4), got {shapes}")
        if self.rgb is not None and self.rgb.shape != (*self.depth_m.shape, 3):
            raise ValueError(f"rgb must be {(*self.depth_m.shape, 3)}, got {self.rgb.shape}")

    @property
    def height(self) -> int:
        """Image height H in pixels."""
        return int(self.depth_m.shape[0])

    @property
    def width(self) -> int:
        """Image width W in pixels."""
        return int(self.depth_m.shape[1])

    @property
    def valid_depth(self) -> NDArray[np.bool_]:
        """(H, W) True where the depth pixel holds a finite, positive return."""
        return np.isfinite(self.depth_m) & (self.depth_m > 0)


def intrinsics_from_fovy(width: int, height: int, fovy_deg: float) -> NDArray[np.float64]:
    """Pinhole intrinsics (3, 3) of square pixels from the vertical field of view.

    Args:
        width: image width in pixels.
        height: image height in pixels.
        fovy_deg: vertical field of view in degrees (as MuJoCo's camera ``fovy``).

    Returns:
        K with the principal point at the image centre ``((W - 1) / 2, (H - 1) / 2)``.
    """
    f_px = 0.5 * height / np.tan(np.deg2rad(fovy_deg) / 2.0)
    return np.array([[f_px, 0.0, (width - 1) / 2.0], [0.0, f_px, (height - 1) / 2.0], [0.0, 0.0, 1.0]])


def look_at(eye_m: NDArray[np.float64], target_m: NDArray[np.float64]) -> NDArray[np.float64]:
    """Camera pose T_world_cam (4, 4), OpenCV convention, at ``eye_m`` looking at ``target_m``.

    The image x axis stays horizontal (world +z is "up"); the view must not be vertical.
    """
    z_axis = np.asarray(target_m, float) - np.asarray(eye_m, float)  # (3,)
    z_axis /= np.linalg.norm(z_axis)
    x_axis = np.cross(z_axis, [0.0, 0.0, 1.0])
    x_axis /= np.linalg.norm(x_axis)
    T_world_cam = np.eye(4)
    T_world_cam[:3, :3] = np.column_stack([x_axis, np.cross(z_axis, x_axis), z_axis])
    T_world_cam[:3, 3] = eye_m
    return T_world_cam
