"""How long the spec loader takes to refuse specs past its limits (size, values, strings).

The tests check where each refusal is located; this script measures how long it takes
(median of ``--rounds`` runs per case, on this machine), so a refusal that became slow
shows here rather than as a flaky timed test::

    python benchmarks/bench_spec_limits.py --rounds 5
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable

from vlbc.compiler.errors import SpecError
from vlbc.compiler.spec_limits import MAX_SPEC_BYTES, MAX_STRING_CHARS
from vlbc.compiler.spec_loader import parse_spec_text

CASES: dict[str, Callable[[], str]] = {
    "100 MB YAML text (size limit)": lambda: "task: " + "x" * 100_000_000,
    "200 000 YAML zeros (value limit)": lambda: "task: x\ndemo: d.npz\nobjects:\n" + "- 0\n" * 200_000,
    "45 000 DSL skill lines (value limit)": lambda: (
        'task x\ndemo "d.npz"\nobject a "a"\n' + "skill s left SC on a\n" * 45_000
    ),
    "a string past the string limit": lambda: "task: " + "s" * (MAX_STRING_CHARS + 1),
}


def refusal_s(text: str, path: str) -> float:
    """Seconds until the loader refuses ``text`` (it must refuse it)."""
    started_s = time.perf_counter()
    try:
        parse_spec_text(text, path)
    except SpecError:
        return time.perf_counter() - started_s
    raise SystemExit(f"{path}: accepted, expected a refusal")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args()
    print(f"limits: {MAX_SPEC_BYTES:,} bytes, {MAX_STRING_CHARS:,} characters a string")
    for name, make in CASES.items():
        text = make()
        path = "spec.vlb" if "DSL" in name else "spec.yaml"
        times = [refusal_s(text, path) for _ in range(args.rounds)]
        median_ms, max_ms = 1000 * statistics.median(times), 1000 * max(times)
        print(f"{name:40s} median {median_ms:8.1f} ms  (max {max_ms:.1f} ms)")


if __name__ == "__main__":
    main()
