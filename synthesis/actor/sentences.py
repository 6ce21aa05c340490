"""The shipped sentence list (fixtures/sentences.txt)."""

from __future__ import annotations

from pathlib import Path

SENTENCES_FILE = Path(__file__).resolve().parents[2] / "fixtures" / "sentences.txt"


def load_sentences(path: Path = SENTENCES_FILE) -> list[str]:
    """Non-empty, non-comment lines of the sentence list."""
    lines = (line.strip() for line in path.read_text(encoding="utf-8").splitlines())
    return [line for line in lines if line and not line.startswith("#")]
