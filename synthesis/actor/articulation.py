"""Articulation from timed phones: viseme targets with coarticulation.

Each phone has a target for five articulatory controls and a dominance for each (Cohen and
Massaro's dominance model): a control's curve is the dominance-weighted mean of the phones'
targets, with dominance falling off away from each phone's centre. Bilabials
dominate lip closure, /f v/ the lower lip, /w u/ rounding, while /h/ and the velars barely
constrain the mouth and take their shape from their neighbours.

Diphthongs have two targets, one in each half of the phone.
"""

from __future__ import annotations

import numpy as np

from synthesis.frontend.phones import phone_class

CONTROLS = ("jaw", "round", "spread", "closure", "labiodental")

# name: (jaw, round, spread, closure, labiodental), dominance (a scalar, or one per control)
_V = {
    "pause": ((0.02, 0.0, 0.0, 0.6, 0.0), 0.6),
    "bilabial": ((0.12, 0.0, 0.0, 1.0, 0.0), (1.5, 1, 1, 4.0, 1)),
    "labiodental": ((0.14, 0.0, 0.0, 0.0, 1.0), (1.5, 1, 1, 2, 4.0)),
    "dental": ((0.24, 0.0, 0.15, 0.0, 0.0), 1.6),
    "alveolar": ((0.2, 0.0, 0.15, 0.0, 0.0), 1.0),
    "sibilant": ((0.1, 0.0, 0.3, 0.0, 0.0), (3.0, 1, 1.5, 1, 1)),
    "postalveolar": ((0.16, 0.65, 0.0, 0.0, 0.0), (2.0, 4.0, 1, 1, 1)),
    "r": ((0.2, 0.5, 0.0, 0.0, 0.0), (1, 2.5, 1, 1, 1)),
    "w": ((0.1, 1.0, 0.0, 0.0, 0.0), (1.5, 8.0, 2, 1, 1)),
    "j": ((0.14, 0.0, 0.45, 0.0, 0.0), 1.5),
    "l": ((0.3, 0.0, 0.1, 0.0, 0.0), 0.9),
    "velar": ((0.3, 0.0, 0.05, 0.0, 0.0), 0.35),
    "h": ((0.35, 0.0, 0.0, 0.0, 0.0), 0.15),
    "open": ((0.85, 0.0, 0.1, 0.0, 0.0), 1.2),
    "open_back": ((0.75, 0.3, 0.0, 0.0, 0.0), 1.2),
    "mid": ((0.5, 0.0, 0.2, 0.0, 0.0), 1.0),
    "schwa": ((0.35, 0.0, 0.05, 0.0, 0.0), 0.5),
    "front_close": ((0.18, 0.0, 0.7, 0.0, 0.0), 1.3),
    "back_close": ((0.22, 0.95, 0.0, 0.0, 0.0), (1.3, 3.0, 1, 1, 1)),
    "near_close_back": ((0.3, 0.6, 0.0, 0.0, 0.0), 1.0),
    "rhotic": ((0.35, 0.45, 0.0, 0.0, 0.0), 1.0),
    "round_mid": ((0.5, 0.6, 0.0, 0.0, 0.0), 1.1),
}


def viseme_curves(phones: list[tuple[str, float, float]], n_frames: int, fps: float, gain: float = 1.0) -> np.ndarray:
    """Articulatory control curves for timed phones.

    Parameters
    ----------
    phones : list of (name, start, end)
        Phone names (espeak-ng mnemonics) with times in seconds.
    n_frames : int
    fps : float
    gain : float
        Scales the jaw, rounding and spreading excursions (hyper- or hypo-articulation).

    Returns
    -------
    ndarray of shape (n_frames, 5)
        jaw, round, spread, closure, labiodental, each in [0, 1] (jaw may exceed 1 with gain).
    """
    centres, targets, dominance, widths = [], [], [], []
    for name, start, end in phones:
        classes = phone_class(name)
        duration = max(end - start, 1e-3)
        for part, cls in enumerate(classes):
            target, dom = _V[cls]
            centre = start + duration * (part + 0.5) / len(classes)
            centres.append(centre)
            targets.append(target)
            dominance.append(np.broadcast_to(np.asarray(dom, float), (5,)))
            # Long phones hold their target longer; the decay never falls below 35 ms.
            widths.append(max(duration / len(classes) * 0.6, 0.035))
    if not centres:
        return np.zeros((n_frames, len(CONTROLS)))
    times = (np.arange(n_frames) + 0.5) / fps
    c, w = np.array(centres), np.array(widths)
    tgt, dom = np.array(targets), np.array(dominance)
    # D[f, p, k] = dom[p, k] * exp(-((t_f - c_p) / w_p)^2): a Gaussian falloff lets a dominant
    # closure win its own phone without holding the lips shut through the neighbouring vowels.
    decay = np.exp(-(((times[:, None] - c[None, :]) / w[None, :]) ** 2))
    weights = decay[:, :, None] * dom[None, :, :] + 1e-12
    curves = (weights * tgt[None, :, :]).sum(1) / weights.sum(1)
    curves[:, :3] *= gain
    curves[:, 3:] = np.clip(curves[:, 3:], 0, 1)
    return np.clip(curves, 0, None)
