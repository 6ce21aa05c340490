"""The actor's voice: a sentence spoken in an expression, with its phone timings.

English is spoken by festival's HMM voice (``synthesis.frontend.festival``) with the emotion's rate,
F0 level and range and spectral tilt applied to the voice's model (``synthesis.frontend.htsvoice``)
and its energy as a gain. ``engine="espeak"`` keeps espeak-ng's formant voice with its per-emotion
settings (other languages, machines without festival, and the corpora recorded before festival).
"""

from __future__ import annotations

import numpy as np

from synthesis.actor.expression import delivery_for, prosody_for
from synthesis.frontend import espeak, festival
from synthesis.frontend.espeak import SpeechResult

ENGINES = ("festival", "espeak")


def actor_speech(text: str, weights: np.ndarray, engine: str = "festival") -> SpeechResult:
    """Speech of ``text`` in the expression ``weights`` (ndarray of shape (6,)).

    Raises ``UsageError`` when festival is asked for and is not installed (with the command that
    installs it) or when the text has nothing to pronounce.
    """
    weights = np.asarray(weights, float)
    if engine == "espeak":
        return espeak.speak(text, prosody=prosody_for(weights))
    if engine != "festival":
        raise ValueError(f"engine={engine!r} must be one of {', '.join(ENGINES)}")
    delivery = delivery_for(weights)
    speech = festival.speak(text, speed=delivery.speed, style=delivery.voice)
    # Louder, but never clipped: the gain stops where the loudest sample reaches 0.95 of full scale.
    peak = max(int(np.abs(speech.audio.astype(np.int32)).max()), 1)
    gain = min(10 ** (delivery.energy / 20), 0.95 * 32767 / peak)
    audio = np.clip(np.round(speech.audio * gain), -32768, 32767).astype(np.int16)
    return SpeechResult(audio, speech.sample_rate, speech.phones)


def actor_timing(text: str, weights: np.ndarray) -> SpeechResult:
    """The phones ``actor_speech(text, weights)`` gives, with silence for its audio (festival's
    timing voice: the delivery's rate changes the timing, its pitch, tilt and energy do not)."""
    return festival.timing(text, speed=delivery_for(np.asarray(weights, float)).speed)


def actor_phones(text: str) -> SpeechResult:
    """The phones ``actor_speech`` gives ``text`` in any expression, untimed (festival's front end
    alone), for speech that the voice's own duration model times."""
    return festival.phones(text)
