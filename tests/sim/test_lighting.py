"""Scene illumination (``--lighting``): seeded conditions, today's lights under ``normal``."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest

from vlbc.compiler.tree_ir import TreeIR
from vlbc.robots.description import load_robot
from vlbc.runtime.cli import main
from vlbc.runtime.evaluation.episode import EpisodeConfig, EpisodeObserver, run_episode
from vlbc.runtime.evaluation.evaluate import cell_of
from vlbc.runtime.robot.protocol import Robot
from vlbc.runtime.sim.lighting import (
    LIGHTINGS,
    NORMAL,
    SensorNoise,
    UnknownLightingError,
    kelvin_to_rgb,
    lighting_for,
)
from vlbc.runtime.sim.mjcf import build_mjcf
from vlbc.runtime.sim.physics import Simulation
from vlbc.runtime.sim.tasks.registry import make_task

SEED = 100


def _model(lighting_name: str, seed: int = SEED) -> mujoco.MjModel:
    task = make_task("pouring")
    xml = build_mjcf(
        load_robot("p1"), task.build_scene(task.demo_placement()), lighting=lighting_for(lighting_name, seed)
    )
    return mujoco.MjModel.from_xml_string(xml)


def _mean_rgb(lighting_name: str, seed: int = SEED) -> float:
    task = make_task("pouring")
    sim = Simulation(
        load_robot("p1"), task.build_scene(task.demo_placement()), lighting_for(lighting_name, seed)
    )
    try:
        return float(sim.render_rgb("scene").mean())
    finally:
        sim.close()


def test_normal_lighting_compiles_the_two_fixed_shadowless_lights_and_the_default_headlight() -> None:
    model = _model("normal")
    assert model.nlight == 2
    np.testing.assert_array_equal(model.light_pos0, [[0.0, -0.5, 2.0], [0.0, 0.8, 2.0]])
    np.testing.assert_array_equal(model.light_diffuse, np.array([[0.8] * 3, [0.4] * 3], dtype=np.float32))
    expected_dir = np.array([[0.0, 0.3, -1.0], [0.0, -0.3, -1.0]])
    expected_dir /= np.linalg.norm(expected_dir, axis=1, keepdims=True)
    np.testing.assert_allclose(model.light_dir0, expected_dir, atol=1e-12)
    assert not model.light_castshadow.any()
    assert (model.light_type == mujoco.mjtLightType.mjLIGHT_SPOT).all()
    np.testing.assert_array_equal(model.light_ambient, 0.0)
    np.testing.assert_allclose(model.light_specular, 0.3)
    np.testing.assert_allclose(model.vis.headlight.ambient, 0.1)
    np.testing.assert_allclose(model.vis.headlight.diffuse, 0.4)
    np.testing.assert_allclose(model.vis.headlight.specular, 0.5)


def test_normal_is_the_default_of_the_mjcf_the_simulation_and_the_episode() -> None:
    task = make_task("pouring")
    scene = task.build_scene(task.demo_placement())
    assert build_mjcf(load_robot("p1"), scene) == build_mjcf(load_robot("p1"), scene, lighting=NORMAL)
    assert "<headlight" not in build_mjcf(load_robot("p1"), scene)
    assert lighting_for("normal", SEED) is NORMAL
    assert EpisodeConfig().lighting == "normal"


@pytest.mark.parametrize("name", LIGHTINGS)
def test_each_lighting_is_a_function_of_the_seed(name: str) -> None:
    assert lighting_for(name, SEED) == lighting_for(name, SEED)


@pytest.mark.parametrize("name", ["uneven", "dim", "bright"])
def test_seeded_lightings_differ_between_seeds(name: str) -> None:
    assert lighting_for(name, 101) != lighting_for(name, 102)


def test_uneven_light_has_a_shadow_casting_spot_light_tinted_by_its_colour_temperature() -> None:
    for seed in range(100, 106):
        lighting = lighting_for("uneven", seed)
        model = _model("uneven", seed)
        assert model.light_castshadow.any()
        spots = model.light_castshadow.astype(bool)
        assert (model.light_type[spots] == mujoco.mjtLightType.mjLIGHT_SPOT).all()
        assert lighting.kelvin is not None
        tint = np.asarray(kelvin_to_rgb(lighting.kelvin))
        diffuse = model.light_diffuse[spots][0]
        np.testing.assert_allclose(diffuse / diffuse.max(), tint / tint.max(), atol=1e-5)


def test_kelvin_tint_is_warm_below_daylight_and_cool_above() -> None:
    warm, cool = kelvin_to_rgb(2700.0), kelvin_to_rgb(10000.0)
    assert warm[0] == 1.0 and warm[2] < 0.6
    assert cool[2] == 1.0 and cool[0] < 0.9


def test_dim_light_renders_a_frame_about_a_third_as_bright_and_bright_light_a_brighter_one() -> None:
    normal = _mean_rgb("normal")
    assert 0.2 < _mean_rgb("dim") / normal < 0.45  # measured 0.39 at seed 100 (light scale 0.31)
    assert _mean_rgb("bright") / normal > 1.3  # measured 1.48 at seed 100 (saturation caps it)


def test_sensor_noise_is_seeded_and_larger_on_brighter_pixels() -> None:
    noise = SensorNoise()
    frame = np.zeros((64, 64, 3), np.uint8)
    frame[:, 32:] = 200
    a = noise.apply(frame, np.random.default_rng(1))
    np.testing.assert_array_equal(a, noise.apply(frame, np.random.default_rng(1)))
    diff = a.astype(np.float64) - frame
    dark_std, lit_std = diff[:, :32][frame[:, :32] == 0].std(), diff[:, 32:].std()
    assert lit_std > 3 * dark_std and lit_std == pytest.approx(np.sqrt(4 + 50), rel=0.15)


def test_only_dim_light_adds_sensor_noise() -> None:
    assert [lighting_for(n, SEED).noise is not None for n in LIGHTINGS] == [False, False, True, False]


def test_eval_cells_record_a_lighting_other_than_normal_and_keep_normal_cells_as_before() -> None:
    assert "lighting" not in cell_of("pouring", EpisodeConfig())
    assert cell_of("pouring", EpisodeConfig(lighting="uneven"))["lighting"] == "uneven"


def test_unknown_lighting_is_a_named_error_listing_the_choices() -> None:
    with pytest.raises(UnknownLightingError, match="valid choices: normal, uneven, dim, bright"):
        lighting_for("sunset", SEED)


@pytest.mark.parametrize("command", ["run", "eval"])
def test_cli_rejects_an_unknown_lighting_with_exit_2_listing_the_choices(
    command: str,
    pouring_spec_path: Path,
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.chdir(tmp_path)
    assert main([command, str(pouring_spec_path), "--seed", "100", "--lighting", "sunset"]) == 2
    err = capsys.readouterr().err
    assert "unknown lighting 'sunset'" in err and "normal, uneven, dim, bright" in err


def test_a_realistic_pour_under_uneven_light_succeeds(pouring_tree: TreeIR) -> None:
    """Seed 100: one hard-shadowed spot light at 5508 K (about 30 s of wall time)."""
    frames: list[float] = []

    class Brightness(EpisodeObserver):
        def on_sample(self, robot: Robot) -> None:
            if not frames:
                rgb = robot.observe("scene", with_rgb=True).rgb
                assert rgb is not None
                frames.append(float(rgb.mean()))

    result = run_episode(pouring_tree, EpisodeConfig(seed=SEED, lighting="uneven"), observers=[Brightness()])
    assert result.success, result.reason
    assert frames[0] == pytest.approx(50.3, abs=1.0)  # the uneven frame (normal: 79.9), bench_lighting
