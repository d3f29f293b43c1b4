"""The one-shot demonstration file: a versioned, pickle-free numpy ``.npz`` archive.

A demo holds, at 10 FPS, the end-effector pose and gripper state of both arms in the
robot world frame, plus the first camera frame (RGB, z-depth, intrinsics, pose) and the
object masks a grounder returned for it. :func:`load_demo` checks every key, dtype,
shape and value and turns each problem into a :class:`~vlbc.compiler.errors.DemoError`;
the layout is documented in ``docs/demo_format.md``.

Conventions: positions in metres in the robot world frame, quaternions ``(w, x, y, z)``,
OpenCV camera frame (x right, y down, z forward), ``T_world_cam`` maps camera points to
world points, depth is the camera z-coordinate in metres (0 where there is no return).
"""

from __future__ import annotations

import os
import zipfile
import zlib
from collections.abc import Mapping
from dataclasses import dataclass, fields
from types import MappingProxyType
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vlbc.compiler.errors import DemoError
from vlbc.compiler.geometry import pose_to_transform
from vlbc.compiler.spec import ARMS

DEMO_FORMAT_VERSION = 1
SUPPORTED_DEMO_VERSIONS: tuple[int, ...] = (1,)
QUAT_NORM_TOLERANCE = 1e-3
FPS_TOLERANCE = 0.1  # relative disagreement allowed between fps and the median frame step
RIGID_TOLERANCE = 1e-3
MASK_KEY_PREFIX = "frame0_mask__"

StrPath = str | os.PathLike[str]

# key -> (dtype class, shape pattern); symbols: T frames, H x W image, N objects.
_SCHEMA: dict[str, tuple[str, tuple[int | str, ...]]] = {
    "format_version": ("int", ()),
    "task": ("str", ()),
    "robot": ("str", ()),
    "fps": ("float", ()),
    "t_s": ("float", ("T",)),
    **{f"{arm}_ee_pos_m": ("float", ("T", 3)) for arm in ARMS},
    **{f"{arm}_ee_quat_wxyz": ("float", ("T", 4)) for arm in ARMS},
    **{f"{arm}_gripper_closed": ("bool", ("T",)) for arm in ARMS},
    "frame0_depth_m": ("float", ("H", "W")),
    "frame0_rgb": ("uint8", ("H", "W", 3)),
    "frame0_K": ("float", (3, 3)),
    "frame0_T_world_cam": ("float", (4, 4)),
    "object_names": ("str", ("N",)),
}
REQUIRED_KEYS: tuple[str, ...] = tuple(_SCHEMA)
# Optional, together: the first frame's stereo partner image and the pair's baseline, so that
# a run whose depth comes from stereo matching perceives the demo's frame with the same matcher.
_STEREO_SCHEMA: dict[str, tuple[str, tuple[int | str, ...]]] = {
    "frame0_right_rgb": ("uint8", ("H", "W", 3)),
    "frame0_stereo_baseline_m": ("float", ()),
}
STEREO_KEYS: tuple[str, ...] = tuple(_STEREO_SCHEMA)
# Optional, together: each gripper's measured opening (the robot's own finger state), so that a
# run can tell a grasp that closed on the object from one that closed on its edge.
_OPENING_SCHEMA: dict[str, tuple[str, tuple[int | str, ...]]] = {
    f"{arm}_gripper_opening_m": ("float", ("T",)) for arm in ARMS
}
OPENING_KEYS: tuple[str, ...] = tuple(_OPENING_SCHEMA)
_MASK_SCHEMA: tuple[str, tuple[int | str, ...]] = ("bool", ("H", "W"))
_DTYPE_KINDS = {"int": "iu", "str": "U", "float": "f", "bool": "b", "uint8": "u"}


@dataclass(frozen=True)
class DemoObservation:
    """The first camera frame of the demo.

    Attributes:
        rgb: (H, W, 3) uint8 colour image registered to the depth image.
        depth_m: (H, W) float32 z-depth along the optical axis in metres; 0 = no return.
        masks: per object name, the (H, W) bool mask a grounder returned for it.
        K: (3, 3) pinhole intrinsics.
        T_world_cam: (4, 4) camera pose in the robot world frame (OpenCV camera convention).
        right_rgb: (H, W, 3) uint8 image of the stereo partner of the camera (rectified, same
            intrinsics, ``stereo_baseline_m`` to its right), when the camera is a stereo
            pair's left camera; None otherwise.
        stereo_baseline_m: the pair's baseline in metres (None without ``right_rgb``).
    """

    rgb: NDArray[np.uint8]
    depth_m: NDArray[np.float32]
    masks: Mapping[str, NDArray[np.bool_]]
    K: NDArray[np.float64]
    T_world_cam: NDArray[np.float64]
    right_rgb: NDArray[np.uint8] | None = None
    stereo_baseline_m: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "masks", MappingProxyType(dict(self.masks)))

    def __eq__(self, other: object) -> bool:
        return _dataclasses_equal(self, other)


