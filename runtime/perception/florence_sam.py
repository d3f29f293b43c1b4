"""A real grounder: Florence-2 finds the prompt's box, SAM2 turns the box into a mask.

The paper's perception front end (VLBiMan++ §III-A): Florence-2 (open-vocabulary
detection from the object prompt) gives boxes, SAM2 (box prompt) gives the object's
mask. Both are the native ``transformers`` models (no remote code, no hub access); their
weights come from a local folder the user provides::

    WEIGHTS/florence2/   config.json, model.safetensors, the processor and tokenizer files
    WEIGHTS/sam2/        config.json, model.safetensors (preprocessor_config.json optional)

``torch`` and ``transformers`` are the optional extra ``grounder``
(``pip install -c constraints.txt -e '.[grounder]'``); this module imports them only
inside :func:`load_florence_sam_grounder` and the grounder's methods, so ``import vlbc``
never needs them. The parsing, selection and mask functions here are pure numpy.

SAM2's pre- and post-processing (resize to the model's square input, ImageNet
normalisation, box scaling, bilinear upsampling of the low-resolution logits) are done here
rather than by ``Sam2Processor``, whose image processor needs ``torchvision``; they follow
``Sam2ImageProcessor`` and ``Sam2Processor`` step for step.
"""

from __future__ import annotations

import functools
import json
import math
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray

from vlbc.compiler.errors import MissingToolError, VlbcError
from vlbc.runtime.perception.errors import ObjectLostError
from vlbc.runtime.perception.observation import CameraObservation

__all__ = [
    "DETECTION_TASKS",
    "FLORENCE_SUBDIR",
    "INSTALL_HINT",
    "SAM_SUBDIR",
    "Detection",
    "FlorenceSamGrounder",
    "GrounderWeightsError",
    "SamInput",
    "load_cached_grounder",
    "load_florence_sam_grounder",
    "mask_from_logits",
    "parse_detections",
    "require_grounder_extra",
    "sam_box_px",
    "sam_pixel_values",
    "select_detection",
    "split_pieces",
]

INSTALL_HINT = "pip install -c constraints.txt -e '.[grounder]'"
FLORENCE_SUBDIR = "florence2"
SAM_SUBDIR = "sam2"
DETECTION_TASKS = ("<OPEN_VOCABULARY_DETECTION>", "<CAPTION_TO_PHRASE_GROUNDING>", "<OD>")
"""Florence-2 task tokens whose answers are boxes: the prompt's phrase (the default), the
phrases of a caption (the prompt), or every object with its category (the prompt unused)."""
LOC_BINS = 1000  # Florence-2 quantises each image axis into 1000 <loc_k> bins
IMAGENET_MEAN = (0.485, 0.456, 0.406)  # SAM2's normalisation (Sam2ImageProcessor's default)
IMAGENET_STD = (0.229, 0.224, 0.225)
_WEIGHT_FILES = ("model.safetensors", "model.safetensors.index.json", "pytorch_model.bin")
_TOKENIZER_FILES = ("tokenizer.json", "vocab.json")
_PROCESSOR_FILES = ("processor_config.json", "preprocessor_config.json")
_STOP_WORDS = frozenset({"the", "a", "an", "of", "on", "in", "to", "with", "and", "at", "from"})
_LOC = re.compile(r"<loc_(\d+)>")
_PIECE = re.compile(r"<[^<>]+>|[^<]+")


class GrounderWeightsError(VlbcError):
    """The grounder's weights folder lacks a file or holds weights the models cannot load.

    Args:
        weights_dir: the folder given with ``--weights``.
        problem: what is missing or wrong, in a few words.
    """

    def __init__(self, weights_dir: str, problem: str) -> None:
        self.weights_dir = weights_dir
        self.problem = problem
        super().__init__(
            f"grounder weights {weights_dir!r}: {problem}; expected {FLORENCE_SUBDIR}/ (config.json,"
            f" model.safetensors, processor_config.json or preprocessor_config.json, tokenizer.json or"
            f" vocab.json) and {SAM_SUBDIR}/ (config.json, model.safetensors), as docs/grounder.md shows"
        )


