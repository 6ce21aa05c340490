"""Forced alignment with pocketsphinx (issue 20, item 2): the onset measure on known cases, the
phone maps, and the aligner against speech with known timings that it did not make (festival's
HMM voice, its own segment times), beside the DTW aligner."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from synthesis.frontend import festival
from synthesis.frontend.alignment import onset_errors
from synthesis.frontend.forced import ARPABET, _arpabet, transcript_words
from synthesis.frontend.phones import PHONE_CLASS, normalise_phone
from synthesis.importing import align_transcript

needs_festival = pytest.mark.skipif(not festival.available(), reason=festival.INSTALL_HINT)
SENTENCES = [
    "We watched the ships move through the narrow channel.",
    "She sells sea shells by the sea shore on a bright morning.",
    "The old clock on the wall stopped at midnight.",
]


def test_onset_errors_match_phones_across_differing_sequences():
    truth = [("_", 0.0), ("k", 0.10), ("'a", 0.20), ("t", 0.30), ("_", 0.45)]
    # another vowel name, an extra phone and a pause where the truth has none: consonants match by
    # name, vowels with vowels, pauses are left out.
    aligned = [("_", 0.0), ("k", 0.11), ("@", 0.19), ("_", 0.25), ("t", 0.33), ("s", 0.40)]
    assert onset_errors(truth, aligned) == pytest.approx([0.01, -0.01, 0.03])
    assert onset_errors(truth, [("_", 0.0)]).size == 0


def test_transcripts_are_read_as_the_dictionary_spells_words():
    assert transcript_words("Don't stop -- it's 12 o'clock!") == ["don't", "stop", "it's", "12", "o'clock"]
    assert transcript_words("... ?") == []


def test_every_model_phone_has_a_name_here_and_back():
    for arpabet, name in ARPABET.items():
        assert normalise_phone(name) in PHONE_CLASS or name in ("aU", "aI", "eI", "oU", "OI"), arpabet
        assert _arpabet(name) == (arpabet,)
    # espeak-ng's own mnemonics: stress marks and variants dropped, r-coloured vowels as two phones,
    # an unlisted variant by its articulatory class.
    assert _arpabet("'aI@") == ("AY", "ER")
    assert _arpabet("@2") == ("AH",)
    assert _arpabet("'o@") == ("AO", "R")
    assert _arpabet("E#") == ("EH",)  # not in the tables: read by its class, as E


@needs_festival
def test_forced_alignment_times_festivals_phones_within_a_frame_or_two_and_beats_dtw():
    errors = {"pocketsphinx": [], "dtw": []}
    for text in SENTENCES:
        speech = festival.speak(text)
        truth = [(p.name, p.start / speech.sample_rate) for p in speech.phones]
        for aligner in errors:
            phones = align_transcript(text, speech.audio, speech.sample_rate, aligner=aligner)
            duration = len(speech.audio) / speech.sample_rate
            assert phones[0].start == 0 and phones[-1].end == pytest.approx(duration)
            assert all(a.end == b.start for a, b in itertools.pairwise(phones))
            errors[aligner].append(onset_errors(truth, [(p.name, p.start) for p in phones]))
    forced, dtw = (np.abs(np.concatenate(errors[a])) for a in ("pocketsphinx", "dtw"))
    assert len(forced) >= 80  # nearly every phone matched
    assert np.median(forced) <= 0.015 and np.mean(forced <= 0.050) >= 0.95
    assert np.median(forced) < np.median(dtw)


@needs_festival
def test_words_the_dictionary_lacks_are_spoken_with_espeaks_pronunciation():
    text = "The zorblax arrived at 12."
    speech = festival.speak(text)
    phones = align_transcript(text, speech.audio, speech.sample_rate)
    names = [normalise_phone(p.name) for p in phones if p.name != "_"]
    # zorblax: z, a vowel, r, b, l, a vowel, k, s somewhere in the sentence, in that order
    joined = " ".join(names)
    assert "b l" in joined and "k s" in joined and names.count("z") >= 1
    truth = [(p.name, p.start / speech.sample_rate) for p in speech.phones]
    assert np.median(np.abs(onset_errors(truth, [(p.name, p.start) for p in phones]))) <= 0.02


@needs_festival
def test_a_vowel_keeps_espeaks_stress_and_schwa():
    text = SENTENCES[0]
    speech = festival.speak(text)
    phones = align_transcript(text, speech.audio, speech.sample_rate)
    assert any(p.name.startswith("'") for p in phones)  # stressed vowels
    assert any(normalise_phone(p.name) == "@" for p in phones)  # "the" is a schwa, not the dictionary's AH


def test_a_transcript_without_words_is_refused():
    from synthesis.frontend.forced import ForcedAligner

    with pytest.raises(ValueError, match="has no words to align"):
        ForcedAligner().align("?!", np.zeros(16000, np.int16), 16000)
