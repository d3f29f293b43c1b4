"""The Florence-2 + SAM2 grounder: answer parsing, box selection, masks, and the whole path on tiny models.

The models are built from tiny random configurations (nothing is downloaded): their boxes
and masks are random, so the tests check the plumbing (shapes, types, the named errors),
not what the models see.
"""

from __future__ import annotations

import json
import math
import re
import sys
from pathlib import Path

import numpy as np
import pytest

from vlbc.compiler.errors import MissingToolError
from vlbc.robots.description import load_robot
from vlbc.runtime.perception.anchors import ObjectAnchor, compute_anchor
from vlbc.runtime.perception.errors import ObjectLostError
from vlbc.runtime.perception.florence_sam import (
    Detection,
    GrounderWeightsError,
    SamInput,
    load_florence_sam_grounder,
    mask_from_logits,
    parse_detections,
    sam_box_px,
    sam_pixel_values,
    select_detection,
    split_pieces,
)
from vlbc.runtime.perception.observation import CameraObservation
from vlbc.runtime.sim.grounder import SimGrounder
from vlbc.runtime.sim.physics import Simulation
from vlbc.runtime.sim.tasks.registry import make_task

W, H = 640, 480


# --- parsing ---------------------------------------------------------------------------------------
def test_an_od_answer_parses_into_one_box_per_label_at_the_bin_centres() -> None:
    text = "</s><s>mug<loc_100><loc_200><loc_300><loc_400>spoon<loc_0><loc_10><loc_999><loc_20></s>"
    mug, spoon = parse_detections(split_pieces(text), W, H)
    assert mug.label == "mug"
    assert mug.box_xyxy_px == pytest.approx((100.5 * 0.64, 200.5 * 0.48, 300.5 * 0.64, 400.5 * 0.48))
    assert spoon.label == "spoon"
    assert spoon.box_xyxy_px[2] == pytest.approx(999.5 * 0.64)
    assert mug.score == spoon.score == 1.0


def test_a_phrase_grounding_answer_gives_each_phrase_all_its_boxes() -> None:
    text = (
        "<s>the red mug<loc_1><loc_2><loc_30><loc_40><loc_500><loc_500><loc_600><loc_700>"
        " a bottle<loc_5><loc_5><loc_9><loc_9></s>"
    )
    labels = [d.label for d in parse_detections(split_pieces(text), W, H)]
    assert labels == ["the red mug", "the red mug", "a bottle"]


def test_an_open_vocabulary_answer_without_a_label_still_gives_its_box() -> None:
    (box,) = parse_detections(split_pieces("</s><loc_10><loc_10><loc_20><loc_20></s>"), W, H)
    assert box.label == ""


def test_polygons_partial_boxes_and_boxes_without_area_are_dropped() -> None:
    text = "mug<poly><loc_1><loc_2><loc_3><loc_4></poly>cup<loc_5><loc_5><loc_5><loc_9><loc_1>"
    assert parse_detections(split_pieces(text), W, H) == ()


def test_a_detections_score_is_the_geometric_mean_probability_of_its_tokens() -> None:
    pieces = ["</s>", "mug", "<loc_1>", "<loc_2>", "<loc_30>", "<loc_40>", "</s>"]
    logprobs = [0.0, math.log(0.5), math.log(0.5), math.log(0.5), math.log(0.5), math.log(0.5), 0.0]
    (mug,) = parse_detections(pieces, W, H, logprobs)
    assert mug.score == pytest.approx(0.5)


def test_log_probabilities_of_another_length_are_refused() -> None:
    with pytest.raises(ValueError, match="2 pieces but 1"):
        parse_detections(["mug", "<loc_1>"], W, H, [0.0])


# --- selection --------------------------------------------------------------------------------------
def _det(label: str, score: float) -> Detection:
    return Detection(label, (0.0, 0.0, 10.0, 10.0), score)


def test_the_best_scoring_box_whose_label_shares_a_word_with_the_prompt_is_chosen() -> None:
    chosen = select_detection([_det("bottle", 0.9), _det("mug", 0.4), _det("red mug", 0.6)], "the red mug")
    assert chosen == _det("red mug", 0.6)


def test_an_unlabelled_box_answers_an_open_vocabulary_prompt_but_not_od() -> None:
    assert select_detection([_det("", 0.3)], "the mug").label == ""
    with pytest.raises(ObjectLostError, match="none matches"):
        select_detection([_det("", 0.3)], "the mug", "<OD>")