@dataclass(frozen=True)
class Detection:
    """One box of a Florence-2 answer.

    Attributes:
        label: the phrase or category the box belongs to ("" when the answer gave none).
        box_xyxy_px: (x_min, y_min, x_max, y_max) in image pixels (x = column, y = row).
        score: the model's probability of the detection's tokens (geometric mean, 0..1);
            1.0 when parsed from text without scores.
    """

    label: str
    box_xyxy_px: tuple[float, float, float, float]
    score: float = 1.0


@dataclass(frozen=True)
class SamInput:
    """SAM2's image preprocessing.

    Attributes:
        size_px: the model's square input side (``prompt_encoder_config.image_size``).
        mean: per-channel normalisation mean (RGB, of values in 0..1).
        std: per-channel normalisation standard deviation.
        mask_threshold: logit above which a pixel is the object.
    """

    size_px: int = 1024
    mean: tuple[float, float, float] = IMAGENET_MEAN
    std: tuple[float, float, float] = IMAGENET_STD
    mask_threshold: float = 0.0


def split_pieces(text: str) -> list[str]:
    """Florence-2's decoded answer as pieces: each ``<...>`` token alone, the text between whole."""
    return _PIECE.findall(text)


def _dequantize(bins: Sequence[int], width_px: int, height_px: int) -> tuple[float, float, float, float]:
    """A box of four <loc_k> bins in pixels: each bin's centre (Florence2PostProcessor.dequantize)."""
    x0, y0, x1, y1 = ((b + 0.5) for b in bins)
    sx, sy = width_px / LOC_BINS, height_px / LOC_BINS
    return (x0 * sx, y0 * sy, x1 * sx, y1 * sy)


def parse_detections(
    pieces: Sequence[str],
    width_px: int,
    height_px: int,
    logprobs: Sequence[float] | None = None,
) -> tuple[Detection, ...]:
    """Boxes of a Florence-2 detection answer (``<OD>``, open-vocabulary, phrase grounding).

    The answer is ``label<loc_x0><loc_y0><loc_x1><loc_y1>...``: a label followed by one or more
    boxes of four location tokens each. A label's trailing locations that do not make a
    whole box, polygons (``<poly>...</poly>``) and boxes with no area are dropped.

    Args:
        pieces: the answer's tokens, each decoded alone (special tokens kept), or
            :func:`split_pieces` of its text.
        width_px: width of the image the answer is about.
        height_px: its height.
        logprobs: per piece, the log-probability the model gave it (None: scores of 1).

    Returns:
        The detections in answer order.
    """
    if logprobs is not None and len(logprobs) != len(pieces):
        raise ValueError(f"{len(pieces)} pieces but {len(logprobs)} log-probabilities")
    detections: list[Detection] = []
    label_parts: list[str] = []
    locs: list[int] = []
    logps: list[float] = []
    in_polygon = False

    def flush() -> None:
        label = " ".join("".join(label_parts).split())
        score = math.exp(sum(logps) / len(logps)) if logps and logprobs is not None else 1.0
        for i in range(0, len(locs) - 3, 4):
            box = _dequantize(locs[i : i + 4], width_px, height_px)
            if box[2] > box[0] and box[3] > box[1]:
                detections.append(Detection(label, box, score))
        label_parts.clear()
        locs.clear()
        logps.clear()

    for i, piece in enumerate(pieces):
        logp = logprobs[i] if logprobs is not None else 0.0
        loc = _LOC.fullmatch(piece)
        if piece == "<poly>":
            in_polygon = True
        elif piece == "</poly>":
            in_polygon = False
        elif loc is not None:
            if not in_polygon:
                locs.append(min(int(loc.group(1)), LOC_BINS - 1))
                logps.append(logp)
        elif piece.startswith("<") and piece.endswith(">"):
            continue  # <s>, </s>, <pad>, <sep>, ...: no label text
        else:
            if locs:
                flush()
            label_parts.append(piece)
            logps.append(logp)
    flush()
    return tuple(detections)


def _words(text: str) -> set[str]:
    return {w for w in re.findall(r"[a-z0-9]+", text.lower()) if w not in _STOP_WORDS}


