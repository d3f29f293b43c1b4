"""CPU latency per frame of the Florence-2 + SAM2 grounder, on the sim camera's frame.

Run: ``python benchmarks/bench_grounder.py [--frames N] [--tokens T] [--full-size]``. Needs
the ``grounder`` extra (``pip install -c constraints.txt -e '.[grounder]'``); downloads nothing.

It prints the machine, then the median over ``N`` frames (after one warm-up frame) of each
stage of one grounding of the pouring scene camera's frame (640 x 480):

- ``florence_preprocess``: the processor (resize to Florence-2's input, tokenise the prompt);
- ``florence_generate``: the vision encoder, the text encoder and ``T`` greedy decoding steps
  (``min_new_tokens = max_new_tokens = T``: random weights would stop anywhere; an
  open-vocabulary answer for one object is about 8 tokens: the phrase, 4 locations, ``</s>``);
- ``sam2``: SAM2's image encoder and mask decoder for one box, upsampling and thresholding;
- ``total``: the sum, what one ``ground`` call costs.

``--flops`` also prints each stage's floating-point operations for one frame (PyTorch's
FLOP counter), which carry the figures to another CPU: latency ~ GFLOP / sustained GFLOP/s.

Default: the tiny random models of the tests (``tiny_grounder``). ``--full-size``: random
models of the real architectures (Florence-2-base: DaViT-B at 768 px and a 6+6-layer BART
of width 768, 0.23 B parameters; SAM2.1-hiera-tiny at 1024 px, 39 M), which cost what the
real weights cost (the arithmetic does not depend on the values).
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported: headless rendering

import argparse
import statistics
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from bench_speed import machine  # run as a script: benchmarks/ is on the path

from vlbc.robots.description import load_robot
from vlbc.runtime.perception.florence_sam import FlorenceSamGrounder, SamInput, load_florence_sam_grounder
from vlbc.runtime.sim.physics import Simulation
from vlbc.runtime.sim.tasks.registry import make_task

CAMERA = "scene"
PROMPT = "the mug"


def _frame() -> Any:
    task = make_task("pouring")
    sim = Simulation(load_robot("p1"), task.build_scene(task.demo_placement()))
    sim.step(0.3)
    rgb = sim.render_rgb(CAMERA)
    sim.close()
    return rgb


def _full_size() -> FlorenceSamGrounder:
    """Random Florence-2-base and SAM2.1-hiera-tiny (the real architectures), on the CPU."""
    import torch
    from transformers import (
        BartConfig,
        Florence2Config,
        Florence2ForConditionalGeneration,
        Florence2Processor,
        Sam2Config,
        Sam2Model,
    )
    from transformers.models.clip import CLIPImageProcessorPil

    from vlbc.runtime.perception.tiny_grounder import byte_tokenizer

    torch.manual_seed(100)
    tokenizer = byte_tokenizer()
    text = BartConfig(
        vocab_size=51289,
        d_model=768,
        encoder_layers=6,
        decoder_layers=6,
        encoder_attention_heads=12,
        decoder_attention_heads=12,
        encoder_ffn_dim=3072,
        decoder_ffn_dim=3072,
        max_position_embeddings=1024,
        bos_token_id=tokenizer.bos_token_id,
        eos_token_id=tokenizer.eos_token_id,
        pad_token_id=tokenizer.pad_token_id,
        decoder_start_token_id=tokenizer.eos_token_id,
    )
    config = Florence2Config(
        vision_config={"projection_dim": 768},  # DaViT-B: the defaults
        text_config=text.to_dict(),
        image_token_id=tokenizer.image_token_id,
    )
    florence = Florence2ForConditionalGeneration(config).eval()
    image_processor = CLIPImageProcessorPil(
        size={"height": 768, "width": 768},
        crop_size={"height": 768, "width": 768},
        do_center_crop=False,
        image_seq_length=577,
    )
    processor = Florence2Processor(image_processor=image_processor, tokenizer=tokenizer)
    sam = Sam2Model(Sam2Config()).eval()  # the defaults: sam2.1-hiera-tiny
    return FlorenceSamGrounder(florence, processor, sam, SamInput(size_px=1024))


def _stages(grounder: FlorenceSamGrounder, rgb: Any, tokens: int) -> dict[str, Callable[[], Any]]:
    import torch
    from PIL import Image

    height_px, width_px = rgb.shape[:2]
    box = (0.3 * width_px, 0.3 * height_px, 0.6 * width_px, 0.7 * height_px)
    state: dict[str, Any] = {}

    def preprocess() -> None:
        state["inputs"] = grounder.processor(
            text=f"{grounder.task}{PROMPT}", images=Image.fromarray(rgb), return_tensors="pt"
        )

    def generate() -> None:
        inputs = state["inputs"]
        with torch.inference_mode():
            grounder.florence.generate(
                input_ids=inputs["input_ids"],
                pixel_values=inputs["pixel_values"],
                max_new_tokens=tokens,
                min_new_tokens=tokens,
                num_beams=1,
                do_sample=False,
            )

    def sam2() -> None:
        grounder.segment(box, rgb)

    return {"florence_preprocess": preprocess, "florence_generate": generate, "sam2": sam2}


def _params_m(model: Any) -> float:
    return sum(p.numel() for p in model.parameters()) / 1e6


def bench(frames: int, tokens: int, full_size: bool, flops: bool = False) -> None:
    """Print the machine, the GFLOP of each stage (``flops``) and its median ms over ``frames`` frames."""
    import torch
    import transformers

    for key, value in machine().items():
        print(f"{key}: {value}")
    print(
        f"torch: {torch.__version__} ({torch.get_num_threads()} threads),"
        f" transformers: {transformers.__version__}"
    )
    rgb = _frame()
    if full_size:
        grounder = _full_size()
        kind = "full-size random (Florence-2-base, SAM2.1-hiera-tiny architectures)"
    else:
        from vlbc.runtime.perception.tiny_grounder import write_tiny_weights

        folder = write_tiny_weights(Path(tempfile.mkdtemp(prefix="vlbc_tiny_grounder_")))
        grounder = load_florence_sam_grounder(folder)
        kind = "tiny random (tests' tiny_grounder)"
    print(
        f"models: {kind}; Florence-2 {_params_m(grounder.florence):.2f} M params,"
        f" SAM2 {_params_m(grounder.sam):.2f} M params, SAM2 input {grounder.sam_input.size_px} px"
    )
    print(f"frame: {rgb.shape[1]} x {rgb.shape[0]} px, prompt {PROMPT!r}, {tokens} generated tokens, greedy")
    stages = _stages(grounder, rgb, tokens)
    times: dict[str, list[float]] = {name: [] for name in stages}
    times["total"] = []
    for frame in range(frames + 1):  # frame 0 warms up
        total = 0.0
        for name, fn in stages.items():
            t0 = time.perf_counter()
            fn()
            dt_ms = (time.perf_counter() - t0) * 1000
            total += dt_ms
            if frame > 0:
                times[name].append(dt_ms)
        if frame > 0:
            times["total"].append(total)
    if flops:
        from torch.utils.flop_counter import FlopCounterMode

        print("GFLOP per frame (torch.utils.flop_counter: matmuls and convolutions):")
        for name, fn in stages.items():
            counter = FlopCounterMode(display=False)
            with counter:
                fn()
            print(f"  {name:20s} {counter.get_total_flops() / 1e9:10.3f}")
    print(f"median over {frames} frames (ms):")
    for name, values in times.items():
        print(
            f"  {name:20s} {statistics.median(values):10.1f}   (min {min(values):.1f}, max {max(values):.1f})"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=10, help="timed frames (after one warm-up)")
    parser.add_argument("--tokens", type=int, default=8, help="generated tokens per frame")
    parser.add_argument("--full-size", action="store_true", help="the real architectures, random weights")
    parser.add_argument("--flops", action="store_true", help="also count each stage's GFLOP")
    args = parser.parse_args()
    bench(args.frames, args.tokens, args.full_size, args.flops)


if __name__ == "__main__":
    main()
