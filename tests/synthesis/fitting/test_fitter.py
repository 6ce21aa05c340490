"""The project-out inverse-compositional fitter on images with known answers."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from synthesis.aam.procrustes import apply, similarity
from synthesis.fitting.evaluation import interocular, normalised_error, perturbed_start
from synthesis.fitting.fitter import compose, image_pyramid


def test_compose_with_a_translation_increment_moves_the_shape_through_the_warp(small_fitter):
    level = small_fitter.levels_[-1]
    reference = level.frame.shape
    transform = np.array([[1.5, -0.2, 40.0], [0.2, 1.5, 30.0]])  # reference -> image, a similarity
    shape = apply(transform, reference)
    assert_allclose(compose(level, shape, np.zeros_like(reference)), shape, atol=1e-9)
    increment = np.tile([1.0, -2.0], (len(reference), 1))
    # W(x; p) o W(x; dp)^-1 on the vertices: T(s0 - dp) = T(s0) - A dp for a similarity T = (A, t).
    expected = shape - increment @ transform[:, :2].T
    assert_allclose(compose(level, shape, increment), expected, atol=1e-9)


def test_image_pyramid_halves_by_gaussian_smoothing():
    image = np.zeros((64, 48, 3), np.uint8)
    levels = image_pyramid(image, (0.25, 0.5, 1.0))
    assert [lvl.shape[:2] for lvl in levels] == [(16, 12), (32, 24), (64, 48)]
    assert all(lvl.dtype == np.float32 for lvl in levels)


def test_fits_a_rendered_model_instance_from_a_perturbed_start(small_model, small_fitter, rng):
    # An image the model can explain exactly: its own rendering, whose vertices are known.
    model = small_model[2]
    worst, residuals = 0.0, []
    for _ in range(5):
        params = rng.standard_normal(model.n_modes) * model.mode_sd_ * 0.7
        image = model.render(params)
        truth = model.landmarks(params)
        start = perturbed_start(model.mean_shape_, truth, rng, noise=0.1)
        assert np.abs(start - truth).mean() > 1.0  # the start is really off
        result = small_fitter.align(image, start)
        worst = max(worst, float(np.linalg.norm(result.shape - truth, axis=1).mean()))
        # as good a fit as the truth itself (the rendered image's ring of edge pixels, where the
        # face meets the backdrop, keeps neither at zero)
        residuals.append(result.residual / small_fitter.residual(image, truth))
    assert worst < 0.4, residuals  # pixels, at 160 x 160
    assert max(residuals) < 1.25, residuals


def test_fit_residual_is_low_at_the_truth_and_high_far_from_it(small_model, small_fitter):
    corpus, _, model = small_model
    clip = corpus.clips("speech", "test")[0]
    image, points = corpus.frames(clip)[5], corpus.landmarks(clip)[5]
    truth = points[model.point_index_]
    at_truth = small_fitter.residual(image, truth)
    off = small_fitter.residual(image, truth + (8, 6))
    assert at_truth < 8 < 20 < off


@pytest.mark.slow
@pytest.mark.parametrize("noise", [0.1])
def test_held_out_frames_from_perturbed_starts_meet_the_accuracy_target(small_model, small_fitter, rng, noise):
    """Issue 6: <= 2% of the inter-ocular distance on >= 98% of frames of clips not built from."""
    corpus, _, model = small_model
    errors = []
    for clip in corpus.clips("speech", "test"):
        for image, points in list(zip(corpus.frames(clip), corpus.landmarks(clip), strict=True))[::3]:
            truth = points[model.point_index_]
            start = perturbed_start(model.mean_shape_, truth, rng, noise)
            result = small_fitter.align(image, start)
            errors.append(normalised_error(result.shape, truth, interocular(points, corpus.groups)))
    errors = np.array(errors)
    assert len(errors) > 100
    assert np.mean(errors <= 0.02) >= 0.98, np.sort(errors)[-5:]


def test_perturbed_start_follows_the_noise_convention(rng):
    truth = np.array([[0.0, 0.0], [30, 0], [30, 40], [0, 40], [15, 20]]) + 100
    starts = np.stack([perturbed_start(truth, truth, rng, noise=0.1) for _ in range(4000)])
    shifts = starts.mean(1) - truth.mean(0)
    # Translation sd = noise * extent / 3 per axis: 1.0 px in x (extent 30), 1.33 px in y (extent 40).
    assert_allclose(shifts.std(0), [1.0, 4 / 3], rtol=0.08)
    scales = np.array([similarity(truth, s)[0, :2] for s in starts])
    magnitude = np.hypot(scales[:, 0], scales[:, 1])
    assert_allclose(magnitude.std(), 0.1 * 0.5 / 3, rtol=0.08)


def test_interocular_distance_uses_the_outer_corners():
    groups = {"eye_left": [0, 1, 2, 3], "eye_right": [4, 5, 6, 7]}
    points = np.zeros((8, 2))
    points[[0, 2]] = [[10, 50], [20, 50]]  # left eye corners: outer at x=10
    points[[1, 3]] = [[15, 48], [15, 52]]
    points[[4, 6]] = [[40, 50], [50, 50]]  # right eye corners: outer at x=50
    points[[5, 7]] = [[45, 48], [45, 52]]
    assert interocular(points, groups) == 40.0


def test_alternating_refinement_lowers_residual_and_error(small_model, rng):
    from synthesis.fitting import AAMFitter

    corpus, data, model = small_model
    shapes = data.frames.landmarks[:, model.point_index_]
    # Both on every pixel of the full level (the refinement's default), so residuals compare.
    plain_fitter = AAMFitter(stride=(1, 1, 1)).fit(model, shapes)
    refined_fitter = AAMFitter(refine=3).fit(model, shapes)
    assert refined_fitter.stride == (1, 1, 1)
    plain, refined, plain_cost, refined_cost = [], [], [], []
    for clip in corpus.clips("speech", "test")[:3]:
        for image, points in list(zip(corpus.frames(clip), corpus.landmarks(clip), strict=True))[::6]:
            truth = points[model.point_index_]
            start = perturbed_start(model.mean_shape_, truth, rng, 0.1)
            iod = interocular(points, corpus.groups)
            a, b = plain_fitter.align(image, start), refined_fitter.align(image, start)
            plain.append(normalised_error(a.shape, truth, iod))
            refined.append(normalised_error(b.shape, truth, iod))
            plain_cost.append(a.residual)
            refined_cost.append(b.residual)
    # Each refinement step is kept only if it lowers the residual, so it never rises...
    assert np.all(np.array(refined_cost) <= np.array(plain_cost) + 1e-6)
    # ... and on the default actor the shape it finds is closer to the truth on average.
    assert np.mean(refined) < np.mean(plain)


def test_the_full_level_uses_every_other_pixel_unless_refining(small_model, small_fitter):
    from synthesis.fitting import AAMFitter

    model = small_model[2]
    every = model.reference_.n_pixels
    assert small_fitter.stride == (1, 1, 2)
    assert small_fitter.levels_[-1].frame.n_pixels == (every + 1) // 2
    assert small_fitter.levels_[-1].descent.shape == (small_fitter.levels_[-1].shapes.n_params, 3 * ((every + 1) // 2))
    assert AAMFitter(refine=1).stride == (1, 1, 1)
    with pytest.raises(ValueError, match="one entry per level"):
        AAMFitter(stride=(1, 2))
