"""Tests of the demo file format (vlbc.compiler.demo)."""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from vlbc.compiler.demo import (
    DEMO_FORMAT_VERSION,
    OPENING_KEYS,
    REQUIRED_KEYS,
    STEREO_KEYS,
    Demo,
    DemoObservation,
    demo_to_arrays,
    load_demo,
    save_demo,
)
from vlbc.compiler.errors import DemoError
from vlbc.compiler.spec import ARMS

FPS = 10.0
H, W = 24, 32
Arrays = dict[str, np.ndarray]


def min_jerk(s: np.ndarray) -> np.ndarray:
    """Min-jerk profile (N,) from 0 to 1 for phases s in [0, 1]."""
    return 10 * s**3 - 15 * s**4 + 6 * s**5


def track(start_m: np.ndarray, moves: list[tuple[float, float, np.ndarray]], n_frames: int) -> np.ndarray:
    """Positions (T, 3) holding still except during ``(t0_s, t1_s, target_m)`` min-jerk moves."""
    t_s = np.arange(n_frames) / FPS
    pos = np.tile(start_m, (n_frames, 1))  # (T, 3)
    for t0_s, t1_s, target_m in moves:
        i0 = round(t0_s * FPS)
        from_m = pos[i0].copy()
        s = np.clip((t_s[i0:] - t0_s) / (t1_s - t0_s), 0.0, 1.0)[:, None]
        pos[i0:] = from_m + min_jerk(s) * (target_m - from_m)
    return pos


def make_demo(duration_s: float = 6.0) -> Demo:
    """Two arms reach (pause, gripper closes) and lift; small 32x24 first frame."""
    n = round(duration_s * FPS) + 1
    t_s = np.arange(n) / FPS
    pos, grip = {}, {}
    for arm, y in (("left", 0.3), ("right", -0.3)):
        start = np.array([0.3, y, 0.3])
        grasp, lift = np.array([0.4, y / 3, 0.1]), np.array([0.4, y / 3, 0.25])
        pos[arm] = track(start, [(0.5, 2.5, grasp), (3.5, 5.0, lift)], n)
        grip[arm] = t_s >= 3.0
    quat = {arm: np.tile([1.0, 0.0, 0.0, 0.0], (n, 1)) for arm in ARMS}
    return Demo("pouring", "p1", FPS, t_s, pos, quat, grip, make_frame0())


def make_frame0() -> DemoObservation:
    """A 32x24 first frame with two object masks."""
    masks = {"bottle": np.zeros((H, W), bool), "mug": np.zeros((H, W), bool)}
    masks["bottle"][4:10, 4:10] = True
    masks["mug"][12:20, 18:28] = True
    rgb = np.random.default_rng(0).integers(0, 255, (H, W, 3), dtype=np.uint8)
    K = np.array([[30.0, 0.0, 15.5], [0.0, 30.0, 11.5], [0.0, 0.0, 1.0]])
    T_world_cam = np.eye(4)
    T_world_cam[:3, 3] = [1.0, 0.0, 1.0]
    return DemoObservation(rgb, np.full((H, W), 1.2, np.float32), masks, K, T_world_cam)


def write_arrays(path: Path, arrays: Arrays) -> Path:
    """Write raw arrays as an npz (what another writer might produce)."""
    np.savez_compressed(path, **arrays)  # type: ignore[arg-type]
    return path


def test_round_trip_is_equal(tmp_path: Path) -> None:
    demo = make_demo()
    save_demo(tmp_path / "demo.npz", demo)
    loaded = load_demo(tmp_path / "demo.npz")
    assert loaded == demo
    assert loaded.frame0 == demo.frame0
    assert loaded.n_frames == 61 and loaded.duration_s == pytest.approx(6.0)
    assert loaded.t_s.dtype == np.float64 and loaded.frame0.depth_m.dtype == np.float32
    assert loaded.gripper_closed["left"].dtype == np.bool_ and loaded.frame0.rgb.dtype == np.uint8
    assert set(loaded.frame0.masks) == {"bottle", "mug"}