def select_detection(
    detections: Sequence[Detection], prompt: str, task: str = DETECTION_TASKS[0]
) -> Detection:
    """The detection that answers the prompt: the highest score among those whose label matches.

    A label matches when it shares a word with the prompt (articles and prepositions aside).
    For the tasks that take the prompt as input (open-vocabulary detection, phrase
    grounding) an empty label also matches: the model answered the prompt with boxes only.

    Raises:
        ObjectLostError: no detection, or none whose label matches (naming the labels found).
    """
    if not detections:
        raise ObjectLostError(prompt, f"Florence-2 {task} found no box")
    wanted = _words(prompt)
    prompt_is_input = task != "<OD>"
    matching = [
        d for d in detections if (_words(d.label) & wanted) or (prompt_is_input and not d.label.strip())
    ]
    if not matching:
        labels = sorted({d.label for d in detections})
        raise ObjectLostError(prompt, f"Florence-2 {task} found only {labels}, none matches the prompt")
    return max(matching, key=lambda d: d.score)


def sam_pixel_values(rgb: NDArray[np.uint8], sam: SamInput) -> NDArray[np.float32]:
    """SAM2's input image (3, S, S): bilinear resize to the square input, /255, normalised."""
    resized = cv2.resize(rgb, (sam.size_px, sam.size_px), interpolation=cv2.INTER_LINEAR)
    scaled = resized.astype(np.float32) / 255.0
    normalised = (scaled - np.asarray(sam.mean, np.float32)) / np.asarray(sam.std, np.float32)
    return np.ascontiguousarray(normalised.transpose(2, 0, 1), dtype=np.float32)


def sam_box_px(
    box_xyxy_px: Sequence[float], width_px: int, height_px: int, size_px: int
) -> NDArray[np.float32]:
    """A box in image pixels as SAM2's box prompt (4,) in its square input's pixels."""
    x0, y0, x1, y1 = box_xyxy_px
    sx, sy = size_px / width_px, size_px / height_px
    return np.array([x0 * sx, y0 * sy, x1 * sx, y1 * sy], np.float32)


def mask_from_logits(
    logits: NDArray[np.floating], height_px: int, width_px: int, threshold: float = 0.0
) -> NDArray[np.bool_]:
    """SAM2's low-resolution mask logits (h, w) as an (H, W) bool mask of the image.

    The logits are upsampled bilinearly to the image (half-pixel centres, as
    ``F.interpolate(align_corners=False)``) and thresholded.
    """
    if logits.ndim != 2:
        raise ValueError(f"mask logits must be (h, w), got shape {logits.shape}")
    up = cv2.resize(logits.astype(np.float32), (width_px, height_px), interpolation=cv2.INTER_LINEAR)
    return np.asarray(up > threshold, dtype=bool)


