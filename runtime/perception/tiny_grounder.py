"""Tiny random Florence-2 and SAM2 weights, written in the layout the real grounder loads.

For the tests and ``benchmarks/bench_grounder.py``: the whole path of
:class:`~vlbc.runtime.perception.florence_sam.FlorenceSamGrounder` (processor, generation,
parsing, box prompt, mask) runs on them without a download. Random weights give random
boxes; only the plumbing, the shapes and the error handling are real. Needs the
``grounder`` extra (torch, transformers).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from vlbc.runtime.perception.florence_sam import FLORENCE_SUBDIR, SAM_SUBDIR, require_grounder_extra

__all__ = ["TinySizes", "byte_tokenizer", "write_tiny_weights"]

_SPECIAL_TOKENS = ("<s>", "<pad>", "</s>", "<unk>")
_TASK_TOKENS = ("<od>", "</od>", "<poly>", "</poly>", "<sep>")
VISION_STRIDE = 32  # Florence-2's DaViT downsamples by 4 * 2 * 2 * 2


@dataclass(frozen=True)
class TinySizes:
    """The tiny models' sizes.

    Attributes:
        florence_image_px: Florence-2's square input side (a multiple of 32; 768 for real weights).
        sam_image_px: SAM2's square input side (a multiple of 16; 1024 for real weights).
        hidden: the text model's width.
        answer_boxes: bias the random Florence-2 towards location tokens, so that it answers
            with boxes (random ones) and the path past the detection runs; False: purely
            random weights, which mostly answer with no box.
    """

    florence_image_px: int = 64
    sam_image_px: int = 64
    hidden: int = 32
    answer_boxes: bool = True


def byte_tokenizer() -> Any:
    """A byte-level BART tokenizer: every byte its own token, plus Florence-2's special tokens."""
    from tokenizers import pre_tokenizers
    from transformers import BartTokenizer

    alphabet = sorted(pre_tokenizers.ByteLevel.alphabet())
    vocab = {token: i for i, token in enumerate((*_SPECIAL_TOKENS, *alphabet))}
    tokenizer = BartTokenizer(vocab=vocab, merges=[], extra_special_tokens={"image_token": "<image>"})
    tokenizer.add_tokens([f"<loc_{k}>" for k in range(1000)] + list(_TASK_TOKENS))
    return tokenizer


