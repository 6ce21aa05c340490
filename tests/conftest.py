"""Shared fixtures. Browser fixtures live in tests/e2e/conftest.py."""

from __future__ import annotations

import numpy as np
import pytest


@pytest.fixture(autouse=True)
def _empty_cache():
    """Computed results are cached by study id, and a rolled-back test's ids come round again."""
    from django.core.cache import cache

    cache.clear()
    yield


@pytest.fixture(autouse=True)
def _no_start_limits(settings):
    """Tests start many sessions from one address within seconds; the rate limits' own tests
    (tests/evalsite/security/test_rate_limits.py) set them again."""
    settings.EVALSITE_STARTS_PER_ADDRESS = None
    settings.EVALSITE_STARTS_PER_STUDY = None
    # Many tests start sessions without loading an item; tests/evalsite/security/test_provisional.py
    # sets the cap on such sessions again.
    settings.EVALSITE_PROVISIONAL_SESSIONS_PER_STUDY = 10**9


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


# The small corpus and voice serve the synthesis tests and the site's synthesis jobs alike.


@pytest.fixture(scope="session")
def small_corpus(tmp_path_factory):
    """A 6 emotions x 3 sentences corpus at 160 px, recorded once per test session."""
    from synthesis.actor.corpus import record_corpus

    out = tmp_path_factory.mktemp("corpora") / "small"
    corpus = record_corpus(out, sentences_per_emotion=3, seed=7, size=160, fps=25, test_fraction=0.34)
    return out, corpus


@pytest.fixture(scope="session")
def small_voice(small_corpus, tmp_path_factory):
    """A voice trained on the small corpus with a regions AAM."""
    from synthesis.aam import AAM, TrainingSet, save_model
    from synthesis.corpus import Corpus
    from synthesis.voice import train_voice

    root = tmp_path_factory.mktemp("voices")
    aam = AAM("regions").fit(TrainingSet.from_corpus(Corpus.open(small_corpus[0]), 30))
    save_model(aam, root / "regions.npz")
    train_voice(small_corpus[0], root / "regions.npz", root / "voice")
    return root / "voice"