class FlorenceSamGrounder:
    """A :class:`~vlbc.runtime.perception.grounder.Grounder`: Florence-2 box, SAM2 mask.

    Build it with :func:`load_florence_sam_grounder`; the constructor takes loaded models
    (the tests pass tiny random ones).

    Args:
        florence: a ``Florence2ForConditionalGeneration`` in eval mode.
        processor: its ``Florence2Processor``.
        sam: a ``Sam2Model`` in eval mode.
        sam_input: SAM2's preprocessing.
        task: the Florence-2 task token (one of :data:`DETECTION_TASKS`).
        max_new_tokens: the longest answer Florence-2 may generate.
        num_beams: Florence-2's beam search width (1: greedy, the fastest).
    """

    def __init__(
        self,
        florence: Any,
        processor: Any,
        sam: Any,
        sam_input: SamInput,
        task: str = DETECTION_TASKS[0],
        max_new_tokens: int = 64,
        num_beams: int = 1,
    ) -> None:
        if task not in DETECTION_TASKS:
            raise ValueError(f"task {task!r}: valid tasks: {', '.join(DETECTION_TASKS)}")
        self.florence = florence
        self.processor = processor
        self.sam = sam
        self.sam_input = sam_input
        self.task = task
        self.max_new_tokens = max_new_tokens
        self.num_beams = num_beams

    def detect(self, prompt: str, rgb: NDArray[np.uint8]) -> tuple[Detection, ...]:
        """Florence-2's boxes for ``prompt`` in an (H, W, 3) uint8 RGB image."""
        import torch
        from PIL import Image

        height_px, width_px = rgb.shape[:2]
        text = self.task if self.task == "<OD>" else f"{self.task}{prompt}"
        inputs = self.processor(text=text, images=Image.fromarray(rgb), return_tensors="pt")
        with torch.inference_mode():
            out = self.florence.generate(
                input_ids=inputs["input_ids"],
                pixel_values=inputs["pixel_values"],
                max_new_tokens=self.max_new_tokens,
                num_beams=self.num_beams,
                do_sample=False,
                output_scores=True,
                return_dict_in_generate=True,
            )
            logprobs = self.florence.compute_transition_scores(
                out.sequences,
                out.scores,
                beam_indices=getattr(out, "beam_indices", None),
                normalize_logits=True,
            )[0]
        generated = out.sequences[0, -logprobs.shape[0] :].tolist()
        tokenizer = self.processor.tokenizer
        pieces = [tokenizer.decode([token_id], skip_special_tokens=False) for token_id in generated]
        return parse_detections(pieces, width_px, height_px, logprobs.tolist())

    def segment(self, box_xyxy_px: Sequence[float], rgb: NDArray[np.uint8]) -> NDArray[np.bool_]:
        """SAM2's (H, W) bool mask for a box prompt in an RGB image."""
        import torch

        height_px, width_px = rgb.shape[:2]
        pixel_values = torch.from_numpy(sam_pixel_values(rgb, self.sam_input))[None]
        box = sam_box_px(box_xyxy_px, width_px, height_px, self.sam_input.size_px)
        with torch.inference_mode():
            out = self.sam(
                pixel_values=pixel_values,
                input_boxes=torch.from_numpy(box)[None, None],
                multimask_output=False,
            )
        logits = out.pred_masks[0, 0, 0].float().numpy()  # (batch, objects, masks, h, w)
        return mask_from_logits(logits, height_px, width_px, self.sam_input.mask_threshold)

    def ground(self, prompt: str, observation: CameraObservation) -> NDArray[np.bool_]:
        """The object's (H, W) bool mask: the best-matching Florence-2 box, segmented by SAM2.

        Raises:
            ObjectLostError: the frame has no RGB image, Florence-2 found no matching box, or
                SAM2's mask of the box is empty.
        """
        rgb = observation.rgb
        if rgb is None:
            raise ObjectLostError(prompt, "the observation has no RGB image (Florence-2 needs colour)")
        best = select_detection(self.detect(prompt, rgb), prompt, self.task)
        mask = self.segment(best.box_xyxy_px, rgb)
        if not mask.any():
            box = [round(v, 1) for v in best.box_xyxy_px]
            raise ObjectLostError(prompt, f"SAM2's mask of Florence-2's box {box} px is empty")
        return mask


def _require(weights_dir: Path, sub: str, groups: Sequence[Sequence[str]]) -> Path:
    """``weights_dir/sub``, with one file of each group in it; :class:`GrounderWeightsError` otherwise."""
    folder = weights_dir / sub
    if not folder.is_dir():
        raise GrounderWeightsError(str(weights_dir), f"no folder {sub}/")
    for names in groups:
        if not any((folder / name).is_file() for name in names):
            raise GrounderWeightsError(str(weights_dir), f"{sub}/ has no {' or '.join(names)}")
    return folder


