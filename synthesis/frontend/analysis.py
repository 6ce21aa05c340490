"""Text to an utterance: normalised sentences, speech and timed phones, full contexts."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from synthesis.frontend.espeak import Prosody, SpeechResult
from synthesis.frontend.espeak import speak as speak_espeak
from synthesis.frontend.labels import Context, TimedPhone, contexts
from synthesis.frontend.normalise import normalise

SENTENCE_GAP = 0.25  # seconds of silence between sentences of a long text


@dataclass
class Utterance:
    """Speech for a text.

    Attributes
    ----------
    audio : ndarray of shape (n_samples,), int16
    sample_rate : int
    phones : list of TimedPhone
        Contiguous from 0 to the end of the audio; times in seconds.
    contexts : list of Context
        One per phone.
    sentences : list of str
        The normalised sentences spoken.
    """

    audio: np.ndarray
    sample_rate: int
    phones: list[TimedPhone]
    contexts: list[Context]
    sentences: list[str]

    @property
    def duration(self) -> float:
        return len(self.audio) / self.sample_rate

    def labels(self) -> list[str]:
        """HTS-style full-context label lines."""
        return [c.label(p.start, p.end) for p, c in zip(self.phones, self.contexts, strict=True)]


def analyse(
    text: str,
    prosody: Prosody | None = None,
    lead_in: float = 0.0,
    speak: Callable[[str], SpeechResult] | None = None,
) -> Utterance:
    """Normalise ``text``, speak each sentence, and give every phone its context.

    Sentences are spoken by ``speak(sentence)`` when given (festival's voice for the default
    actor: ``synthesis.actor.speech``), else by espeak-ng with ``prosody``. ``lead_in`` seconds of
    silence start the audio (the default actor closes its mouth before speaking). Raises
    ``UsageError`` for empty or unpronounceable text.
    """
    speak_sentence = speak or (lambda sentence: speak_espeak(sentence, prosody=prosody))
    sentences = normalise(text)
    pieces, phones = [], []
    rate = None
    offset = 0.0
    word_base = 0
    if lead_in > 0:
        rate = 22050
        pieces.append(np.zeros(int(round(lead_in * rate)), np.int16))
        phones.append(TimedPhone("_", 0.0, lead_in, -1))
        offset = lead_in
    for index, sentence in enumerate(sentences):
        speech = speak_sentence(sentence)
        rate = speech.sample_rate
        if index > 0:
            gap = np.zeros(int(round(SENTENCE_GAP * rate)), np.int16)
            pieces.append(gap)
            phones.append(TimedPhone("_", offset, offset + len(gap) / rate, -1))
            offset += len(gap) / rate
        sentence_phones = [
            TimedPhone(p.name, offset + p.start / rate, offset + p.end / rate, word_base + p.word_index)
            for p in speech.phones
        ]
        phones += sentence_phones
        pieces.append(speech.audio)
        offset += len(speech.audio) / rate
        word_base = max((p.word for p in sentence_phones), default=word_base) + 1
    phones = merge_pauses(phones)
    return Utterance(np.concatenate(pieces), rate, phones, contexts(phones), sentences)


def merge_pauses(phones: list[TimedPhone]) -> list[TimedPhone]:
    """Adjacent pauses (a lead-in, espeak-ng's own leading silence) become one."""
    merged: list[TimedPhone] = []
    for phone in phones:
        if merged and phone.name.startswith("_") and merged[-1].name.startswith("_"):
            last = merged.pop()
            phone = TimedPhone("_", last.start, phone.end, last.word)
        merged.append(phone)
    return merged
