"""Word error rate of an off-the-shelf recogniser: an instrument that is not this project's model.

pocketsphinx (PyPI ``pocketsphinx``, which ships CMU's US English acoustic model, dictionary and
language model) transcribes speech; :func:`word_errors` scores a transcript against its text by
word-level Levenshtein distance, after both are reduced to lower-case words. It is used by
``benchmarks/speech_wer.py`` to judge how intelligible the actor's voice is, and needs only the
test requirements (``requirements/lock-test.txt``).
"""

from __future__ import annotations

import re

import numpy as np
from scipy.signal import resample_poly

from synthesis.errors import UsageError

RECOGNISER_RATE = 16000  # pocketsphinx's US English model
_WORD = re.compile(r"[a-z0-9']+")


def words(text: str) -> list[str]:
    """Lower-case words with apostrophes kept and other punctuation dropped."""
    return _WORD.findall(text.lower().replace("\u2019", "'"))


def word_errors(reference: str, hypothesis: str) -> tuple[int, int]:
    """Substitutions + deletions + insertions turning ``reference`` into ``hypothesis``, and the
    number of reference words (the word error rate is their ratio)."""
    ref, hyp = words(reference), words(hypothesis)
    previous = list(range(len(hyp) + 1))
    for i, word in enumerate(ref, 1):
        current = [i]
        for j, other in enumerate(hyp, 1):
            current.append(min(previous[j] + 1, current[j - 1] + 1, previous[j - 1] + (word != other)))
        previous = current
    return previous[-1], len(ref)


class Recogniser:
    """pocketsphinx's US English recogniser, one decoder reused for every clip."""

    def __init__(self):
        try:
            from pocketsphinx import Decoder
        except ImportError as error:
            raise UsageError("the recogniser needs pocketsphinx: pip install pocketsphinx") from error
        self._decoder = Decoder(samprate=RECOGNISER_RATE, loglevel="FATAL")

    def transcribe(self, audio: np.ndarray, sample_rate: int) -> str:
        """The words heard in ``audio`` (ndarray of shape (n_samples,), int16, mono)."""
        signal = np.asarray(audio, np.float64)
        if sample_rate != RECOGNISER_RATE:
            signal = resample_poly(signal, RECOGNISER_RATE, sample_rate)
        pcm = np.clip(np.round(signal), -32768, 32767).astype(np.int16)
        self._decoder.start_utt()
        self._decoder.process_raw(pcm.tobytes(), full_utt=True)
        self._decoder.end_utt()
        hypothesis = self._decoder.hyp()
        return hypothesis.hypstr if hypothesis is not None else ""
