"""Text front-end: normalisation, speech audio and timed phones (festival's HMM voice for the default
actor, espeak-ng otherwise), full contexts."""

from synthesis.frontend.analysis import Utterance, analyse
from synthesis.frontend.espeak import Phone, Prosody, SpeechResult, speak
from synthesis.frontend.labels import Context, TimedPhone, contexts
from synthesis.frontend.normalise import normalise

__all__ = [
    "Context",
    "Phone",
    "Prosody",
    "SpeechResult",
    "TimedPhone",
    "Utterance",
    "analyse",
    "contexts",
    "normalise",
    "speak",
]
