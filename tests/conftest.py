"""Shared fixtures. Browser fixtures live in tests/e2e/conftest.py."""

from __future__ import annotations

import numpy as np
import pytest


@pytest.fixture
def rng() -> np.random.Generator:
    """A seeded generator, so that every numerical test is deterministic."""
    return np.random.default_rng(20130623)


@pytest.fixture(scope="session")
def clip_library(tmp_path_factory):
    """Real encoded clips, made once per test run and copied into each stimulus."""
    from tests.evalsite.factories import ClipLibrary

    return ClipLibrary(tmp_path_factory.mktemp("clips"))


@pytest.fixture
def media_root(settings, tmp_path):
    """Each test stores its stimuli in a directory of its own."""
    settings.MEDIA_ROOT = tmp_path / "media"
    return settings.MEDIA_ROOT