def _write_florence(folder: Path, sizes: TinySizes) -> None:
    from transformers import (
        BartConfig,
        Florence2Config,
        Florence2ForConditionalGeneration,
        Florence2Processor,
    )
    from transformers.models.clip import CLIPImageProcessorPil

    tokenizer = byte_tokenizer()
    side = sizes.florence_image_px
    image_processor = CLIPImageProcessorPil(
        size={"height": side, "width": side},
        crop_size={"height": side, "width": side},
        do_center_crop=False,
        image_seq_length=(side // VISION_STRIDE) ** 2 + 1,  # the patch grid and one pooled token
    )
    ids = {
        "bos_token_id": tokenizer.bos_token_id,
        "eos_token_id": tokenizer.eos_token_id,
        "pad_token_id": tokenizer.pad_token_id,
    }
    h = sizes.hidden
    text = BartConfig(
        vocab_size=len(tokenizer),
        d_model=h,
        encoder_layers=1,
        decoder_layers=1,
        encoder_attention_heads=2,
        decoder_attention_heads=2,
        encoder_ffn_dim=2 * h,
        decoder_ffn_dim=2 * h,
        max_position_embeddings=256,
        decoder_start_token_id=ids["eos_token_id"],
        **ids,
    )
    vision = {
        "depths": [1, 1, 1, 1],
        "embed_dim": [8, 16, 16, h],
        "num_heads": [1, 1, 1, 1],
        "num_groups": [1, 1, 1, 1],
        "window_size": 2,
        "projection_dim": h,
        "max_position_embeddings": max(side // VISION_STRIDE, 2),
        "max_temporal_embeddings": 4,
    }
    config = Florence2Config(
        vision_config=vision,
        text_config=text.to_dict(),
        image_token_id=tokenizer.image_token_id,
    )
    model = Florence2ForConditionalGeneration(config)
    if sizes.answer_boxes:
        _answer_with_locations(model, tokenizer)
    model.save_pretrained(folder)
    Florence2Processor(image_processor=image_processor, tokenizer=tokenizer).save_pretrained(folder)


def _answer_with_locations(model: Any, tokenizer: Any) -> None:
    """Make the random decoder answer in location tokens, as a trained one does for a box.

    Every <loc_k> embedding (tied to the output layer) gets a shared direction ``v`` and the
    last decoder layer's output norm a bias along ``v``: each step's logits then favour the
    location tokens by a wide margin, while which bin wins still depends on the image and the
    position (the embeddings' random part is scaled up to matter). The answer is a run of
    random boxes with no label.
    """
    import torch

    weight = model.get_input_embeddings().weight
    loc_ids = tokenizer.convert_tokens_to_ids([f"<loc_{k}>" for k in range(1000)])
    direction = torch.randn(weight.shape[1])
    direction /= direction.norm()
    norm = model.model.language_model.decoder.layers[-1].final_layer_norm
    positions = model.model.language_model.decoder.embed_positions.weight
    with torch.no_grad():
        weight[loc_ids] = 10.0 * weight[loc_ids] + 2.0 * direction
        norm.bias.copy_(5.0 * direction)
        positions.mul_(50.0)  # each step's state, so its bin, set mostly by its position


def _write_sam(folder: Path, sizes: TinySizes) -> None:
    from transformers import Sam2Config, Sam2Model

    side = sizes.sam_image_px
    backbone = {
        "model_type": "sam2_hiera_det_model",
        "hidden_size": 8,
        "image_size": [side, side],
        "blocks_per_stage": [1, 1, 2, 1],
        "embed_dim_per_stage": [8, 16, 32, 64],
        "num_attention_heads_per_stage": [1, 1, 1, 1],
        "window_size_per_stage": [2, 2, 2, 2],
        "global_attention_blocks": [3],  # not a stage's first (query-pooling) block
        "window_positional_embedding_background_size": [2, 2],
    }
    config = Sam2Config(
        vision_config={
            "model_type": "sam2_vision_model",
            "backbone_config": backbone,
            "backbone_channel_list": [64, 32, 16, 8],
            "backbone_feature_sizes": [[side // s, side // s] for s in (4, 8, 16)],
            "fpn_hidden_size": 16,
        },
        prompt_encoder_config={
            "hidden_size": 16,
            "image_size": side,
            "patch_size": 16,
            "mask_input_channels": 4,
        },
        mask_decoder_config={
            "hidden_size": 16,
            "mlp_dim": 32,
            "num_attention_heads": 2,
            "iou_head_hidden_dim": 16,
        },
    )
    Sam2Model(config).save_pretrained(folder)


def write_tiny_weights(weights_dir: Path, seed: int = 100, sizes: TinySizes | None = None) -> Path:
    """Write random tiny Florence-2 and SAM2 into ``weights_dir/florence2`` and ``weights_dir/sam2``.

    Args:
        weights_dir: the folder to fill (made if missing).
        seed: torch's seed for the random weights.
        sizes: the models' sizes (None: :class:`TinySizes`' defaults).

    Returns:
        ``weights_dir``, ready for :func:`~vlbc.runtime.perception.florence_sam.load_florence_sam_grounder`.
    """
    require_grounder_extra("the tiny grounder weights")
    import torch

    sizes = sizes or TinySizes()
    torch.manual_seed(seed)
    _write_florence(weights_dir / FLORENCE_SUBDIR, sizes)
    _write_sam(weights_dir / SAM_SUBDIR, sizes)
    return weights_dir
