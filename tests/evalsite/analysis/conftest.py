"""A study to answer through the participants' own path (services), shared by the loader and
export tests (with ``factories.take_study``): practice and trap rows, swapped sides."""

from __future__ import annotations

import pytest

from tests.evalsite.factories import preference_study_with_checks


@pytest.fixture
def preference_study(clip_library, media_root):
    return preference_study_with_checks(clip_library, ratings_per_item=4)