@dataclass(frozen=True)
class Demo:
    """One bimanual demonstration.

    Attributes:
        task: task name.
        robot: robot description name.
        fps: nominal recording rate in frames per second (10 in the paper).
        t_s: (T,) strictly increasing frame times in seconds since the demo start.
        ee_pos_m: per arm, (T, 3) end-effector (TCP) positions in the robot world frame.
        ee_quat_wxyz: per arm, (T, 4) unit end-effector orientations in the world frame.
        gripper_closed: per arm, (T,) True where the gripper is commanded closed.
        frame0: the camera frame at ``t_s[0]``.
        gripper_opening_m: per arm, (T,) measured distance the fingers stand apart (0 =
            closed on nothing), or None when the demo did not record it.
    """

    task: str
    robot: str
    fps: float
    t_s: NDArray[np.float64]
    ee_pos_m: Mapping[str, NDArray[np.float64]]
    ee_quat_wxyz: Mapping[str, NDArray[np.float64]]
    gripper_closed: Mapping[str, NDArray[np.bool_]]
    frame0: DemoObservation
    gripper_opening_m: Mapping[str, NDArray[np.float64]] | None = None

    def __post_init__(self) -> None:
        for name in ("ee_pos_m", "ee_quat_wxyz", "gripper_closed", "gripper_opening_m"):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, MappingProxyType(dict(getattr(self, name))))

    def __eq__(self, other: object) -> bool:
        return _dataclasses_equal(self, other)

    @property
    def n_frames(self) -> int:
        """Number of frames T."""
        return int(self.t_s.shape[0])

    @property
    def duration_s(self) -> float:
        """Time from the first to the last frame in seconds."""
        return float(self.t_s[-1] - self.t_s[0])

    def ee_transform(self, arm: str, index: int) -> NDArray[np.float64]:
        """End-effector pose ``T_world_ee`` (4, 4) of ``arm`` at frame ``index``.

        Raises:
            KeyError: ``arm`` is not ``left`` or ``right``.
        """
        if arm not in ARMS:
            raise KeyError(f"unknown arm '{arm}'; valid choices: {', '.join(ARMS)}")
        return pose_to_transform(self.ee_pos_m[arm][index], self.ee_quat_wxyz[arm][index])


def _dataclasses_equal(a: DemoObservation | Demo, b: object) -> bool:
    """Field-wise equality of two dataclasses of the same type, comparing arrays by value."""
    return type(a) is type(b) and all(
        _values_equal(getattr(a, f.name), getattr(b, f.name)) for f in fields(a)
    )


def _values_equal(a: Any, b: Any) -> bool:
    """Equality of scalars, arrays (shape, dtype and values) and mappings of them."""
    if isinstance(a, Mapping) and isinstance(b, Mapping):
        return a.keys() == b.keys() and all(_values_equal(a[k], b[k]) for k in a)
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a_arr, b_arr = np.asarray(a), np.asarray(b)
        return a_arr.dtype == b_arr.dtype and np.array_equal(a_arr, b_arr)
    return bool(a == b)


# --------------------------------------------------------------------------- save


def save_demo(path: StrPath, demo: Demo) -> None:
    """Write ``demo`` to ``path`` as a compressed ``.npz`` archive (no pickled data).

    The demo is checked with the same rules as :func:`load_demo` first, so a file this
    writes always loads. The name is used as given (no ``.npz`` suffix is appended).

    Raises:
        DemoError: the demo breaks a rule of the format (nothing is written then).
    """
    arrays = demo_to_arrays(demo)
    _validate(str(path), arrays)
    with open(path, "wb") as f:
        np.savez_compressed(f, **arrays)  # type: ignore[arg-type]


