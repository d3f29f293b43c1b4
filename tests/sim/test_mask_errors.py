"""The segmenter error model: each error appears where it should, seeded, never elsewhere."""

from __future__ import annotations

import numpy as np
import pytest

from vlbc.runtime.sim.mask_errors import MaskErrorModel, MaskScene, degrade, largest_part, wobble_boundary

BOTTLE, MUG, ROBOT = 3, 4, 1


def _scene(mug_col: int = 60, colours: dict[int, tuple[float, float, float]] | None = None) -> MaskScene:
    ids = np.full((120, 160), -1, dtype=np.int32)
    ids[40:80, 20:50] = BOTTLE  # (40, 30) bottle
    ids[40:80, mug_col : mug_col + 30] = MUG  # (40, 30) mug
    ids[0:10, :] = ROBOT
    default = {BOTTLE: (0.85, 0.9, 0.95), MUG: (0.85, 0.25, 0.2)}
    return MaskScene(ids, (BOTTLE, MUG), colours if colours is not None else default)


def _only(**rates: float) -> MaskErrorModel:
    zero = {"p_partial": 0.0, "p_missed": 0.0, "p_merge": 0.0, "p_false_positive": 0.0}
    return MaskErrorModel(**{**zero, **rates})


def test_boundary_noise_keeps_the_mask_close_to_the_truth() -> None:
    scene = _scene()
    truth = scene.body_ids == BOTTLE
    out = degrade(_only(), scene, BOTTLE, int(truth.sum()), np.random.default_rng(0))
    assert out.events == ("boundary",)
    iou = (out.mask & truth).sum() / (out.mask | truth).sum()
    assert 0.8 < iou < 1.0


def test_the_same_seed_gives_the_same_mask() -> None:
    scene = _scene()
    a = degrade(MaskErrorModel(), scene, BOTTLE, 1200, np.random.default_rng(7))
    b = degrade(MaskErrorModel(), scene, BOTTLE, 1200, np.random.default_rng(7))
    assert a.events == b.events
    assert np.array_equal(a.mask, b.mask)


def test_an_occluded_object_can_be_missed_but_a_fully_visible_one_cannot() -> None:
    scene = _scene()
    visible = int((scene.body_ids == BOTTLE).sum())
    model = _only(p_missed=1.0)
    assert degrade(model, scene, BOTTLE, visible, np.random.default_rng(0)).events == ("boundary",)
    occluded = degrade(model, scene, BOTTLE, 4 * visible, np.random.default_rng(0))
    assert occluded.events == ("missed",)
    assert not occluded.mask.any()


def test_a_partial_mask_keeps_only_the_largest_visible_part() -> None:
    ids = np.full((60, 60), -1, dtype=np.int32)
    ids[10:30, 5:25] = BOTTLE
    ids[40:45, 40:45] = BOTTLE  # a small part seen past an occluder
    assert largest_part(ids == BOTTLE).sum() == 400
    scene = MaskScene(ids, (BOTTLE,), {})
    out = degrade(
        _only(p_partial=1.0, boundary_sigma_px=0.0, boundary_bias_px=0.0),
        scene,
        BOTTLE,
        2000,
        np.random.default_rng(1),
    )
    assert out.events == ("partial", "boundary")
    assert not out.mask[40:45, 40:45].any()


def test_a_touching_object_is_merged_and_a_distant_one_is_not() -> None:
    model = _only(p_merge=1.0)
    touching = _scene(mug_col=51)
    merged = degrade(model, touching, BOTTLE, 1200, np.random.default_rng(0))
    assert "merged" in merged.events
    assert merged.mask[60, 70]
    apart = degrade(model, _scene(mug_col=100), BOTTLE, 1200, np.random.default_rng(0))
    assert "merged" not in apart.events


def test_the_robot_is_never_merged_into_an_object() -> None:
    ids = np.full((60, 60), -1, dtype=np.int32)
    ids[10:30, 10:30] = BOTTLE
    ids[30:40, 10:30] = ROBOT
    out = degrade(_only(p_merge=1.0), MaskScene(ids, (BOTTLE,), {}), BOTTLE, 400, np.random.default_rng(0))
    assert "merged" not in out.events


def test_a_look_alike_surface_can_be_added_but_a_differently_coloured_one_cannot() -> None:
    model = _only(p_false_positive=1.0)
    alike = _scene(mug_col=100, colours={BOTTLE: (0.85, 0.9, 0.95), MUG: (0.8, 0.85, 0.95)})
    assert "false_positive" in degrade(model, alike, BOTTLE, 1200, np.random.default_rng(0)).events
    assert (
        "false_positive"
        not in degrade(model, _scene(mug_col=100), BOTTLE, 1200, np.random.default_rng(0)).events
    )


@pytest.mark.parametrize("bias", [0.0, 1.0])
def test_the_bias_grows_or_shrinks_the_whole_mask(bias: float) -> None:
    mask = np.zeros((80, 80), dtype=bool)
    mask[20:60, 20:60] = True
    model = MaskErrorModel(boundary_sigma_px=0.0, boundary_bias_px=2.0)
    out = wobble_boundary(mask, model, np.random.default_rng(0), bias_draw=bias)
    assert (out.sum() > mask.sum()) == (bias > 0.5)
