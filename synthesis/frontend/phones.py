"""The phone inventory: espeak-ng's English phoneme mnemonics, each with its articulatory class
(the viseme class that the actor's articulation and the questions of the decision trees use).

The front end owns it because phones are its output; the default actor maps each class to its
articulation targets (``synthesis.actor.articulation``).
"""

from __future__ import annotations

# espeak-ng's English phoneme mnemonics (stress marks and variant digits removed)
PHONE_CLASS = {
    "_": "pause",
    "_:": "pause",
    "pau": "pause",
    "sil": "pause",
    ";": "pause",
    "p": "bilabial",
    "b": "bilabial",
    "m": "bilabial",
    "f": "labiodental",
    "v": "labiodental",
    "T": "dental",
    "D": "dental",
    "t": "alveolar",
    "d": "alveolar",
    "n": "alveolar",
    "t#": "alveolar",
    "?": "alveolar",
    "s": "sibilant",
    "z": "sibilant",
    "S": "postalveolar",
    "Z": "postalveolar",
    "tS": "postalveolar",
    "dZ": "postalveolar",
    "r": "r",
    "r-": "r",
    "w": "w",
    "W": "w",
    "j": "j",
    "l": "l",
    "L": "l",
    "k": "velar",
    "g": "velar",
    "N": "velar",
    "x": "velar",
    "h": "h",
    "a": "open",
    "A:": "open",
    "A": "open",
    "aa": "open",
    "A@": "open_back",
    "0": "open_back",
    "O:": "round_mid",
    "O": "round_mid",
    "O@": "round_mid",
    "E": "mid",
    "e": "mid",
    "V": "mid",
    "3:": "rhotic",
    "3": "rhotic",
    "@": "schwa",
    "@L": "l",
    "I": "front_close",
    "i": "front_close",
    "i:": "front_close",
    "I#": "schwa",
    "u:": "back_close",
    "u": "back_close",
    "U": "near_close_back",
    "U@": "near_close_back",
}
DIPHTHONGS = {
    "aI": ("open", "front_close"),
    "aU": ("open", "back_close"),
    "eI": ("mid", "front_close"),
    "OI": ("round_mid", "front_close"),
    "oU": ("round_mid", "back_close"),
    "e@": ("mid", "schwa"),
    "i@": ("front_close", "schwa"),
    "aI@": ("open", "schwa"),
    "aU@": ("open", "schwa"),
}


def normalise_phone(name: str) -> str:
    """Strip espeak-ng's stress marks and variant digits: ``"'oU"`` -> ``"oU"``, ``"@2"`` -> ``"@"``."""
    stripped = name.lstrip("',%=")
    if stripped in ("_:", "_"):
        return "pau"
    return stripped.rstrip("0123456789") or stripped


def phone_class(name: str) -> tuple[str, ...]:
    """The viseme class(es) of a phone: one, or two for a diphthong."""
    base = normalise_phone(name)
    if base in DIPHTHONGS:
        return DIPHTHONGS[base]
    if base in PHONE_CLASS:
        return (PHONE_CLASS[base],)
    first = base[:1]
    if first in "aAeEiIoOuUV03@":
        return ("mid",)
    return ("alveolar",)
