"""`vlbc run|eval --grounder florence2-sam2 --weights DIR`: exit 2 naming the fix; the episode's grounder."""

from __future__ import annotations

import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from vlbc.compiler.compile import compile_spec
from vlbc.compiler.spec_loader import load_spec
from vlbc.runtime.cli import main
from vlbc.runtime.evaluation.episode import EpisodeConfig

SPEC = Path(__file__).resolve().parents[1] / "specs" / "pouring.yaml"


def test_an_unknown_grounder_exits_2_naming_the_choices(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["run", str(SPEC), "--grounder", "owlvit"]) == 2
    assert "--grounder 'owlvit': valid choices: sim, florence2-sam2" in capsys.readouterr().err


def test_the_model_grounder_without_its_extra_exits_2_naming_the_install(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    monkeypatch.setitem(sys.modules, "transformers", None)
    assert main(["run", str(SPEC), "--grounder", "florence2-sam2", "--weights", str(tmp_path)]) == 2
    assert "pip install -c constraints.txt -e '.[grounder]'" in capsys.readouterr().err


def test_the_model_grounder_without_weights_exits_2_naming_the_flag(
    capsys: pytest.CaptureFixture[str],
) -> None:
    pytest.importorskip("transformers")
    assert main(["eval", str(SPEC), "--grounder", "florence2-sam2", "--trials", "1"]) == 2
    assert "needs --weights DIR" in capsys.readouterr().err


def test_a_weights_folder_without_the_models_exits_2_naming_the_layout(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    pytest.importorskip("transformers")
    assert main(["run", str(SPEC), "--grounder", "florence2-sam2", "--weights", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "no folder florence2/" in err and "sam2/ (config.json, model.safetensors)" in err


def test_the_episode_grounds_with_the_model_on_the_cameras_rgb(tmp_path: Path) -> None:
    pytest.importorskip("torch")
    pytest.importorskip("transformers")
    from vlbc.runtime.evaluation.episode import _setup
    from vlbc.runtime.perception.errors import ObjectLostError
    from vlbc.runtime.perception.florence_sam import FlorenceSamGrounder
    from vlbc.runtime.perception.tiny_grounder import write_tiny_weights

    weights = write_tiny_weights(tmp_path / "weights")
    config = replace(EpisodeConfig(seed=100), grounder="florence2-sam2", weights=str(weights))
    ep = _setup(compile_spec(load_spec(SPEC)), config, None, ())
    try:
        assert isinstance(ep.ctx.io._grounder, FlorenceSamGrounder)
        observation = ep.ctx.io.observe()
        assert observation.rgb is not None and observation.rgb.shape == (*observation.depth_m.shape, 3)
        try:
            mask = ep.ctx.io.ground("the mug", observation)
        except ObjectLostError as lost:  # random tiny weights: most often no box
            assert lost.prompt == "the mug"
        else:
            assert mask.shape == observation.depth_m.shape and mask.dtype == np.bool_
    finally:
        ep.sim.close()


def test_an_eval_cell_of_the_model_grounder_is_not_one_of_the_sims() -> None:
    from vlbc.runtime.evaluation.evaluate import cell_of

    model = replace(EpisodeConfig(), grounder="florence2-sam2", weights="/w")
    assert cell_of("pouring", model)["grounder"] == "florence2-sam2"
    assert "grounder" not in cell_of("pouring", EpisodeConfig())  # the sim's records are unchanged