def test_no_detection_is_an_object_lost_error_naming_the_prompt() -> None:
    with pytest.raises(ObjectLostError, match=r"'the blue mug' lost: Florence-2 .* found no box"):
        select_detection([], "the blue mug")


def test_only_other_objects_is_an_object_lost_error_naming_what_was_found() -> None:
    with pytest.raises(ObjectLostError, match=r"found only \['bottle', 'spoon'\]") as info:
        select_detection([_det("spoon", 0.9), _det("bottle", 0.8)], "the mug")
    assert info.value.prompt == "the mug"


# --- SAM2 input and output ---------------------------------------------------------------------------
def test_sam_pixel_values_are_the_square_normalised_channels_first_image() -> None:
    rgb = np.full((H, W, 3), 255, np.uint8)
    values = sam_pixel_values(rgb, SamInput(size_px=32))
    assert values.shape == (3, 32, 32)
    assert values.dtype == np.float32
    assert values[0, 0, 0] == pytest.approx((1.0 - 0.485) / 0.229)


def test_a_box_is_scaled_into_sams_square_input() -> None:
    assert sam_box_px((64.0, 48.0, 320.0, 240.0), W, H, 1024) == pytest.approx([102.4, 102.4, 512.0, 512.0])


def test_mask_logits_are_upsampled_to_the_image_and_thresholded() -> None:
    logits = np.full((4, 4), -5.0)
    logits[1:3, 1:3] = 5.0
    mask = mask_from_logits(logits, 40, 80)
    assert mask.shape == (40, 80)
    assert mask.dtype == np.bool_
    assert mask[20, 40] and not mask[0, 0]
    assert not mask_from_logits(logits, 40, 80, threshold=6.0).any()


# --- loading -----------------------------------------------------------------------------------------
def test_a_missing_weights_folder_names_the_layout(tmp_path: Path) -> None:
    pytest.importorskip("transformers")
    with pytest.raises(GrounderWeightsError, match=r"no such folder.*florence2/ .*sam2/"):
        load_florence_sam_grounder(tmp_path / "nowhere")


def test_a_folder_without_the_sam2_weights_names_the_missing_file(tmp_path: Path) -> None:
    pytest.importorskip("transformers")
    for sub, files in (
        ("florence2", ("config.json", "model.safetensors", "tokenizer.json", "processor_config.json")),
    ):
        (tmp_path / sub).mkdir()
        for name in files:
            (tmp_path / sub / name).write_text("{}")
    (tmp_path / "sam2").mkdir()
    (tmp_path / "sam2" / "config.json").write_text("{}")
    with pytest.raises(GrounderWeightsError, match=r"sam2/ has no model\.safetensors or"):
        load_florence_sam_grounder(tmp_path)


