"""Text front-end: speech audio and timed phones from espeak-ng."""

from synthesis.frontend.espeak import Phone, Prosody, SpeechResult, speak

__all__ = ["Phone", "Prosody", "SpeechResult", "speak"]
