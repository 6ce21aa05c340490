"""The recording sessions of the paper's corpus: a head-rotation clip, a blink clip, and spoken
sentences in each emotion. Each is a script of per-frame controls, with speech for sentences."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from synthesis import EMOTIONS
from synthesis.actor.articulation import viseme_curves
from synthesis.actor.expression import articulation_gain, motion_style
from synthesis.actor.motion import blink_curve, blink_shape, head_motion
from synthesis.actor.speech import actor_speech

LEAD_IN = 0.2  # seconds of closed-mouth silence before speech starts


@dataclass
class ClipScript:
    """Per-frame controls of one clip, and its speech.

    Attributes
    ----------
    visemes : ndarray of shape (n_frames, 5)
    emotion : ndarray of shape (n_frames, 6)
    blink : ndarray of shape (n_frames,)
    pose : ndarray of shape (n_frames, 5)
        yaw, pitch, roll (degrees), dx, dy (pixels).
    audio : ndarray of shape (n_samples,), int16, or None
        Exactly ``n_frames / fps`` seconds long.
    phones : list of (name, start, end, word)
        Times in seconds from the start of the clip; covers the audio without gaps.
    """

    kind: str
    emotion_name: str
    text: str
    fps: float
    visemes: np.ndarray
    emotion: np.ndarray
    blink: np.ndarray
    pose: np.ndarray
    audio: np.ndarray | None = None
    sample_rate: int = 22050
    phones: list | None = None

    @property
    def n_frames(self) -> int:
        return len(self.blink)


def _still(n_frames: int, emotion: str = "neutral") -> dict:
    intensity = np.zeros((n_frames, len(EMOTIONS)))
    intensity[:, EMOTIONS.index(emotion)] = 1.0
    return {
        "visemes": np.zeros((n_frames, 5)),
        "emotion": intensity,
        "blink": np.zeros(n_frames),
        "pose": np.zeros((n_frames, 5)),
    }


def rotation_script(fps: float, size: int, duration: float = 8.0) -> ClipScript:
    """Neutral face, no speech, eyes open: yaw, pitch and roll swept at incommensurate rates so the
    clip covers the pose space rather than a line through it."""
    n = int(round(duration * fps))
    t = np.arange(n) / fps
    parts = _still(n)
    parts["pose"][:, 0] = 24 * np.sin(2 * np.pi * t / 4.0)
    parts["pose"][:, 1] = 14 * np.sin(2 * np.pi * t / 2.9 + 0.7)
    parts["pose"][:, 2] = 6 * np.sin(2 * np.pi * t / 5.3 + 1.9)
    parts["pose"][:, 3] = 0.12 * parts["pose"][:, 0] * size / 256
    return ClipScript("rotation", "neutral", "", fps, **parts)


def blink_script(fps: float, duration: float = 6.0) -> ClipScript:
    """Neutral face, fixed pose, no speech: full blinks and partial closures of several depths,
    so that a blink mode can be fitted to a range of closures."""
    n = int(round(duration * fps))
    times = np.arange(n) / fps
    parts = _still(n)
    peaks = [1.0, 0.5, 1.0, 0.75, 1.0, 0.3, 1.0, 0.9]
    onsets = np.linspace(0.3, duration - 0.6, len(peaks))
    curve = np.zeros(n)
    for onset, peak in zip(onsets, peaks, strict=True):
        curve = np.maximum(curve, blink_shape(times, onset, peak))
    parts["blink"] = curve
    return ClipScript("blink", "neutral", "", fps, **parts)


def speech_script(
    text: str,
    weights: np.ndarray,
    fps: float,
    size: int,
    rng: np.random.Generator,
    speech_engine: str = "festival",
) -> ClipScript:
    """A spoken sentence in the expression ``weights`` (ndarray of shape (6,)).

    The phone timings of the synthesizer's speech (festival's, or espeak-ng's with
    ``speech_engine="espeak"``) drive the articulation, so lips and audio agree; the audio is
    padded with silence to a whole number of frames.
    """
    weights = np.asarray(weights, float)
    speech = actor_speech(text, weights, speech_engine)
    rate = speech.sample_rate
    lead = int(round(LEAD_IN * rate))
    body = np.concatenate([np.zeros(lead, np.int16), speech.audio])
    n_frames = int(np.ceil(len(body) / rate * fps))
    total = int(round(n_frames / fps * rate))
    audio = np.concatenate([body, np.zeros(max(total - len(body), 0), np.int16)])[:total]
    phones = [("_", 0.0, lead / rate, -1)]
    phones += [(p.name, (p.start + lead) / rate, (p.end + lead) / rate, p.word_index) for p in speech.phones]
    if phones[-1][2] < total / rate:
        phones.append(("_", phones[-1][2], total / rate, phones[-1][3]))
    phones = _merge_pauses(phones)
    visemes = viseme_curves([(n, s, e) for n, s, e, _ in phones], n_frames, fps, articulation_gain(weights))
    style = motion_style(weights)
    stress = [s for n, s, _, _ in phones if n.startswith("'")]
    times = (np.arange(n_frames) + 0.5) / fps
    speaking = np.zeros(n_frames)
    for name, start, end, _ in phones:
        if name != "_" and not name.startswith("_"):
            speaking[(times >= start) & (times < end)] = 1
    pose = head_motion(n_frames, fps, style, stress, rng, speaking)
    pose[:, 3:] *= size / 256
    emotion = np.tile(weights, (n_frames, 1))
    blink = blink_curve(n_frames, fps, style.blink_rate, rng)
    name = EMOTIONS[int(np.argmax(weights))] if weights.any() else "neutral"
    return ClipScript("speech", name, text, fps, visemes, emotion, blink, pose, audio, rate, phones)


def _merge_pauses(phones):
    merged = []
    for phone in phones:
        is_pause = phone[0].startswith("_")
        if merged and is_pause and merged[-1][0].startswith("_"):
            last = merged.pop()
            phone = ("_", last[1], phone[2], last[3])
        elif is_pause:
            phone = ("_", *phone[1:])
        if phone[2] > phone[1]:
            merged.append(phone)
    return merged
