"""Questions for the decision trees: phonetic and visemic classes of the quinphone, stress and
positions. Each question is a name and a predicate on a ``Context``."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cache

import numpy as np

from synthesis.frontend.labels import OUTSIDE, PAUSE, Context
from synthesis.frontend.phones import DIPHTHONGS, phone_class

# Phonetic classes over espeak-ng's English phone names (stress and variant digits removed).
PHONETIC = {
    "vowel": {
        "a",
        "A:",
        "A",
        "aa",
        "A@",
        "0",
        "O:",
        "O",
        "O@",
        "E",
        "e",
        "V",
        "3:",
        "3",
        "@",
        "I",
        "i",
        "i:",
        "I#",
        "u:",
        "u",
        "U",
        "U@",
    }
    | set(DIPHTHONGS),
    "diphthong": set(DIPHTHONGS),
    "plosive": {"p", "b", "t", "d", "k", "g", "t#", "?"},
    "nasal": {"m", "n", "N"},
    "fricative": {"f", "v", "T", "D", "s", "z", "S", "Z", "h", "x"},
    "affricate": {"tS", "dZ"},
    "approximant": {"r", "r-", "w", "W", "j", "l", "L", "@L"},
    "voiced": {"b", "d", "g", "v", "D", "z", "Z", "dZ", "m", "n", "N", "l", "r", "w", "j"},
    "bilabial": {"p", "b", "m"},
    "labiodental": {"f", "v"},
    "dental": {"T", "D"},
    "alveolar": {"t", "d", "n", "s", "z", "l", "t#", "r"},
    "postalveolar": {"S", "Z", "tS", "dZ"},
    "velar": {"k", "g", "N", "x"},
    "glottal": {"h", "?"},
    "front_vowel": {"i:", "i", "I", "e", "E", "a", "eI"},
    "back_vowel": {"u:", "u", "U", "O:", "O", "0", "A:", "oU"},
    "close_vowel": {"i:", "i", "I", "u:", "u", "U"},
    "open_vowel": {"a", "A:", "A", "aa", "0", "aI", "aU"},
    "rounded": {"u:", "u", "U", "O:", "O", "0", "oU", "OI", "w", "W", "S", "Z", "tS", "dZ", "r"},
    "pause": {PAUSE},
}
POSITIONS = ("ll", "left", "phone", "right", "rr")


@dataclass(frozen=True)
class Question:
    name: str
    ask: Callable[[Context], bool]


@cache
def _viseme(name: str) -> frozenset[str]:
    # Cached: every viseme question of every context asks it again of the same few phone names.
    if name in (PAUSE, OUTSIDE):
        return frozenset({"pause"})
    return frozenset(phone_class(name))


@cache
def question_set(inventory: tuple[str, ...]) -> tuple[Question, ...]:
    """All questions for a phone inventory: identity and class questions at every quinphone
    position, viseme classes of the three central phones, stress and positions."""
    questions: list[Question] = []
    for position in POSITIONS:
        for phone in inventory:
            questions.append(Question(f"{position}=={phone}", lambda c, p=position, q=phone: getattr(c, p) == q))
        for cls, members in PHONETIC.items():
            questions.append(
                Question(f"{position}-is-{cls}", lambda c, p=position, m=frozenset(members): getattr(c, p) in m)
            )
        questions.append(Question(f"{position}-is-outside", lambda c, p=position: getattr(c, p) == OUTSIDE))
    visemes = sorted({v for phone in inventory for v in _viseme(phone)})
    for position in ("left", "phone", "right"):
        for viseme in visemes:
            questions.append(
                Question(f"{position}-viseme-{viseme}", lambda c, p=position, v=viseme: v in _viseme(getattr(c, p)))
            )
    questions += [
        Question("stressed", lambda c: c.stress == 1),
        Question("secondary-stress", lambda c: c.stress == 2),
        Question("word-initial", lambda c: c.phone_in_word == 1),
        Question("word-final", lambda c: c.phone_in_word == c.phones_in_word and c.phones_in_word > 0),
        Question("monosyllable", lambda c: c.syllables_in_word == 1),
        Question("first-syllable", lambda c: c.syllable_in_word == 1),
        Question("last-syllable", lambda c: c.syllable_in_word == c.syllables_in_word and c.syllables_in_word > 0),
        Question("phrase-initial-word", lambda c: c.word_in_phrase == 1),
        Question("phrase-final-word", lambda c: c.word_in_phrase == c.words_in_phrase and c.words_in_phrase > 0),
        Question("first-phrase", lambda c: c.phrase_in_sentence == 1),
        Question(
            "last-phrase",
            lambda c: c.phrase_in_sentence == c.phrases_in_sentence and c.phrase_in_sentence > 0,
        ),
        Question("short-phrase", lambda c: 0 < c.words_in_phrase <= 3),
        Question("long-word", lambda c: c.phones_in_word >= 6),
    ]
    return tuple(questions)


def answer_matrix(
    contexts: list[Context], questions: tuple[Question, ...], columns: np.ndarray | None = None
) -> np.ndarray:
    """Answers of shape (n_contexts, n_questions), bool.

    ``columns`` (int indices) limits the work to the questions some tree asks: at synthesis time
    that is under half of them, and the other columns are left False.
    """
    if columns is None:
        columns = np.arange(len(questions))
    asked = [questions[j] for j in columns]
    answers = np.zeros((len(contexts), len(questions)), bool)
    answers[:, columns] = np.array([[q.ask(c) for q in asked] for c in contexts], dtype=bool).reshape(
        len(contexts), len(asked)
    )
    return answers
