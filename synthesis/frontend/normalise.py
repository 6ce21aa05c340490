"""Text normalisation: numbers, abbreviations and symbols to words; sentences and phrase breaks.

espeak-ng reads digits itself, but doing it here keeps the words (and so the phones and their
contexts) under our control, and makes a very long text a list of sentences synthesised one by
one.
"""

from __future__ import annotations

import re
import unicodedata

from synthesis.errors import UsageError

ONES = [
    "zero",
    "one",
    "two",
    "three",
    "four",
    "five",
    "six",
    "seven",
    "eight",
    "nine",
    "ten",
    "eleven",
    "twelve",
    "thirteen",
    "fourteen",
    "fifteen",
    "sixteen",
    "seventeen",
    "eighteen",
    "nineteen",
]
TENS = ["", "", "twenty", "thirty", "forty", "fifty", "sixty", "seventy", "eighty", "ninety"]
SCALES = [(10**12, "trillion"), (10**9, "billion"), (10**6, "million"), (1000, "thousand"), (100, "hundred")]
ORDINAL_WORDS = {
    "one": "first",
    "two": "second",
    "three": "third",
    "five": "fifth",
    "eight": "eighth",
    "nine": "ninth",
    "twelve": "twelfth",
}
ABBREVIATIONS = {
    "dr": "doctor",
    "mr": "mister",
    "mrs": "missus",
    "ms": "miz",
    "prof": "professor",
    "st": "saint",
    "jr": "junior",
    "sr": "senior",
    "vs": "versus",
    "etc": "et cetera",
    "e.g": "for example",
    "i.e": "that is",
    "approx": "approximately",
    "no": "number",
    "mt": "mount",
    "ave": "avenue",
}
SYMBOLS = {"&": " and ", "%": " percent ", "+": " plus ", "=": " equals ", "@": " at ", "#": " number "}
CURRENCIES = {"$": ("dollar", "dollars"), "€": ("euro", "euros"), "£": ("pound", "pounds")}
MAX_SENTENCE_WORDS = 40


def number_to_words(n: int) -> str:
    """English words for a non-negative integer: ``1984`` -> ``"one thousand nine hundred eighty four"``."""
    if n < 0:
        return "minus " + number_to_words(-n)
    if n < 20:
        return ONES[n]
    if n < 100:
        return TENS[n // 10] + ("" if n % 10 == 0 else " " + ONES[n % 10])
    for value, name in SCALES:
        if n >= value:
            head, rest = divmod(n, value)
            words = f"{number_to_words(head)} {name}"
            return words if rest == 0 else f"{words} {number_to_words(rest)}"
    raise AssertionError(n)


def ordinal_to_words(n: int) -> str:
    words = number_to_words(n).split()
    last = words[-1]
    if last in ORDINAL_WORDS:
        words[-1] = ORDINAL_WORDS[last]
    elif last.endswith("y"):
        words[-1] = last[:-1] + "ieth"
    else:
        words[-1] = last + "th"
    return " ".join(words)


def _year(n: int) -> str:
    """Years are read in pairs: 1984 -> nineteen eighty four; 2005 -> two thousand five."""
    if 1100 <= n <= 1999 or 2010 <= n <= 2099:
        head, tail = divmod(n, 100)
        if tail == 0:
            rest = "hundred"
        elif tail < 10:
            rest = "oh " + ONES[tail]
        else:
            rest = number_to_words(tail)
        return f"{number_to_words(head)} {rest}"
    return number_to_words(n)


def _clock(match) -> str:
    """10:05 -> ten oh five; 10:00 -> ten."""
    hours, minutes = int(match.group(1)), match.group(2)
    if minutes == "00":
        return f" {number_to_words(hours)} "
    prefix = "oh " if minutes[0] == "0" else ""
    return f" {number_to_words(hours)} {prefix}{number_to_words(int(minutes))} "


def _expand_numbers(text: str) -> str:
    def currency(match):
        symbol, whole, cents = match.group(1), match.group(2).replace(",", ""), match.group(3)
        singular, plural = CURRENCIES[symbol]
        amount = int(whole)
        words = f"{number_to_words(amount)} {singular if amount == 1 else plural}"
        if cents:
            words += f" and {number_to_words(int(cents))} cents"
        return f" {words} "

    text = re.sub(r"([$€£])\s?(\d[\d,]*)(?:\.(\d\d))?", currency, text)
    text = re.sub(r"(\d+)(st|nd|rd|th)\b", lambda m: f" {ordinal_to_words(int(m.group(1)))} ", text)
    text = re.sub(r"\b(\d{1,2}):(\d\d)\b", _clock, text)
    text = re.sub(
        r"\b(\d+)\.(\d+)\b",
        lambda m: f" {number_to_words(int(m.group(1)))} point {' '.join(ONES[int(d)] for d in m.group(2))} ",
        text,
    )
    text = re.sub(r"\b(1[1-9]\d\d|20\d\d)\b", lambda m: f" {_year(int(m.group(1)))} ", text)
    text = re.sub(r"\d[\d,]*", lambda m: f" {number_to_words(int(m.group(0).replace(',', '')))} ", text)
    return text


def _expand_abbreviations(text: str) -> str:
    def replace(match):
        word = match.group(1)
        return ABBREVIATIONS.get(word.lower().rstrip("."), word) + " "

    pattern = r"\b(" + "|".join(re.escape(a) for a in sorted(ABBREVIATIONS, key=len, reverse=True)) + r")\.\s"
    return re.sub(pattern, replace, text, flags=re.IGNORECASE)


def normalise(text: str) -> list[str]:
    """Sentences of words ready for espeak-ng, punctuation kept as phrase breaks.

    Raises
    ------
    UsageError
        For empty text or text with no letters or digits.
    """
    if text is None or not text.strip():
        raise UsageError("the text is empty: give a sentence to say")
    text = unicodedata.normalize("NFC", text)
    text = "".join(ch if unicodedata.category(ch)[0] != "C" else " " for ch in text)
    text = _expand_abbreviations(text + " ")
    for symbol, words in SYMBOLS.items():
        text = text.replace(symbol, words)
    text = _expand_numbers(text)
    text = re.sub(r"[\"“”«»()\[\]{}*_~^<>|\\/]", " ", text)
    text = re.sub(r"\s+", " ", text).strip()
    text = re.sub(r"\s+([,.;:!?])", r"\1", text)
    if not any(ch.isalpha() for ch in text):
        raise UsageError(f"nothing in {text[:40]!r} can be pronounced: give words, not only symbols")
    sentences = [s.strip() for s in re.split(r"(?<=[.!?])\s+", text) if s.strip()]
    out = []
    for sentence in sentences:
        if not any(ch.isalpha() for ch in sentence):
            continue
        words = sentence.split()
        # A run-on sentence is cut at commas, or every MAX_SENTENCE_WORDS words.
        while len(words) > MAX_SENTENCE_WORDS:
            cut = max(
                (i for i, w in enumerate(words[:MAX_SENTENCE_WORDS]) if w.endswith((",", ";", ":"))),
                default=MAX_SENTENCE_WORDS - 1,
            )
            out.append(" ".join(words[: cut + 1]).rstrip(",;:") + ".")
            words = words[cut + 1 :]
        if words:
            out.append(" ".join(words))
    return out
