"""A study to answer through the participants' own path (services), shared by the loader and
export tests (with ``factories.take_study``): practice and trap rows, swapped sides."""

from __future__ import annotations

import pytest

from tests.evalsite.factories import add_stimuli, add_trap, create_study


@pytest.fixture
def preference_study(clip_library, media_root):
    """A preference study with practice and a trap: rows the loader must leave out."""
    add_stimuli(clip_library, systems=["base", "full"], sentences=["s1", "s2", "s3"], emotions=["happy", "sad"])
    add_trap(clip_library, system="cards", answer="angry")
    return create_study(
        kind="preference",
        systems=["base", "full"],
        sentences=["s1", "s2", "s3"],
        emotions=["happy", "sad"],
        ratings_per_item=4,
        items_per_participant=4,
        practice={"first": {"system": "base", "sentence": "s1", "emotion": "happy"},
                  "second": {"system": "full", "sentence": "s1", "emotion": "happy"}},
        traps=[{"first": {"system": "cards", "role": "trap"},
                "second": {"system": "base", "sentence": "s2", "emotion": "sad"}}],
    )  # fmt: skip