def test_unequal_demos_compare_unequal() -> None:
    demo, other = make_demo(), make_demo(duration_s=7.0)
    assert demo != other
    assert demo != "not a demo"


def test_save_keeps_the_given_name(tmp_path: Path) -> None:
    save_demo(tmp_path / "demo.bin", make_demo())
    assert (tmp_path / "demo.bin").is_file() and not (tmp_path / "demo.bin.npz").exists()


def test_file_stores_strings_as_unicode_and_all_keys(tmp_path: Path) -> None:
    save_demo(tmp_path / "demo.npz", make_demo())
    with np.load(tmp_path / "demo.npz", allow_pickle=False) as npz:
        assert set(REQUIRED_KEYS) <= set(npz.files)
        assert {"frame0_mask__bottle", "frame0_mask__mug"} <= set(npz.files)
        for key in ("task", "robot", "object_names"):
            assert npz[key].dtype.kind == "U"
        assert int(npz["format_version"]) == DEMO_FORMAT_VERSION


def test_ee_transform() -> None:
    demo = make_demo()
    T = demo.ee_transform("right", 30)
    np.testing.assert_allclose(T[:3, 3], demo.ee_pos_m["right"][30])
    np.testing.assert_allclose(T[:3, :3], np.eye(3))
    with pytest.raises(KeyError, match="left, right"):
        demo.ee_transform("middle", 0)


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(DemoError, match="file not found"):
        load_demo(tmp_path / "nope.npz")


def test_a_demo_without_read_permission_says_permission_denied_not_npz(tmp_path: Path) -> None:
    path = tmp_path / "demo.npz"
    save_demo(path, make_demo())
    path.chmod(0o200)  # write-only
    try:
        if os.access(path, os.R_OK):
            pytest.skip("running as root: chmod does not take read permission away")
        with pytest.raises(DemoError) as info:
            load_demo(path)
    finally:
        path.chmod(0o600)

    assert info.value.path == str(path)
    assert info.value.problem == "cannot read the file: permission denied"
    assert "not an npz" not in str(info.value)


def test_a_directory_is_not_a_demo_file(tmp_path: Path) -> None:
    with pytest.raises(DemoError) as info:
        load_demo(tmp_path)

    assert info.value.problem == "is a directory, not a demo file"


def test_not_an_npz(tmp_path: Path) -> None:
    (tmp_path / "demo.npz").write_text("hello")
    with pytest.raises(DemoError, match="not an npz"):
        load_demo(tmp_path / "demo.npz")


