"""The actor's voice in each emotion: how deliveries mix, and what a listener would measure in the
audio (loudness, F0 by WORLD's DIO, length), never clipped."""

import numpy as np
import pytest

from synthesis import EMOTIONS
from synthesis.actor.expression import DELIVERY, delivery_for
from synthesis.actor.speech import actor_speech
from synthesis.frontend import festival


def weights(**named):
    vector = np.zeros(len(EMOTIONS))
    for name, value in named.items():
        vector[EMOTIONS.index(name)] = value
    return vector


def test_neutral_is_the_voice_as_it_comes():
    delivery = delivery_for(weights(neutral=1))
    assert delivery.speed == 1 and delivery.energy == 0 and delivery.voice.rounded() == DELIVERY["neutral"].voice


def test_mixtures_lie_between_and_intensities_beyond():
    happy, sad = delivery_for(weights(happy=1)), delivery_for(weights(sad=1))
    mixed = delivery_for(weights(happy=0.5, sad=0.5))
    for field in ("f0_shift", "f0_range", "tilt"):
        low, high = sorted([getattr(happy.voice, field), getattr(sad.voice, field)])
        assert low <= getattr(mixed.voice, field) <= high
    assert sad.speed < mixed.speed < happy.speed
    assert mixed.speed == pytest.approx(np.sqrt(happy.speed * sad.speed))  # rates mix by their logarithm
    angry, stronger = delivery_for(weights(angry=1)), delivery_for(weights(angry=1.5))
    assert stronger.voice.f0_range > angry.voice.f0_range > 1
    assert stronger.speed > angry.speed > 1 and stronger.energy > angry.energy > 0


def semitones(speech):
    import pyworld

    x = speech.audio.astype(np.float64)
    f0, times = pyworld.dio(x, speech.sample_rate, f0_floor=70, f0_ceil=500)
    f0 = pyworld.stonemask(x, f0, times, speech.sample_rate)
    return 12 * np.log2(f0[f0 > 0])


@pytest.mark.skipif(not festival.available(), reason=festival.INSTALL_HINT)
def test_angry_is_louder_higher_faster_and_wider_than_sad_and_never_clipped():
    text = "The yellow kite flew higher than the church tower."
    angry, sad = actor_speech(text, weights(angry=1.5)), actor_speech(text, weights(sad=1))

    def rms(speech):
        return np.sqrt(np.mean(speech.audio.astype(float) ** 2))

    assert rms(angry) > 2 * rms(sad)
    assert np.median(semitones(angry)) > np.median(semitones(sad)) + 3
    assert np.percentile(semitones(angry), 90) - np.percentile(semitones(angry), 10) > 2 * (
        np.percentile(semitones(sad), 90) - np.percentile(semitones(sad), 10)
    )
    assert angry.duration < sad.duration
    assert np.abs(angry.audio.astype(int)).max() < 32767


def test_espeak_remains_available_and_unknown_engines_are_refused():
    speech = actor_speech("Hello there.", weights(neutral=1), engine="espeak")
    assert speech.sample_rate == 22050 and any(p.name != "_" for p in speech.phones)
    with pytest.raises(ValueError, match="engine='mbrola'"):
        actor_speech("Hello there.", weights(neutral=1), engine="mbrola")
