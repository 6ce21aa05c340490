"""A base AAM of the small corpus and its fitter, built once for the fitting tests."""

from __future__ import annotations

import pytest


@pytest.fixture(scope="session")
def small_model(small_corpus):
    from synthesis.aam import AAM, TrainingSet
    from synthesis.corpus import Corpus

    corpus = Corpus.open(small_corpus[0])
    data = TrainingSet.from_corpus(corpus, 36)
    return corpus, data, AAM("base", 17).fit(data)


@pytest.fixture(scope="session")
def small_fitter(small_model):
    from synthesis.fitting import AAMFitter

    _, data, model = small_model
    return AAMFitter().fit(model, data.frames.landmarks[:, model.point_index_])