def demo_to_arrays(demo: Demo) -> dict[str, np.ndarray]:
    """The archive's arrays of ``demo``, keyed as in the file, in their canonical dtypes."""
    arrays: dict[str, np.ndarray] = {
        "format_version": np.array(DEMO_FORMAT_VERSION, dtype=np.int64),
        "task": np.array(demo.task, dtype=np.str_),
        "robot": np.array(demo.robot, dtype=np.str_),
        "fps": np.array(demo.fps, dtype=np.float64),
        "t_s": np.asarray(demo.t_s, dtype=np.float64),
    }
    for arm in ARMS:
        arrays.update(_arm_arrays(demo, arm))
    arrays.update(_observation_arrays(demo.frame0))
    if demo.gripper_opening_m is not None:
        arrays.update(
            {f"{a}_gripper_opening_m": np.asarray(demo.gripper_opening_m[a], dtype=np.float64) for a in ARMS}
        )
    return arrays


def _arm_arrays(demo: Demo, arm: str) -> dict[str, np.ndarray]:
    """The three per-arm arrays of ``arm``."""
    return {
        f"{arm}_ee_pos_m": np.asarray(demo.ee_pos_m[arm], dtype=np.float64),
        f"{arm}_ee_quat_wxyz": np.asarray(demo.ee_quat_wxyz[arm], dtype=np.float64),
        f"{arm}_gripper_closed": np.asarray(demo.gripper_closed[arm], dtype=np.bool_),
    }


def _observation_arrays(obs: DemoObservation) -> dict[str, np.ndarray]:
    """The ``frame0_*`` arrays and ``object_names`` of the first camera frame."""
    arrays: dict[str, np.ndarray] = {
        "frame0_rgb": np.asarray(obs.rgb),
        "frame0_depth_m": np.asarray(obs.depth_m, dtype=np.float32),
        "frame0_K": np.asarray(obs.K, dtype=np.float64),
        "frame0_T_world_cam": np.asarray(obs.T_world_cam, dtype=np.float64),
        "object_names": np.array(list(obs.masks), dtype=np.str_).reshape(-1),
    }
    for name, mask in obs.masks.items():
        arrays[MASK_KEY_PREFIX + name] = np.asarray(mask)
    if obs.right_rgb is not None and obs.stereo_baseline_m is not None:
        arrays["frame0_right_rgb"] = np.asarray(obs.right_rgb)
        arrays["frame0_stereo_baseline_m"] = np.array(obs.stereo_baseline_m, dtype=np.float64)
    return arrays


# --------------------------------------------------------------------------- load


def load_demo(path: StrPath) -> Demo:
    """Read and check a demo file.

    Args:
        path: the ``.npz`` file written by :func:`save_demo` (or any writer following
            ``docs/demo_format.md``).

    Returns:
        The demo, with float64 poses and times, bool grippers and masks, uint8 RGB and
        float32 depth.

    Raises:
        DemoError: the file is missing or unreadable (a directory, no read permission), is
            not an npz archive, holds pickled objects, or breaks a rule of the format
            (missing key, unsupported version, wrong shape or dtype, non-finite values,
            non-unit quaternions, non-increasing time, fewer than 2 frames, masks not
            matching the depth image).
    """
    where = str(path)
    arrays = _read_arrays(where)
    _validate(where, arrays)
    return demo_from_arrays(arrays)


def _read_arrays(path: str) -> dict[str, np.ndarray]:
    """All arrays of the archive at ``path``, refusing pickled data."""
    _check_readable(path)
    if not zipfile.is_zipfile(path):
        raise DemoError(path, "not an npz (zip) archive")
    try:
        with np.load(path, allow_pickle=False) as npz:
            return {key: _read_member(path, npz, key) for key in npz.files}
    except (OSError, EOFError, NotImplementedError, zipfile.BadZipFile, zlib.error) as exc:
        raise DemoError(path, f"unreadable npz archive ({exc})") from exc


def _check_readable(path: str) -> None:
    """Raise a DemoError naming why ``path`` cannot be opened for reading (missing, a folder, no permission).

    ``zipfile.is_zipfile`` answers False for a file it cannot open, which would report an
    unreadable archive as "not an npz".
    """
    try:
        with open(path, "rb"):
            pass
    except FileNotFoundError:
        raise DemoError(path, "file not found") from None
    except IsADirectoryError:
        raise DemoError(path, "is a directory, not a demo file") from None
    except PermissionError:
        raise DemoError(path, "cannot read the file: permission denied") from None
    except OSError as exc:
        raise DemoError(path, f"cannot read the file: {exc.strerror or exc}") from None