def test_the_missing_extra_names_what_to_install(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.setitem(sys.modules, "transformers", None)  # import transformers -> ImportError
    hint = re.escape("pip install -c constraints.txt -e '.[grounder]'")
    with pytest.raises(MissingToolError, match=f"needs '(torch|transformers)'.*{hint}"):
        load_florence_sam_grounder(tmp_path)


# --- the whole path on tiny random models --------------------------------------------------------------
@pytest.fixture(scope="module")
def tiny_weights(tmp_path_factory: pytest.TempPathFactory) -> Path:
    pytest.importorskip("torch")
    pytest.importorskip("transformers")
    from vlbc.runtime.perception.tiny_grounder import write_tiny_weights

    return write_tiny_weights(tmp_path_factory.mktemp("grounder"), seed=100)


@pytest.fixture(scope="module")
def scene() -> tuple[CameraObservation, SimGrounder]:
    task = make_task("pouring")
    sim = Simulation(
        load_robot("p1"), task.build_scene(task.sample_placement(np.random.default_rng(100), "id"))
    )
    sim.step(0.3)
    return sim.observe("scene", with_rgb=True), SimGrounder(sim, task.labels, "scene")


def test_a_corrupt_config_is_a_weights_error_not_a_traceback(tiny_weights: Path, tmp_path: Path) -> None:
    import shutil

    broken = tmp_path / "broken"
    shutil.copytree(tiny_weights, broken)
    (broken / "sam2" / "config.json").write_text(json.dumps({"model_type": "no_such_model"}))
    with pytest.raises(
        GrounderWeightsError,
        match=re.escape("sam2/config.json has model_type 'no_such_model', not 'sam2' or 'sam2_video'"),
    ):
        load_florence_sam_grounder(broken)


def test_a_checkpoint_of_another_size_is_a_weights_error_not_random_weights(
    tiny_weights: Path, tmp_path: Path
) -> None:
    import shutil

    broken = tmp_path / "other"
    shutil.copytree(tiny_weights, broken)
    config = json.loads((broken / "sam2" / "config.json").read_text())
    config["mask_decoder_config"]["mlp_dim"] = 48  # the checkpoint's MLPs are 32 wide
    (broken / "sam2" / "config.json").write_text(json.dumps(config))
    with pytest.raises(GrounderWeightsError, match=r"sam2/ checkpoint does not fit its config\.json"):
        load_florence_sam_grounder(broken)


def test_the_tiny_grounder_grounds_a_prompt_in_a_rendered_frame_into_a_mask_and_an_anchor(
    tiny_weights: Path, scene: tuple[CameraObservation, SimGrounder]
) -> None:
    observation, _ = scene
    assert observation.rgb is not None
    grounder = load_florence_sam_grounder(tiny_weights, max_new_tokens=12)
    detections = grounder.detect("the mug", observation.rgb)
    assert detections, "seed 100's tiny Florence-2 answers this frame with a box; another seed may not"
    for detection in detections:
        x0, y0, x1, y1 = detection.box_xyxy_px
        assert 0 <= x0 < x1 <= observation.width and 0 <= y0 < y1 <= observation.height
        assert 0.0 < detection.score <= 1.0
    mask = grounder.ground("the mug", observation)
    assert mask.shape == (observation.height, observation.width)
    assert mask.dtype == np.bool_ and mask.any()
    anchor = compute_anchor(mask, observation, "centroid", False, prompt="the mug")
    assert np.all(np.isfinite(anchor.position_m)) and anchor.n_points >= 30


def test_purely_random_weights_return_a_mask_or_lose_the_named_object(
    tmp_path: Path, scene: tuple[CameraObservation, SimGrounder]
) -> None:
    pytest.importorskip("transformers")
    from vlbc.runtime.perception.tiny_grounder import TinySizes, write_tiny_weights

    weights = write_tiny_weights(tmp_path, seed=101, sizes=TinySizes(answer_boxes=False))
    observation, _ = scene
    try:
        mask = load_florence_sam_grounder(weights, max_new_tokens=12).ground("the mug", observation)
    except ObjectLostError as lost:
        assert lost.prompt == "the mug" and "'the mug' lost" in str(lost)
        assert "Florence-2" in lost.reason or "SAM2" in lost.reason
    else:
        assert mask.shape == (observation.height, observation.width) and mask.dtype == np.bool_


def test_a_box_goes_through_tiny_sam2_to_a_mask_and_an_anchor(
    tiny_weights: Path, scene: tuple[CameraObservation, SimGrounder], monkeypatch: pytest.MonkeyPatch
) -> None:
    observation, oracle = scene
    rows, cols = np.nonzero(oracle.ground("the mug", observation))  # the test's box, from the renderer
    box = (float(cols.min()), float(rows.min()), float(cols.max() + 1), float(rows.max() + 1))
    grounder = load_florence_sam_grounder(tiny_weights)
    monkeypatch.setattr(grounder, "detect", lambda prompt, rgb: (Detection("mug", box, 0.9),))
    try:
        mask = grounder.ground("the mug", observation)
    except ObjectLostError as lost:
        assert "SAM2's mask" in lost.reason
        return
    assert mask.shape == (observation.height, observation.width)
    assert mask.dtype == np.bool_
    try:
        anchor = compute_anchor(mask, observation, "centroid", False, prompt="the mug")
    except ObjectLostError as lost:
        assert lost.prompt == "the mug"
    else:
        assert isinstance(anchor, ObjectAnchor)
        assert np.all(np.isfinite(anchor.position_m)) and anchor.n_points >= 30


def test_an_observation_without_rgb_is_an_object_lost_error(
    tiny_weights: Path, scene: tuple[CameraObservation, SimGrounder]
) -> None:
    observation, _ = scene
    depth_only = CameraObservation(
        observation.depth_m, observation.K, observation.T_world_cam, observation.time_s
    )
    with pytest.raises(ObjectLostError, match="no RGB image"):
        load_florence_sam_grounder(tiny_weights).ground("the mug", depth_only)
