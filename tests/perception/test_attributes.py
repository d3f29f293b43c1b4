"""Prompt attributes judged from a segment's colour and size."""

from __future__ import annotations

import pytest

from vlbc.runtime.perception.attributes import MAX_COLOUR_SCORE, colour_score, prompt_attributes


def test_a_prompt_gives_its_colour_and_size_words() -> None:
    attributes = prompt_attributes("the tall red mug")
    assert (attributes.colour, attributes.size) == ("red", "tall")
    assert not prompt_attributes("the water bottle").any


@pytest.mark.parametrize(
    ("rgb", "word"),
    [
        ((0.41, 0.14, 0.11), "red"),  # pouring's mug as rendered
        ((0.28, 0.43, 0.7), "blue"),  # inserting's pen
        ((0.42, 0.35, 0.08), "yellow"),  # inserting's cup
        ((0.36, 0.37, 0.39), "white"),  # pouring's open bottle (its dark inside)
        ((0.76, 0.86, 0.81), "white"),  # reorient's capped bottle
    ],
)
def test_rendered_targets_match_their_colour_word(rgb: tuple[float, float, float], word: str) -> None:
    assert colour_score(rgb, word) < MAX_COLOUR_SCORE


@pytest.mark.parametrize(
    ("rgb", "word"),
    [((0.58, 0.43, 0.76), "white"), ((0.2, 0.35, 0.85), "red"), ((0.36, 0.37, 0.39), "blue")],
)
def test_a_segment_of_another_colour_does_not_match(rgb: tuple[float, float, float], word: str) -> None:
    assert colour_score(rgb, word) >= MAX_COLOUR_SCORE
