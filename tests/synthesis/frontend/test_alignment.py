"""Aligning espeak-ng's speech of a transcript to a recording: DTW, features, phone timings."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from numpy.testing import assert_allclose

from synthesis.frontend.alignment import align_phones, dtw_path, mfcc
from synthesis.frontend.analysis import merge_pauses
from synthesis.frontend.espeak import Prosody, speak
from synthesis.frontend.labels import TimedPhone


def _brute_force_cost(cost):
    """Minimum path cost by plain recursion over the same step pattern (an independent solver)."""
    n, m = cost.shape
    best = {}

    def solve(i, j):
        if (i, j) == (0, 0):
            return cost[0, 0]
        if i < 0 or j < 0:
            return np.inf
        if (i, j) not in best:
            options = [solve(i - 1, j - 1) + cost[i, j]]
            if j >= 2:
                options.append(solve(i - 1, j - 2) + cost[i, j - 1] + cost[i, j])
            if i >= 2:
                options.append(solve(i - 2, j - 1) + cost[i - 1, j] + cost[i, j])
            best[i, j] = min(options)
        return best[i, j]

    return solve(n - 1, m - 1)


@pytest.mark.parametrize("shape", [(6, 6), (5, 8), (9, 6), (7, 12)])
def test_dtw_path_is_the_minimum_cost_path(rng, shape):
    cost = rng.random(shape)
    path = dtw_path(cost)
    assert tuple(path[0]) == (0, 0) and tuple(path[-1]) == (shape[0] - 1, shape[1] - 1)
    steps = np.diff(path, axis=0)
    assert set(map(tuple, steps)) <= {(1, 1), (0, 1), (1, 0)}  # the cells a (1,2) or (2,1) step passes
    # No horizontal or vertical run longer than one cell: slopes stay within 1/2 and 2.
    for a, b in itertools.pairwise(map(tuple, steps)):
        assert not (a == b and a != (1, 1))
    assert_allclose(cost[path[:, 0], path[:, 1]].sum(), _brute_force_cost(cost), rtol=1e-12)


def test_dtw_refuses_shapes_no_path_can_join():
    with pytest.raises(ValueError, match="slopes between 1/2 and 2"):
        dtw_path(np.ones((3, 10)))


def test_mfcc_frames_and_the_energy_coefficient(rng):
    from scipy.signal import resample_poly

    rate = 16000
    noise = rng.standard_normal(rate) * 1000  # energy in every band, far above the log floor
    features = mfcc(noise, rate)
    assert features.shape == (100, 13)  # 10 ms frames over one second
    louder = mfcc(3 * noise, rate)
    # Scaling the signal by k adds log(k^2) to every log filter energy: with the orthonormal DCT
    # only c0 changes, by log(9) * sqrt(n_mels).
    assert_allclose(louder[:, 0] - features[:, 0], np.log(9) * np.sqrt(26), rtol=1e-9)
    assert_allclose(louder[:, 1:], features[:, 1:], atol=1e-9)
    # The same sound at another sample rate gives nearly the same features.
    resampled = mfcc(resample_poly(noise, 441, 320), 22050)
    assert np.abs(resampled[2:-2, 1:8] - features[2:-2, 1:8]).mean() < 0.1 * np.abs(features[:, 1:8]).mean()


def _phones(result):
    rate = result.sample_rate
    timed = [TimedPhone(p.name, p.start / rate, p.end / rate, p.word_index) for p in result.phones]
    return [(p.name, p.start, p.end) for p in merge_pauses(timed)]


@pytest.mark.parametrize(
    "voice, prosody",
    [("en-us+f3", Prosody(rate=130, pitch=70)), ("en-us+m3", Prosody(rate=210, pitch=30))],
)
def test_phone_boundaries_of_another_voice_are_found(rng, voice, prosody):
    # The "recording": another voice at another rate, with noise (20 dB SNR) and silences around.
    text = "Please call Stella and ask her to bring these things with her from the store."
    reference = speak(text)
    recording = speak(text, voice=voice, prosody=prosody)
    rate = recording.sample_rate
    audio = recording.audio.astype(float)
    audio += rng.normal(0, audio.std() / 10, len(audio))
    lead, tail = 0.4, 0.3
    audio = np.concatenate([np.zeros(int(lead * rate)), audio, np.zeros(int(tail * rate))])
    truth = [(n, s + lead, e + lead) for n, s, e in _phones(recording) if n != "_"]
    aligned = align_phones(reference.audio, reference.sample_rate, _phones(reference), audio, rate)
    assert aligned[0].start == 0 and abs(aligned[-1].end - len(audio) / rate) < 1e-9
    assert all(a.end == b.start for a, b in itertools.pairwise(aligned))  # contiguous
    spoken = [p for p in aligned if p.name != "_"]
    assert [p.name for p in spoken] == [p[0] for p in truth]
    error = np.abs(np.array([p.start for p in spoken]) - np.array([p[1] for p in truth]))
    assert error.mean() < 0.025, error.mean()  # seconds; a video frame at 25 fps is 0.04
    assert np.percentile(error, 90) < 0.06