def test_truncated_archive(tmp_path: Path) -> None:
    save_demo(tmp_path / "demo.npz", make_demo())
    data = (tmp_path / "demo.npz").read_bytes()
    (tmp_path / "bad.npz").write_bytes(data[: len(data) // 2] + data[-200:])
    with pytest.raises(DemoError):
        load_demo(tmp_path / "bad.npz")


def test_pickled_object_array_is_refused(tmp_path: Path) -> None:
    arrays = demo_to_arrays(make_demo())
    arrays["task"] = np.array(["pouring", {"evil": 1}], dtype=object)
    np.savez(tmp_path / "demo.npz", **arrays)  # savez pickles object arrays
    with pytest.raises(DemoError, match="pickled data is refused") as info:
        load_demo(tmp_path / "demo.npz")
    assert "'task'" in str(info.value)


def _set(key: str, value: Callable[[Arrays], np.ndarray]) -> Callable[[Arrays], None]:
    def mutate(arrays: Arrays) -> None:
        arrays[key] = value(arrays)

    return mutate


def _drop(key: str) -> Callable[[Arrays], None]:
    def mutate(arrays: Arrays) -> None:
        del arrays[key]

    return mutate


def _nan_at(key: str, index: tuple[int, ...]) -> Callable[[Arrays], np.ndarray]:
    def value(arrays: Arrays) -> np.ndarray:
        arr = arrays[key].copy()
        arr[index] = np.nan
        return arr

    return value


def _shorten(arrays: Arrays) -> None:
    for key in [k for k in arrays if k.startswith(("t_s", "left_", "right_"))]:
        arrays[key] = arrays[key][:1]


BAD_FILES = {
    "missing key": (_drop("right_ee_pos_m"), ["'right_ee_pos_m'", "required keys", "t_s"]),
    "missing version": (_drop("format_version"), ["'format_version'"]),
    "missing mask": (_drop("frame0_mask__mug"), ["'frame0_mask__mug'"]),
    "wrong version": (
        _set("format_version", lambda a: np.array(2)),
        ["unsupported format_version 2", "supported versions: 1"],
    ),
    "wrong shape": (
        _set("left_ee_pos_m", lambda a: a["left_ee_pos_m"][:, :2]),
        ["'left_ee_pos_m'", "(61, 2)", "expected (T=61, 3)"],
    ),
    "wrong length": (
        _set("right_gripper_closed", lambda a: a["right_gripper_closed"][:-1]),
        ["'right_gripper_closed'", "(60,)", "(T=61,)"],
    ),
    "wrong dtype": (
        _set("left_gripper_closed", lambda a: a["left_gripper_closed"].astype(float)),
        ["'left_gripper_closed'", "float64", "expected bool"],
    ),
    "rgb not uint8": (
        _set("frame0_rgb", lambda a: a["frame0_rgb"].astype(np.int16)),
        ["'frame0_rgb'", "int16", "uint8"],
    ),
    "task not a string": (_set("task", lambda a: np.array(3.0)), ["'task'", "expected str"]),
    "non-finite position": (
        _set("left_ee_pos_m", _nan_at("left_ee_pos_m", (5, 1))),
        ["'left_ee_pos_m'", "non-finite"],
    ),
    "non-finite depth": (
        _set("frame0_depth_m", _nan_at("frame0_depth_m", (0, 0))),
        ["'frame0_depth_m'", "non-finite"],
    ),
    "non-unit quaternion": (
        _set("right_ee_quat_wxyz", lambda a: a["right_ee_quat_wxyz"] * 1.01),
        ["'right_ee_quat_wxyz'", "non-unit", "1.01"],
    ),
    "time not increasing": (
        _set("t_s", lambda a: np.where(np.arange(61) == 10, 0.5, a["t_s"])),
        ["t_s is not strictly increasing", "t_s[10]"],
    ),
    "single frame": (_shorten, ["1 frame", "at least 2"]),
    "time in milliseconds": (_set("t_s", lambda a: 1000.0 * a["t_s"]), ["fps 10", "t_s must be in seconds"]),
    "mask shape": (
        _set("frame0_mask__mug", lambda a: np.zeros((H, W - 1), bool)),
        ["'frame0_mask__mug'", "depth image", "(24, 31)", "(H=24, W=32)"],
    ),
    "rgb shape": (
        _set("frame0_rgb", lambda a: np.zeros((H, W + 1, 3), np.uint8)),
        ["'frame0_rgb'", "(H=24, W=32, 3)"],
    ),
    "negative depth": (
        _set("frame0_depth_m", lambda a: -a["frame0_depth_m"]),
        ["'frame0_depth_m'", "non-negative"],
    ),
    "duplicate object names": (
        _set("object_names", lambda a: np.array(["mug", "mug"])),
        ["object_names", "distinct"],
    ),
    "non-rigid camera pose": (
        _set("frame0_T_world_cam", lambda a: 2.0 * np.eye(4)),
        ["'frame0_T_world_cam'", "rigid"],
    ),
}


def make_stereo_demo() -> Demo:
    """:func:`make_demo` whose first frame carries its stereo partner's image, with gripper openings."""
    demo = make_demo()
    right = np.roll(demo.frame0.rgb, -2, axis=1)
    openings = {a: np.where(demo.gripper_closed[a], 0.06, 0.11) for a in ("left", "right")}
    return dataclasses.replace(
        demo,
        frame0=dataclasses.replace(demo.frame0, right_rgb=right, stereo_baseline_m=0.12),
        gripper_opening_m=openings,
    )


BAD_STEREO = {
    "baseline without image": (
        _drop("frame0_right_rgb"),
        ["'frame0_stereo_baseline_m'", "'frame0_right_rgb'"],
    ),
    "image without baseline": (_drop("frame0_stereo_baseline_m"), ["'frame0_right_rgb'", "too"]),
    "right image shape": (
        _set("frame0_right_rgb", lambda a: np.zeros((H - 1, W, 3), np.uint8)),
        ["'frame0_right_rgb'", "(H=24, W=32, 3)"],
    ),
    "non-positive baseline": (
        _set("frame0_stereo_baseline_m", lambda a: np.array(0.0)),
        ["'frame0_stereo_baseline_m'", "positive"],
    ),
}
BAD_FILES.update(BAD_STEREO)
BAD_FILES.update(
    {
        "one arm's opening": (_drop("right_gripper_opening_m"), ["'left_gripper_opening_m'", "too"]),
        "opening per frame": (
            _set("left_gripper_opening_m", lambda a: a["left_gripper_opening_m"][:-1]),
            ["'left_gripper_opening_m'", "(T=61,)"],
        ),
        "negative opening": (
            _set("right_gripper_opening_m", lambda a: a["right_gripper_opening_m"] - 1.0),
            ["'right_gripper_opening_m'", "non-negative"],
        ),
    }
)


@pytest.mark.parametrize("case", list(BAD_FILES))
def test_bad_file_gives_demo_error_naming_the_problem(tmp_path: Path, case: str) -> None:
    mutate, fragments = BAD_FILES[case]
    arrays = demo_to_arrays(make_stereo_demo())  # a valid demo with every optional key
    mutate(arrays)
    path = write_arrays(tmp_path / "demo.npz", arrays)
    with pytest.raises(DemoError) as info:
        load_demo(path)
    message = str(info.value)
    assert str(path) in message
    for fragment in fragments:
        assert fragment in message


def test_save_refuses_an_invalid_demo(tmp_path: Path) -> None:
    demo = make_demo()
    quat = dict(demo.ee_quat_wxyz)
    quat["left"] = 2.0 * quat["left"]
    bad = Demo(
        demo.task, demo.robot, demo.fps, demo.t_s, demo.ee_pos_m, quat, demo.gripper_closed, demo.frame0
    )
    with pytest.raises(DemoError, match="non-unit"):
        save_demo(tmp_path / "demo.npz", bad)
    assert not (tmp_path / "demo.npz").exists()


def test_demo_mappings_are_read_only() -> None:
    demo = make_demo()
    with pytest.raises(TypeError):
        demo.ee_pos_m["left"] = np.zeros((61, 3))


def test_stereo_pair_round_trips(tmp_path: Path) -> None:
    demo = make_stereo_demo()
    save_demo(tmp_path / "demo.npz", demo)
    loaded = load_demo(tmp_path / "demo.npz")
    assert loaded == demo
    assert loaded.frame0.right_rgb is not None and loaded.frame0.right_rgb.dtype == np.uint8
    assert loaded.frame0.stereo_baseline_m == pytest.approx(0.12)


def test_gripper_openings_round_trip_and_are_optional(tmp_path: Path) -> None:
    demo = make_stereo_demo()
    save_demo(tmp_path / "with.npz", demo)
    assert load_demo(tmp_path / "with.npz") == demo
    save_demo(tmp_path / "without.npz", make_demo())
    with np.load(tmp_path / "without.npz", allow_pickle=False) as npz:
        assert not set(OPENING_KEYS) & set(npz.files)
    assert load_demo(tmp_path / "without.npz").gripper_opening_m is None


def test_a_demo_without_stereo_keys_loads_without_a_pair(tmp_path: Path) -> None:
    save_demo(tmp_path / "demo.npz", make_demo())
    with np.load(tmp_path / "demo.npz", allow_pickle=False) as npz:
        assert not set(STEREO_KEYS) & set(npz.files)
    frame0 = load_demo(tmp_path / "demo.npz").frame0
    assert frame0.right_rgb is None and frame0.stereo_baseline_m is None
