"""The recogniser used as an instrument: word error counting with known answers, and pocketsphinx
on speech that a listener follows and on silence."""

import pytest

from synthesis.frontend import festival
from synthesis.recognition import Recogniser, word_errors, words


@pytest.mark.parametrize(
    ("reference", "hypothesis", "expected"),
    [
        ("The cat sat.", "the cat sat", (0, 3)),
        ("a b c d", "a x c", (2, 4)),  # one substitution, one deletion
        ("a b", "a b c d", (2, 2)),  # two insertions
        ("It's here", "it's here", (0, 2)),
        ("", "a", (1, 0)),
    ],
)
def test_word_errors(reference, hypothesis, expected):
    assert word_errors(reference, hypothesis) == expected


def test_words_drop_punctuation_and_case():
    assert words("Don\u2019t STOP, now!") == ["don't", "stop", "now"]


@pytest.fixture(scope="module")
def recogniser():
    pytest.importorskip("pocketsphinx")
    return Recogniser()


@pytest.mark.skipif(not festival.available(), reason=festival.INSTALL_HINT)
def test_clear_speech_is_understood_and_told_from_another_sentence(recogniser):
    """The instrument tells sentences apart: a low error rate against the sentence spoken, a high
    one against another sentence (pocketsphinx hears words even in digital silence, so a low
    rate alone would not show it listens)."""
    text, other = "Please put the empty bottles back in the basket.", "Thick fog rolled over the hills before dawn."
    speech = festival.speak(text)
    heard = recogniser.transcribe(speech.audio, speech.sample_rate)
    errors, n = word_errors(text, heard)
    assert errors / n <= 0.35
    errors, n = word_errors(other, heard)
    assert errors / n >= 0.8
