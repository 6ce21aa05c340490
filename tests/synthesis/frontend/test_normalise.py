import pytest

from synthesis.errors import UsageError
from synthesis.frontend.normalise import normalise, number_to_words, ordinal_to_words


@pytest.mark.parametrize(
    ("n", "words"),
    [
        (0, "zero"),
        (13, "thirteen"),
        (40, "forty"),
        (99, "ninety nine"),
        (100, "one hundred"),
        (1234567, "one million two hundred thirty four thousand five hundred sixty seven"),
    ],
)
def test_numbers(n, words):
    assert number_to_words(n) == words


@pytest.mark.parametrize(
    ("n", "words"),
    [(1, "first"), (2, "second"), (12, "twelfth"), (20, "twentieth"), (42, "forty second"), (105, "one hundred fifth")],
)
def test_ordinals(n, words):
    assert ordinal_to_words(n) == words


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("Dr. Smith arrived.", "doctor Smith arrived."),
        ("It costs $12.50 today.", "It costs twelve dollars and fifty cents today."),
        ("We met at 10:05 on the 21st.", "We met at ten oh five on the twenty first."),
        ("In 1984 and 2005.", "In nineteen eighty four and two thousand five."),
        ("Pi is 3.14, and 45% & more.", "Pi is three point one four, and forty five percent and more."),
        ("Zoë paid €5.", "Zoë paid five euros."),
    ],
)
def test_normalisation(text, expected):
    assert normalise(text) == [expected]


def test_sentences_and_run_ons_are_split():
    sentences = normalise("One. Two? Three! " + "word " * 90)
    assert sentences[:3] == ["One.", "Two?", "Three!"]
    assert all(len(s.split()) <= 40 for s in sentences)
    assert sum(s.count("word") for s in sentences) == 90


@pytest.mark.parametrize("text", ["", "   ", "?!...", "***", "\x00\x01"])
def test_unpronounceable_text_is_a_clear_error(text):
    with pytest.raises(UsageError, match=r"empty|pronounced"):
        normalise(text)
