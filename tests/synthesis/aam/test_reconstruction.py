"""Section 5.1's reconstruction error, against a direct computation of its definition."""

import numpy as np
import pytest

from synthesis.aam import AAM, TrainingSet
from synthesis.aam.reconstruction import frame_errors
from synthesis.corpus import Corpus


@pytest.fixture(scope="module")
def measured(small_corpus):
    corpus = Corpus.open(small_corpus[0])
    training = TrainingSet.from_corpus(corpus, 30)
    models = {kind: AAM(kind).fit(training) for kind in ("base", "full")}
    clip = corpus.clips("speech", "test")[0]
    reference = models["base"]
    points = corpus.landmarks(clip)[:, reference.point_index_]
    shapes = np.stack([reference.to_model_frame(p).ravel() for p in points])
    appearances = np.stack(
        [reference.reference_.sample(image, p).ravel() for image, p in zip(corpus.frames(clip), points, strict=True)]
    )
    return models, shapes, appearances


@pytest.mark.parametrize("kind", ["base", "full"])
def test_frame_errors_are_the_papers_per_pixel_distance(measured, kind):
    """Frame by frame: the parameters that minimise the weighted error of the stacked shape and
    appearance (a least-squares solve of its own), the appearance they generate (the teeth filled
    for full), and the mean over reference pixels of the RGB distance to the sampled frame."""
    models, shapes, appearances = measured
    model = models[kind]
    stacked = np.hstack([model.shape_weight_ * model.shape_modes_, model.appearance_modes_])  # (M, 2V + 3P)
    expected = []
    for shape, appearance in zip(shapes, appearances, strict=True):
        target = np.concatenate(
            [model.shape_weight_ * (shape - model.mean_shape_.ravel()), appearance - model.mean_appearance_]
        )
        params = np.linalg.lstsq(stacked.T, target, rcond=None)[0]
        generated = model.reconstruct_appearance(params).ravel()
        pixels = (appearance - generated).reshape(-1, 3)
        expected.append(np.mean([np.sqrt(r * r + g * g + b * b) for r, g, b in pixels]))
    errors = frame_errors(model, shapes, appearances)
    np.testing.assert_allclose(errors, expected, rtol=1e-7)
    assert 0.5 < errors.mean() < 30  # a fit, on the 0-255 scale, not a perfect copy
