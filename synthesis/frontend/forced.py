"""Phone timings for recorded English speech by forced alignment with pocketsphinx.

pocketsphinx (PyPI ``pocketsphinx``) ships CMU's US English acoustic model and dictionary. Its
aligner runs twice over the audio: the first pass places the transcript's words, the second
their phones and states, in 10 ms frames. Words missing from the dictionary get espeak-ng's
pronunciation, mapped onto the model's phone set (ARPAbet). The phones are then named as the
project names them (espeak-ng's mnemonics): consonants through festival's map of the same set,
vowels, where a word's vowels line up with espeak-ng's reading of the sentence, with espeak-ng's
vowel and its stress mark (the dictionary carries neither schwa nor stress).

The DTW aligner (``alignment.align_phones``) stays for other languages.
"""

from __future__ import annotations

import re
import threading

import numpy as np
from scipy.signal import resample_poly

from synthesis.errors import UsageError
from synthesis.frontend.alignment import AlignedPhone
from synthesis.frontend.festival import PHONE_MAP
from synthesis.frontend.labels import is_vowel
from synthesis.frontend.phones import normalise_phone, phone_class

RATE = 16000  # the acoustic model's sampling rate
FRAME = 0.01  # seconds per frame
# The acoustic model's phones (CMU's 39, ARPAbet): festival's radio set names the same phones in
# lower case, so its map onto the project's names is the one used here.
MODEL_PHONES = (
    "AA", "AE", "AH", "AO", "AW", "AY", "B", "CH", "D", "DH", "EH", "ER", "EY", "F", "G", "HH", "IH", "IY", "JH",
    "K", "L", "M", "N", "NG", "OW", "OY", "P", "R", "S", "SH", "T", "TH", "UH", "UW", "V", "W", "Y", "Z", "ZH",
)  # fmt: skip
ARPABET = {phone: PHONE_MAP[phone.lower()] for phone in MODEL_PHONES}
# espeak-ng's mnemonics -> ARPAbet, for words the dictionary lacks (some are two phones).
TO_ARPABET = {
    **{name: (arpabet,) for arpabet, name in ARPABET.items()},
    "@": ("AH",), "3": ("ER",), "@L": ("AH", "L"), "A": ("AA",), "aa": ("AA",), "A@": ("AA", "R"), "0": ("AA",),
    "O": ("AO",), "O@": ("AO", "R"), "e": ("EH",), "I#": ("IH",), "i": ("IY",), "u": ("UW",), "U@": ("UH", "R"),
    "e@": ("EH", "R"), "i@": ("IH", "R"), "aI@": ("AY", "ER"), "aU@": ("AW", "ER"), "t#": ("T",), "?": ("T",),
    "r-": ("R",), "W": ("W",), "L": ("L",), "x": ("K",), "o@": ("AO", "R"), "a#": ("AH",),
}  # fmt: skip
# A phone neither table knows is read by its articulatory class (phones.phone_class).
BY_CLASS = {
    "open": "AA", "open_back": "AA", "round_mid": "AO", "mid": "EH", "rhotic": "ER", "schwa": "AH",
    "front_close": "IY", "back_close": "UW", "near_close_back": "UH", "bilabial": "B", "labiodental": "F",
    "dental": "TH", "alveolar": "T", "sibilant": "S", "postalveolar": "SH", "r": "R", "w": "W", "j": "Y",
    "l": "L", "velar": "K", "h": "HH",
}  # fmt: skip
_WORD = re.compile(r"[a-z0-9']+")


def transcript_words(transcript: str) -> list[str]:
    """The transcript as the aligner reads it: lower case, words of letters, digits and apostrophes."""
    return [w.strip("'") for w in _WORD.findall(transcript.lower()) if w.strip("'")]