def _read_member(path: str, npz: Any, key: str) -> np.ndarray:
    """One array of an open archive; object (pickled) arrays become a DemoError."""
    try:
        return np.asarray(npz[key])
    except ValueError as exc:
        if "pickle" in str(exc).lower() or "object arrays" in str(exc).lower():
            raise DemoError(path, f"key '{key}' holds an object array; pickled data is refused") from exc
        raise DemoError(path, f"key '{key}' is not a valid npy array ({exc})") from exc


def demo_from_arrays(arrays: Mapping[str, np.ndarray]) -> Demo:
    """The demo of already-validated archive arrays (see :func:`load_demo`)."""
    return Demo(
        task=str(arrays["task"][()]),
        robot=str(arrays["robot"][()]),
        fps=float(arrays["fps"][()]),
        t_s=np.asarray(arrays["t_s"], dtype=np.float64),
        ee_pos_m={arm: np.asarray(arrays[f"{arm}_ee_pos_m"], dtype=np.float64) for arm in ARMS},
        ee_quat_wxyz={arm: np.asarray(arrays[f"{arm}_ee_quat_wxyz"], dtype=np.float64) for arm in ARMS},
        gripper_closed={arm: np.asarray(arrays[f"{arm}_gripper_closed"], dtype=np.bool_) for arm in ARMS},
        frame0=_observation_from_arrays(arrays),
        gripper_opening_m=_openings_from_arrays(arrays),
    )


def _openings_from_arrays(arrays: Mapping[str, np.ndarray]) -> dict[str, NDArray[np.float64]] | None:
    """The grippers' recorded openings, or None when the demo has none."""
    if OPENING_KEYS[0] not in arrays:
        return None
    return {arm: np.asarray(arrays[f"{arm}_gripper_opening_m"], dtype=np.float64) for arm in ARMS}


def _observation_from_arrays(arrays: Mapping[str, np.ndarray]) -> DemoObservation:
    """The first camera frame of validated archive arrays."""
    names = [str(n) for n in arrays["object_names"]]
    stereo = "frame0_right_rgb" in arrays
    return DemoObservation(
        rgb=np.asarray(arrays["frame0_rgb"], dtype=np.uint8),
        depth_m=np.asarray(arrays["frame0_depth_m"], dtype=np.float32),
        masks={name: np.asarray(arrays[MASK_KEY_PREFIX + name], dtype=np.bool_) for name in names},
        K=np.asarray(arrays["frame0_K"], dtype=np.float64),
        T_world_cam=np.asarray(arrays["frame0_T_world_cam"], dtype=np.float64),
        right_rgb=np.asarray(arrays["frame0_right_rgb"], dtype=np.uint8) if stereo else None,
        stereo_baseline_m=float(arrays["frame0_stereo_baseline_m"][()]) if stereo else None,
    )


# --------------------------------------------------------------------------- validation


def _validate(path: str, arrays: Mapping[str, np.ndarray]) -> None:
    """Raise a DemoError naming the first rule of the format that ``arrays`` breaks."""
    _check_no_objects(path, arrays)
    _check_keys(path, arrays, ("format_version",))
    _check_version(path, arrays["format_version"])
    _check_keys(path, arrays, REQUIRED_KEYS)
    dims = _check_schema(path, arrays)
    _check_masks(path, arrays, dims)
    _check_stereo(path, arrays, dims)
    _check_openings(path, arrays, dims)
    _check_values(path, arrays)


def _check_no_objects(path: str, arrays: Mapping[str, np.ndarray]) -> None:
    """Refuse object arrays (they could only be stored pickled)."""
    for key, arr in arrays.items():
        if arr.dtype.hasobject:
            raise DemoError(path, f"key '{key}' holds an object array; pickled data is refused")


def _check_keys(path: str, arrays: Mapping[str, np.ndarray], keys: tuple[str, ...]) -> None:
    """Raise if any of ``keys`` is missing, naming it and listing the required keys."""
    missing = [k for k in keys if k not in arrays]
    if missing:
        raise DemoError(
            path,
            f"missing key(s) {', '.join(repr(k) for k in missing)}; required keys: "
            f"{', '.join(REQUIRED_KEYS)}, plus {MASK_KEY_PREFIX}<name> for each of object_names",
        )


