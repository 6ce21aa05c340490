"""What each emotion does: facial actions, articulation strength, head-motion style and prosody.

Values are the actor's direction, chosen from the facial-action literature (brows, lids, mouth
corners, lip press) and tuned by looking at the rendered frames. Amplitudes are in face units
(1/45 of the inter-ocular distance, about one photograph pixel).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from synthesis import EMOTIONS
from synthesis.frontend.espeak import Prosody
from synthesis.frontend.htsvoice import HtsStyle

ACTIONS = (
    "brow_inner_raise",
    "brow_outer_raise",
    "brow_lower",
    "brow_together",
    "upper_lid_raise",
    "lower_lid_raise",
    "corner_up",
    "corner_out",
    "lip_press",
    "upper_lip_raise",
    "lower_lip_push",
    "jaw",
    "nostril_flare",
    "cheek_raise",
)

FACIAL_ACTIONS: dict[str, dict[str, float]] = {
    "neutral": {},
    "tender": {
        "corner_up": 2.2,
        "corner_out": 1.0,
        "upper_lid_raise": -1.1,
        "brow_inner_raise": 1.2,
        "cheek_raise": 0.8,
    },
    "angry": {
        "brow_lower": 4.2,
        "brow_inner_raise": -1.8,
        "brow_together": 3.0,
        "upper_lid_raise": 0.5,
        "lower_lid_raise": 1.6,
        "lip_press": 2.2,
        "corner_out": -1.5,
        "corner_up": -0.8,
        "nostril_flare": 1.3,
    },
    "afraid": {
        "brow_inner_raise": 5.0,
        "brow_outer_raise": 2.8,
        "brow_together": 1.8,
        "upper_lid_raise": 2.2,
        "lower_lid_raise": -0.5,
        "corner_out": 3.5,
        "corner_up": -1.6,
        "jaw": 0.18,
    },
    "happy": {
        "corner_up": 4.6,
        "corner_out": 3.0,
        "upper_lip_raise": 1.0,
        "lower_lid_raise": 1.7,
        "brow_outer_raise": 0.8,
        "cheek_raise": 2.2,
        "jaw": 0.1,
    },
    "sad": {
        "brow_inner_raise": 3.6,
        "brow_outer_raise": -1.6,
        "brow_together": 1.3,
        "upper_lid_raise": -1.8,
        "corner_up": -3.6,
        "corner_out": -1.0,
        "lower_lip_push": 1.3,
    },
}

# (emotion, action) amplitudes: what mixed_actions weighs, built once (it runs for every frame)
_ACTION_TABLE = np.array([[FACIAL_ACTIONS[e].get(a, 0.0) for a in ACTIONS] for e in EMOTIONS])

# How strongly each emotion articulates (hyper- or hypo-articulation scales the mouth movements).
ARTICULATION_GAIN = {"neutral": 1.0, "tender": 0.85, "angry": 1.2, "afraid": 0.95, "happy": 1.1, "sad": 0.72}


@dataclass(frozen=True)
class MotionStyle:
    """Head-motion style: slow sway plus speech-locked nods.

    sd: (yaw, pitch, roll) standard deviations in degrees; tau: correlation time in seconds
    (small is fast and jittery); nod: peak nod at stressed syllables in degrees; bias: mean
    (yaw, pitch, roll); blink_rate: blinks per second.
    """

    sd: tuple[float, float, float]
    tau: float
    nod: float
    bias: tuple[float, float, float]
    blink_rate: float


MOTION_STYLES = {
    "neutral": MotionStyle((2.8, 1.8, 1.3), 1.2, 1.6, (0.0, 0.0, 0.0), 0.30),
    "tender": MotionStyle((2.5, 1.6, 2.5), 1.8, 1.0, (0.0, 1.5, 5.0), 0.25),
    "angry": MotionStyle((7.0, 4.5, 3.0), 0.35, 4.5, (0.0, 3.0, 0.0), 0.20),
    "afraid": MotionStyle((3.5, 2.5, 1.5), 0.25, 1.5, (0.0, -3.0, 0.0), 0.55),
    "happy": MotionStyle((5.0, 3.0, 3.0), 0.7, 3.0, (0.0, -1.5, -2.0), 0.30),
    "sad": MotionStyle((1.2, 0.9, 0.8), 2.6, 0.5, (0.0, 6.0, -1.5), 0.18),
}

PROSODY = {
    "neutral": Prosody(rate=165, pitch=50, range=50, volume=100),
    "tender": Prosody(rate=140, pitch=48, range=38, volume=75),
    "angry": Prosody(rate=185, pitch=40, range=85, volume=150),
    "afraid": Prosody(rate=205, pitch=72, range=65, volume=95),
    "happy": Prosody(rate=180, pitch=64, range=88, volume=115),
    "sad": Prosody(rate=125, pitch=36, range=18, volume=70),
}


@dataclass(frozen=True)
class Delivery:
    """How the actor speaks in an emotion with festival's HMM voice.

    speed: a factor on the voice's own speaking rate; voice: F0 level (semitones) and range
    (factor) and spectral tilt, applied to the voice's model (``HtsStyle``); energy: gain in dB.
    """

    speed: float
    voice: HtsStyle
    energy: float


# Directions from the vocal-emotion literature (Banse and Scherer 1996; Scherer 2003): anger and
# joy raise F0 level, range and energy and speed up, anger with a tense, bright voice; fear raises
# F0 and speeds up; sadness lowers and flattens F0, slows and softens; tenderness is slow and soft.
DELIVERY = {
    "neutral": Delivery(1.0, HtsStyle(), 0.0),
    "tender": Delivery(0.87, HtsStyle(f0_shift=-0.5, f0_range=0.75, tilt=0.12), -4.0),
    "angry": Delivery(1.1, HtsStyle(f0_shift=1.5, f0_range=1.7, tilt=-0.15), 5.0),
    "afraid": Delivery(1.18, HtsStyle(f0_shift=4.0, f0_range=1.25, tilt=0.0), -1.0),
    "happy": Delivery(1.07, HtsStyle(f0_shift=3.0, f0_range=1.6, tilt=-0.05), 2.0),
    "sad": Delivery(0.8, HtsStyle(f0_shift=-2.0, f0_range=0.45, tilt=0.15), -5.0),
}


def emotion_vector(weights: dict[str, float]) -> np.ndarray:
    """Weights by name as an ndarray of shape (6,) in ``EMOTIONS`` order.

    Raises ``ValueError`` naming an unknown emotion or a weight outside 0 to ``MAX_WEIGHT``.
    """
    vector = np.zeros(len(EMOTIONS))
    for name, value in weights.items():
        if name not in EMOTIONS:
            raise ValueError(f"unknown emotion {name!r}: choose from {', '.join(EMOTIONS)}")
        check_weight(name, value)
        vector[EMOTIONS.index(name)] = value
    return vector


# Weight 1 is the emotion as recorded; up to 2 extrapolates away from neutral by as much again.
# Beyond that the face leaves everything the model was trained on (and infinity or NaN has no
# face at all), so larger weights are refused rather than rendered.
MAX_WEIGHT = 2.0


def check_weight(name: str, value: float) -> None:
    """Refuse an expression weight that is not a finite number within 0 to ``MAX_WEIGHT``."""
    if not (isinstance(value, (int, float, np.floating, np.integer)) and 0 <= value <= MAX_WEIGHT):
        raise ValueError(f"weight {name}={value!r} must be a number from 0 to {MAX_WEIGHT:g}")


def mixed_actions(intensity: np.ndarray) -> np.ndarray:
    """Facial action amplitudes for emotion intensities.

    Parameters
    ----------
    intensity : ndarray of shape (..., 6)

    Returns
    -------
    ndarray of shape (..., n_actions)
    """
    return np.asarray(intensity) @ _ACTION_TABLE


def _normalised(weights: np.ndarray) -> np.ndarray:
    total = weights.sum()
    return weights / total if total > 0 else np.eye(len(EMOTIONS))[0]


def articulation_gain(weights: np.ndarray) -> float:
    gains = np.array([ARTICULATION_GAIN[e] for e in EMOTIONS])
    # Intensities above 1 extrapolate: the gain moves further from neutral's.
    return float(1 + weights @ (gains - 1))


def motion_style(weights: np.ndarray) -> MotionStyle:
    """Blend the styles of the emotions; sd, nod and bias scale with intensity beyond 1."""
    share = _normalised(weights)
    strength = min(float(weights.sum()), 2.0) if weights.sum() > 0 else 1.0
    styles = [MOTION_STYLES[e] for e in EMOTIONS]
    base = MOTION_STYLES["neutral"]

    def blend(attr):
        values = np.array([np.atleast_1d(getattr(s, attr)) for s in styles], float)
        mixed = share @ values
        neutral = np.atleast_1d(getattr(base, attr)).astype(float)
        return neutral + strength * (mixed - neutral)

    tau = float(np.exp(share @ np.log([s.tau for s in styles])))
    return MotionStyle(
        sd=tuple(np.maximum(blend("sd"), 0.1)),
        tau=tau,
        nod=float(max(blend("nod")[0], 0.0)),
        bias=tuple(blend("bias")),
        blink_rate=float(max(blend("blink_rate")[0], 0.05)),
    )


def prosody_for(weights: np.ndarray) -> Prosody:
    """espeak-ng prosody interpolated (and extrapolated) from the emotions' settings."""
    share = _normalised(weights)
    strength = float(weights.sum()) if weights.sum() > 0 else 1.0
    neutral = PROSODY["neutral"]
    values = {}
    limits = {"rate": (80, 450), "pitch": (0, 100), "range": (0, 100), "volume": (0, 200)}
    for field, (low, high) in limits.items():
        mixed = sum(share[i] * getattr(PROSODY[e], field) for i, e in enumerate(EMOTIONS))
        value = getattr(neutral, field) + strength * (mixed - getattr(neutral, field))
        values[field] = int(round(np.clip(value, low, high)))
    return Prosody(**values)


def delivery_for(weights: np.ndarray) -> Delivery:
    """The actor's delivery interpolated (and extrapolated) from the emotions' settings, as
    ``prosody_for`` does for espeak-ng; rate by its logarithm, so that halves and doubles mix evenly."""
    share = _normalised(weights)
    strength = float(weights.sum()) if weights.sum() > 0 else 1.0
    neutral = DELIVERY["neutral"]

    def blend(value, low, high):
        mixed = sum(share[i] * value(DELIVERY[e]) for i, e in enumerate(EMOTIONS))
        return float(np.clip(value(neutral) + strength * (mixed - value(neutral)), low, high))

    speed = float(np.exp(blend(lambda d: np.log(d.speed), np.log(0.5), np.log(2.0))))
    voice = HtsStyle(
        f0_shift=blend(lambda d: d.voice.f0_shift, -12, 12),
        f0_range=blend(lambda d: d.voice.f0_range, 0, 3),
        tilt=blend(lambda d: d.voice.tilt, -1, 1),
    )
    return Delivery(speed, voice, blend(lambda d: d.energy, -20, 20))
