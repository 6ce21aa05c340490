import numpy as np
import pytest

from synthesis.actor.expression import MOTION_STYLES, emotion_vector, motion_style, prosody_for
from synthesis.actor.motion import blink_curve, blink_shape, head_motion, smooth_noise


def test_smooth_noise_has_unit_sd_and_the_requested_correlation_time(rng):
    x = smooth_noise(200_000, 25, 1.0, rng)
    assert np.std(x) == pytest.approx(1.0, rel=0.05)
    # Gaussian filter of sigma s: autocorrelation at lag L is exp(-L^2 / (4 s^2)); s = 12.5 frames.
    lag = 12
    r = np.corrcoef(x[:-lag], x[lag:])[0, 1]
    assert r == pytest.approx(np.exp(-(lag**2) / (4 * 12.5**2)), abs=0.03)


def test_blink_closes_fully_and_opens_slower_than_it_closes():
    t = np.arange(0, 0.4, 0.001)
    b = blink_shape(t, 0.05)
    assert b.max() == pytest.approx(1.0)
    closing = np.argmax(b > 0.95) - np.argmax(b > 0.05)
    opening = (len(b) - np.argmax(b[::-1] > 0.05)) - (len(b) - np.argmax(b[::-1] > 0.95))
    assert opening > 1.5 * closing


def test_blink_rate_is_respected(rng):
    fps, seconds = 25, 2000
    curve = blink_curve(fps * seconds, fps, 0.3, rng)
    onsets = np.sum((curve[1:] > 0.5) & (curve[:-1] <= 0.5))
    # A refractory gap of 0.9 s lowers the rate to 1 / (0.9 + 1/0.3) = 0.236 per second.
    assert onsets / seconds == pytest.approx(1 / (0.9 + 1 / 0.3), rel=0.1)


def test_angry_head_moves_more_and_faster_than_sad(rng):
    fps, n = 25, 25 * 60

    def energy(name):
        pose = head_motion(n, fps, MOTION_STYLES[name], [], rng)
        return np.mean(np.diff(pose[:, :3], axis=0) ** 2)

    assert energy("angry") > 20 * energy("sad")


def test_emotion_vector_rejects_unknown_names_and_negative_weights():
    assert emotion_vector({"happy": 0.5, "sad": 0.5}).tolist() == [0, 0, 0, 0, 0.5, 0.5]
    with pytest.raises(ValueError, match="unknown emotion 'joyful'"):
        emotion_vector({"joyful": 1})
    with pytest.raises(ValueError, match="sad=-1"):
        emotion_vector({"sad": -1})


def test_interpolated_style_and_prosody_lie_between_the_emotions():
    happy, sad = emotion_vector({"happy": 1}), emotion_vector({"sad": 1})
    mix = emotion_vector({"happy": 0.5, "sad": 0.5})
    for attr in ("rate", "pitch", "range", "volume"):
        lo, hi = sorted([getattr(prosody_for(happy), attr), getattr(prosody_for(sad), attr)])
        assert lo <= getattr(prosody_for(mix), attr) <= hi
    assert motion_style(sad).sd[0] < motion_style(mix).sd[0] < motion_style(happy).sd[0]


def test_extrapolation_goes_beyond_the_emotion():
    angry, angrier = emotion_vector({"angry": 1}), emotion_vector({"angry": 1.5})
    assert prosody_for(angrier).volume > prosody_for(angry).volume
    assert motion_style(angrier).sd[0] > motion_style(angry).sd[0]