def _check_version(path: str, version: np.ndarray) -> None:
    """Raise unless ``format_version`` is a supported integer scalar."""
    supported = ", ".join(str(v) for v in SUPPORTED_DEMO_VERSIONS)
    if version.shape != () or version.dtype.kind not in "iu":
        raise DemoError(path, f"format_version must be an integer scalar; supported versions: {supported}")
    if int(version) not in SUPPORTED_DEMO_VERSIONS:
        raise DemoError(path, f"unsupported format_version {int(version)}; supported versions: {supported}")


def _check_schema(path: str, arrays: Mapping[str, np.ndarray]) -> dict[str, int]:
    """Check each required key's dtype and shape; return the bound sizes T, H, W, N."""
    dims: dict[str, int] = {}
    for key, (dtype, pattern) in _SCHEMA.items():
        _check_array(path, key, arrays[key], dtype, pattern, dims)
        if key == "t_s" and dims["T"] < 2:
            raise DemoError(path, f"the demo has {dims['T']} frame(s); at least 2 are required")
    return dims


def _check_array(
    path: str, key: str, arr: np.ndarray, dtype: str, pattern: tuple[int | str, ...], dims: dict[str, int]
) -> None:
    """Check one array's dtype class and shape, binding unseen size symbols in ``dims``."""
    if arr.dtype.kind not in _DTYPE_KINDS[dtype] or (dtype == "uint8" and arr.dtype != np.uint8):
        raise DemoError(path, f"key '{key}' has dtype {arr.dtype}, expected {dtype}")
    if len(arr.shape) == len(pattern):
        for size, sym in zip(arr.shape, pattern, strict=True):
            if isinstance(sym, str):
                dims.setdefault(sym, int(size))
    expected = tuple(dims.get(s, -1) if isinstance(s, str) else s for s in pattern)
    if arr.shape != expected:
        raise DemoError(path, f"key '{key}' has shape {arr.shape}, expected {_describe_shape(pattern, dims)}")


def _describe_shape(pattern: tuple[int | str, ...], dims: Mapping[str, int]) -> str:
    """A shape pattern with its bound sizes, e.g. ``(T=50, 3)``."""
    parts = [f"{s}={dims[s]}" if isinstance(s, str) and s in dims else str(s) for s in pattern]
    return "(" + ", ".join(parts) + ("," if len(parts) == 1 else "") + ")"


def _check_masks(path: str, arrays: Mapping[str, np.ndarray], dims: dict[str, int]) -> None:
    """Check object names and that each named mask matches the depth image."""
    names = [str(n) for n in arrays["object_names"]]
    if len(set(names)) != len(names) or not all(names):
        raise DemoError(path, f"object_names must be distinct and non-empty, got {names}")
    _check_keys(path, arrays, tuple(MASK_KEY_PREFIX + n for n in names))
    dtype, pattern = _MASK_SCHEMA
    for name in names:
        key = MASK_KEY_PREFIX + name
        if arrays[key].shape != (dims["H"], dims["W"]):
            raise DemoError(
                path,
                f"key '{key}' has shape {arrays[key].shape}, expected the depth image's shape "
                f"{_describe_shape(pattern, dims)}",
            )
        _check_array(path, key, arrays[key], dtype, pattern, dims)


def _check_stereo(path: str, arrays: Mapping[str, np.ndarray], dims: dict[str, int]) -> None:
    """Check the optional stereo keys: both or neither, an image like frame0_rgb, a positive baseline."""
    present = [k for k in STEREO_KEYS if k in arrays]
    if not present:
        return
    if len(present) != len(STEREO_KEYS):
        missing = [k for k in STEREO_KEYS if k not in arrays]
        raise DemoError(path, f"key '{present[0]}' needs {', '.join(repr(k) for k in missing)} too")
    for key, (dtype, pattern) in _STEREO_SCHEMA.items():
        _check_array(path, key, arrays[key], dtype, pattern, dims)
    baseline = arrays["frame0_stereo_baseline_m"]
    if not np.isfinite(baseline) or float(baseline) <= 0.0:
        raise DemoError(
            path, f"key 'frame0_stereo_baseline_m' must be a positive length, got {float(baseline)}"
        )