def _load_model(
    model_class: Any, folder: Path, model_types: tuple[str, ...], weights_dir: Path, torch: Any
) -> Any:
    """``model_class`` from ``folder`` in eval mode, every weight from the checkpoint.

    ``from_pretrained`` only warns when the config names another model or a weight is
    missing (it initialises those at random): here that is an error. ``model_types`` are the
    configs the class loads (SAM2's video checkpoints, ``sam2_video``, hold the image model).
    """
    found = json.loads((folder / "config.json").read_text()).get("model_type")
    if found not in model_types:
        wanted = " or ".join(repr(t) for t in model_types)
        raise GrounderWeightsError(
            str(weights_dir), f"{folder.name}/config.json has model_type {found!r}, not {wanted}"
        )
    try:
        model, info = model_class.from_pretrained(
            folder, local_files_only=True, dtype=torch.float32, output_loading_info=True
        )
    except RuntimeError as exc:  # transformers refuses weights of another shape than the config's
        raise GrounderWeightsError(
            str(weights_dir), f"{folder.name}/ checkpoint does not fit its config.json ({exc})"
        ) from exc
    for kind in ("missing_keys", "mismatched_keys"):
        keys = sorted(str(k) for k in info.get(kind, ()))
        if keys:
            shown = ", ".join(keys[:3]) + (", ..." if len(keys) > 3 else "")
            raise GrounderWeightsError(
                str(weights_dir),
                f"{folder.name}/ checkpoint has {len(keys)} {kind.replace('_', ' ')} ({shown})",
            )
    return model.eval()


def _sam_input(folder: Path, sam_config: Any) -> SamInput:
    """SAM2's preprocessing: the model's input side, the folder's preprocessor_config.json statistics."""
    size_px = int(sam_config.prompt_encoder_config.image_size)
    path = folder / "preprocessor_config.json"
    if not path.is_file():
        return SamInput(size_px=size_px)
    config = json.loads(path.read_text())
    return SamInput(
        size_px=size_px,
        mean=tuple(config.get("image_mean", IMAGENET_MEAN)),
        std=tuple(config.get("image_std", IMAGENET_STD)),
    )


def require_grounder_extra(purpose: str = "--grounder florence2-sam2") -> None:
    """Raise :class:`MissingToolError` naming the extra when torch or transformers is missing."""
    for module, package in (("torch", "torch"), ("transformers", "transformers")):
        try:
            __import__(module)
        except ImportError as exc:
            raise MissingToolError(package, purpose, [INSTALL_HINT]) from exc
    import transformers

    for name in ("Florence2ForConditionalGeneration", "Florence2Processor", "Sam2Model"):
        if not hasattr(transformers, name):
            raise MissingToolError(
                f"transformers with {name} (installed: {transformers.__version__})", purpose, [INSTALL_HINT]
            )


@functools.lru_cache(maxsize=2)
def load_cached_grounder(weights_dir: str) -> FlorenceSamGrounder:
    """:func:`load_florence_sam_grounder` with the defaults, loaded once per process and folder.

    The episodes of one ``vlbc eval`` worker share the models (loading them takes seconds).
    """
    return load_florence_sam_grounder(Path(weights_dir))


def load_florence_sam_grounder(
    weights_dir: Path, task: str = DETECTION_TASKS[0], max_new_tokens: int = 64, num_beams: int = 1
) -> FlorenceSamGrounder:
    """The grounder with the weights in ``weights_dir`` (``florence2/`` and ``sam2/``), on the CPU.

    Nothing is downloaded: both models load with ``local_files_only=True``.

    Raises:
        MissingToolError: torch or transformers (the ``grounder`` extra) is not installed.
        GrounderWeightsError: a folder or file is missing, or the models cannot load it.
    """
    require_grounder_extra()
    import torch
    from transformers import Florence2ForConditionalGeneration, Florence2Processor, Sam2Model

    weights_dir = Path(weights_dir)
    if not weights_dir.is_dir():
        raise GrounderWeightsError(str(weights_dir), "no such folder")
    florence_dir = _require(
        weights_dir, FLORENCE_SUBDIR, [("config.json",), _WEIGHT_FILES, _TOKENIZER_FILES, _PROCESSOR_FILES]
    )
    sam_dir = _require(weights_dir, SAM_SUBDIR, [("config.json",), _WEIGHT_FILES])
    try:
        florence = _load_model(
            Florence2ForConditionalGeneration, florence_dir, ("florence2",), weights_dir, torch
        )
        processor = Florence2Processor.from_pretrained(florence_dir, local_files_only=True)
        sam = _load_model(Sam2Model, sam_dir, ("sam2", "sam2_video"), weights_dir, torch)
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise GrounderWeightsError(str(weights_dir), f"cannot load: {exc}") from exc
    return FlorenceSamGrounder(
        florence, processor, sam, _sam_input(sam_dir, sam.config), task, max_new_tokens, num_beams
    )
