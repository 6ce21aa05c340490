"""Full-context labels in the HTS style, from timed phones and their words.

Each phone gets its quinphone (LL^L-C+R=RR), lexical stress, its position in its syllable count
and word, the word's position in its phrase, and the phrase's position in the sentence. Phrases
are delimited by pauses. The label string is for people and files; the ``Context`` fields are what
the decision-tree questions read.
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass

from synthesis.frontend.phones import normalise_phone, phone_class

VOWEL_CLASSES = {
    "open",
    "open_back",
    "mid",
    "schwa",
    "front_close",
    "back_close",
    "near_close_back",
    "rhotic",
    "round_mid",
}
PAUSE = "pau"
OUTSIDE = "x"


@dataclass(frozen=True)
class TimedPhone:
    """A phone of an utterance: espeak-ng name (stress marks kept), times in seconds, word index."""

    name: str
    start: float
    end: float
    word: int


@dataclass(frozen=True)
class Context:
    phone: str
    ll: str
    left: str
    right: str
    rr: str
    stress: int  # 0 unstressed, 1 primary, 2 secondary
    is_vowel: bool
    phone_in_word: int  # 1-based
    phones_in_word: int
    syllable_in_word: int  # 1-based, by vowel nuclei
    syllables_in_word: int
    word_in_phrase: int
    words_in_phrase: int
    phrase_in_sentence: int
    phrases_in_sentence: int

    def label(self, start: float, end: float) -> str:
        """``start end LL^L-C+R=RR@...`` with times in 100 ns."""
        return (
            f"{round(start * 1e7)} {round(end * 1e7)} "
            f"{self.ll}^{self.left}-{self.phone}+{self.right}={self.rr}"
            f"@{self.phone_in_word}_{self.phones_in_word}/A:{self.stress}/B:{self.syllable_in_word}_"
            f"{self.syllables_in_word}/C:{self.word_in_phrase}_{self.words_in_phrase}/D:"
            f"{self.phrase_in_sentence}_{self.phrases_in_sentence}"
        )


def is_pause(name: str) -> bool:
    return name.startswith("_") or normalise_phone(name) == PAUSE


def stress_of(name: str) -> int:
    return 1 if name.startswith("'") else 2 if name.startswith(",") else 0


def is_vowel(name: str) -> bool:
    return not is_pause(name) and any(c in VOWEL_CLASSES for c in phone_class(name))


def contexts(phones: list[TimedPhone]) -> list[Context]:
    """The full context of every phone of one utterance (pauses included)."""
    base = [PAUSE if is_pause(p.name) else normalise_phone(p.name) for p in phones]
    # phrases: maximal runs of non-pause phones; words numbered within them
    phrase_of, phrases, current = [], 0, -1
    for p in phones:
        if is_pause(p.name):
            phrase_of.append(-1)
            current = -1
            continue
        if current == -1:
            phrases += 1
            current = phrases
        phrase_of.append(current)
    words_by_phrase: dict[int, list[int]] = {}
    for p, ph in zip(phones, phrase_of, strict=True):
        if ph > 0 and p.word not in words_by_phrase.setdefault(ph, []):
            words_by_phrase[ph].append(p.word)
    phones_by_word: dict[int, list[int]] = {}
    for i, p in enumerate(phones):
        if phrase_of[i] > 0:
            phones_by_word.setdefault(p.word, []).append(i)
    out = []
    for i, p in enumerate(phones):

        def at(k):
            return base[k] if 0 <= k < len(base) else OUTSIDE

        ph = phrase_of[i]
        if ph <= 0:
            out.append(
                Context(PAUSE, at(i - 2), at(i - 1), at(i + 1), at(i + 2), 0, False, 0, 0, 0, 0, 0, 0, 0, phrases)
            )
            continue
        word_phones = phones_by_word[p.word]
        vowels = [k for k in word_phones if is_vowel(phones[k].name)]
        syllable = sum(1 for k in vowels if k <= i) or 1
        words = words_by_phrase[ph]
        out.append(
            Context(
                base[i],
                at(i - 2),
                at(i - 1),
                at(i + 1),
                at(i + 2),
                stress_of(p.name),
                is_vowel(p.name),
                word_phones.index(i) + 1,
                len(word_phones),
                syllable,
                max(len(vowels), 1),
                words.index(p.word) + 1,
                len(words),
                ph,
                phrases,
            )
        )
    return out


def transfer_words(phones: list[tuple[str, float, float]], reference: list[TimedPhone]) -> list[TimedPhone]:
    """Word indices for timed phones that carry none (a corpus label file), from a reference phone
    sequence of the same text (espeak-ng's), matched by phone identity."""
    names = [normalise_phone(n) for n, _, _ in phones]
    ref_names = [normalise_phone(p.name) for p in reference]
    matcher = difflib.SequenceMatcher(a=names, b=ref_names, autojunk=False)
    word = [None] * len(phones)
    for a, b, size in matcher.get_matching_blocks():
        for k in range(size):
            word[a + k] = reference[b + k].word
    # unmatched phones take the word of the phone before them (or after, at the start)
    last = next((w for w in word if w is not None), 0)
    for i in range(len(word)):
        if word[i] is None:
            word[i] = last
        last = word[i]
    return [TimedPhone(n, s, e, w) for (n, s, e), w in zip(phones, word, strict=True)]