def _check_openings(path: str, arrays: Mapping[str, np.ndarray], dims: dict[str, int]) -> None:
    """Check the optional gripper openings: both arms or neither, (T,) floats, finite and >= 0."""
    present = [k for k in OPENING_KEYS if k in arrays]
    if not present:
        return
    if len(present) != len(OPENING_KEYS):
        missing = [k for k in OPENING_KEYS if k not in arrays]
        raise DemoError(path, f"key '{present[0]}' needs {', '.join(repr(k) for k in missing)} too")
    for key, (dtype, pattern) in _OPENING_SCHEMA.items():
        _check_array(path, key, arrays[key], dtype, pattern, dims)
        if not np.all(np.isfinite(arrays[key])):
            raise DemoError(path, f"key '{key}' holds non-finite value(s) (NaN or inf)")
        _check_positive(path, key, arrays[key], strict=False)


def _check_values(path: str, arrays: Mapping[str, np.ndarray]) -> None:
    """Check finiteness, sign, time order, quaternion norms and the camera pose."""
    for key, (dtype, _) in _SCHEMA.items():
        if dtype == "float" and not np.all(np.isfinite(arrays[key])):
            bad = int(np.size(arrays[key]) - np.count_nonzero(np.isfinite(arrays[key])))
            raise DemoError(path, f"key '{key}' holds {bad} non-finite value(s) (NaN or inf)")
    _check_positive(path, "fps", arrays["fps"], strict=True)
    _check_positive(path, "frame0_depth_m", arrays["frame0_depth_m"], strict=False)
    _check_time(path, arrays["t_s"])
    _check_fps(path, float(arrays["fps"]), arrays["t_s"])
    for arm in ARMS:
        _check_quaternions(path, f"{arm}_ee_quat_wxyz", arrays[f"{arm}_ee_quat_wxyz"])
    _check_rigid(path, "frame0_T_world_cam", arrays["frame0_T_world_cam"])


def _check_positive(path: str, key: str, arr: np.ndarray, strict: bool) -> None:
    """Raise if ``arr`` holds a negative (or, with ``strict``, a zero) value."""
    bad = arr <= 0 if strict else arr < 0
    if np.any(bad):
        raise DemoError(path, f"key '{key}' must be {'positive' if strict else 'non-negative'}")


def _check_time(path: str, t_s: np.ndarray) -> None:
    """Raise unless the frame times (T,) strictly increase."""
    steps = np.diff(t_s)  # (T - 1,)
    if np.any(steps <= 0):
        i = int(np.argmax(steps <= 0)) + 1
        raise DemoError(
            path, f"t_s is not strictly increasing: t_s[{i}] = {t_s[i]} follows t_s[{i - 1}] = {t_s[i - 1]}"
        )


def _check_fps(path: str, fps: float, t_s: np.ndarray) -> None:
    """Raise when ``fps`` disagrees with the frame times (T,), e.g. times not in seconds."""
    step_s = float(np.median(np.diff(t_s)))
    if abs(fps * step_s - 1.0) > FPS_TOLERANCE:
        raise DemoError(
            path,
            f"fps {fps:g} disagrees with t_s (median frame step {step_s:g} s, i.e. {1.0 / step_s:g} FPS); "
            "t_s must be in seconds",
        )


def _check_quaternions(path: str, key: str, quat_wxyz: np.ndarray) -> None:
    """Raise unless every quaternion (T, 4) has unit norm within the tolerance."""
    err = np.abs(np.linalg.norm(quat_wxyz, axis=1) - 1.0)  # (T,)
    if np.any(err > QUAT_NORM_TOLERANCE):
        i = int(np.argmax(err))
        raise DemoError(
            path,
            f"key '{key}' holds non-unit quaternions: norm {np.linalg.norm(quat_wxyz[i]):.6f} at frame {i} "
            f"(tolerance {QUAT_NORM_TOLERANCE})",
        )


def _check_rigid(path: str, key: str, T: np.ndarray) -> None:
    """Raise unless the (4, 4) transform is rigid: orthonormal rotation, bottom row (0, 0, 0, 1)."""
    R = T[:3, :3]
    rotation_ok = np.allclose(R.T @ R, np.eye(3), atol=RIGID_TOLERANCE) and np.linalg.det(R) > 0
    if not rotation_ok or not np.allclose(T[3], [0.0, 0.0, 0.0, 1.0], atol=RIGID_TOLERANCE):
        raise DemoError(path, f"key '{key}' is not a rigid transform (rotation (3, 3) and row (0, 0, 0, 1))")