class ForcedAligner:
    """pocketsphinx's US English model, loaded once and reused for every utterance (not thread-safe:
    one lock per aligner)."""

    def __init__(self):
        try:
            from pocketsphinx import Decoder
        except ImportError as error:  # (a dependency; an install without it gets the way out)
            raise UsageError(
                "forced alignment needs pocketsphinx (pip install pocketsphinx), or use --aligner dtw"
            ) from error
        # bestpath off: the alignment pass needs the first pass's own word segmentation.
        self._decoder = Decoder(samprate=RATE, loglevel="FATAL", bestpath=False)
        self._lock = threading.Lock()

    def align(self, transcript: str, audio: np.ndarray, sample_rate: int) -> list[AlignedPhone]:
        """The phones of ``transcript`` in ``audio``, contiguous from 0 to its end.

        Parameters
        ----------
        transcript : str
            What is said, in English.
        audio : ndarray of shape (n_samples,)
            Mono speech, int16 or float in int16's range.
        sample_rate : int

        Returns
        -------
        list of AlignedPhone
            Named as the project's phones (stress marks on vowels where espeak-ng gives them),
            pauses ``"_"``; boundaries on 10 ms frames, the last phone ending at the audio's end.

        Raises
        ------
        ValueError
            When the transcript has no words, or the model finds no alignment of it in the audio.
        """
        words = transcript_words(transcript)
        if not words:
            raise ValueError(f"the transcript {transcript!r} has no words to align")
        signal = np.asarray(audio, np.float64)
        if sample_rate != RATE:
            signal = resample_poly(signal, RATE, sample_rate)
        pcm = np.clip(np.round(signal), -32768, 32767).astype(np.int16).tobytes()
        duration = len(audio) / sample_rate
        with self._lock:
            self._add_missing(words)
            segments = self._two_passes(" ".join(words), pcm)
        if not segments:
            raise ValueError("no alignment of the transcript was found in the audio")
        return _named(segments, transcript, duration)

    def _add_missing(self, words: list[str]) -> None:
        from synthesis.frontend.espeak import speak

        for word in dict.fromkeys(words):
            if self._decoder.lookup_word(word) is not None:
                continue
            phones = [a for p in speak(word).phones if p.name[:1] != "_" for a in _arpabet(p.name)]
            if not phones:
                raise ValueError(f"the word {word!r} has no pronunciation")
            self._decoder.add_word(word, " ".join(phones), True)

    def _two_passes(self, text: str, pcm: bytes) -> list[tuple[str, int, int, int]]:
        """(phone, first frame, frames, word number) of each aligned phone; ``SIL`` between words."""
        decoder = self._decoder
        decoder.set_align_text(text)
        for second in (False, True):
            if second:
                decoder.set_alignment()
            decoder.start_utt()
            decoder.process_raw(pcm, full_utt=True)
            decoder.end_utt()
        alignment = decoder.get_alignment()
        if alignment is None:
            return []
        out, word_number = [], -1
        for word in alignment:
            silent = word.name.startswith(("<", "[")) or word.name == "<sil>"
            word_number += 0 if silent else 1
            for phone in word:
                out.append((phone.name, phone.start, phone.duration, -1 if silent else word_number))
        return out


def _arpabet(name: str) -> tuple[str, ...]:
    base = normalise_phone(name)
    if base in TO_ARPABET:
        return TO_ARPABET[base]
    classes = [c for c in phone_class(name) if c in BY_CLASS]
    if not classes:
        raise ValueError(f"espeak-ng's phone {name!r} has no ARPAbet equivalent")
    return tuple(BY_CLASS[c] for c in classes)


def _named(segments, transcript: str, duration: float) -> list[AlignedPhone]:
    """Aligned segments as the project's phones, contiguous over ``duration`` seconds."""
    names = [("_" if name in ("SIL", "+SPN+", "+NSN+") or name.startswith("+") else ARPABET.get(name, name.lower()))
             for name, _, _, _ in segments]  # fmt: skip
    _vowels_from_espeak(names, [w for _, _, _, w in segments], transcript)
    phones: list[AlignedPhone] = []
    for name, (_, start, frames, _) in zip(names, segments, strict=True):
        begin, end = start * FRAME, min((start + frames) * FRAME, duration)
        if end <= begin:
            continue
        if phones and name == "_" and phones[-1].name == "_":
            phones[-1] = AlignedPhone("_", phones[-1].start, end)
        else:
            phones.append(AlignedPhone(name, begin, end))
    if not phones:
        return phones
    phones[0] = AlignedPhone(phones[0].name, 0.0, phones[0].end)
    if phones[-1].end < duration:  # the model's last frame stops short of the file's end
        last = phones[-1]
        phones[-1] = AlignedPhone(last.name, last.start, duration) if last.name == "_" else last
        if last.name != "_":
            phones.append(AlignedPhone("_", last.end, duration))
    return phones


def _vowels_from_espeak(names: list[str], words: list[int], transcript: str) -> None:
    """Give each word's vowels espeak-ng's names and stress marks (in place), where the word has
    as many vowels in both readings; other vowels keep the dictionary's (an unstressed ``AH``
    is a schwa)."""
    from synthesis.frontend.espeak import speak

    reference: dict[int, list[str]] = {}
    for phone in speak(transcript).phones:
        if is_vowel(phone.name):
            reference.setdefault(phone.word_index, []).append(phone.name)
    espeak_words = [reference[k] for k in sorted(reference)]
    ours: dict[int, list[int]] = {}
    for i, (name, word) in enumerate(zip(names, words, strict=True)):
        if word >= 0 and is_vowel(name):
            ours.setdefault(word, []).append(i)
    if len(espeak_words) != len(ours):  # (espeak-ng reads numbers and abbreviations as several words)
        espeak_words = []
    for n, word in enumerate(sorted(ours)):
        theirs = espeak_words[n] if n < len(espeak_words) else []
        for k, i in enumerate(ours[word]):
            if len(theirs) == len(ours[word]):
                names[i] = theirs[k]
            elif names[i] == "V" and len(ours[word]) > 1:
                names[i] = "@"
