"""The embedded default voice: built from the default actor on first use and cached under var/."""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

from synthesis.progress import Progress

if TYPE_CHECKING:
    from synthesis.voice import Voice

VAR_DIR = Path(os.environ.get("VTTS_VAR_DIR", Path(__file__).resolve().parents[1] / "var"))
# 30 sentences per emotion (24 to train on, 6 held out): the voice's own speech of new sentences is
# then within 3 points of the recordings' word error rate (20.1% against 17.6%; at 10 per emotion
# 45% against 27%), for a first build of 199 s instead of about 100 on 2 cores (docs/synthesis.md).
DEFAULT_SENTENCES_PER_EMOTION = 30


def sentences_per_emotion() -> int:
    """The default corpus's size: ``VTTS_DEFAULT_SENTENCES_PER_EMOTION`` (2-100) or 30.

    A smaller corpus records and trains faster (a first ``say`` on a slow machine, the test
    suite) and gives a weaker voice; an unusable value is refused rather than guessed at.
    """
    from synthesis.errors import UsageError

    value = os.environ.get("VTTS_DEFAULT_SENTENCES_PER_EMOTION", "").strip()
    if not value:
        return DEFAULT_SENTENCES_PER_EMOTION
    if not value.isdigit() or not 2 <= int(value) <= 100:
        raise UsageError(
            f"VTTS_DEFAULT_SENTENCES_PER_EMOTION={value!r} must be a whole number from 2 to 100 (or unset for 30)"
        )
    return int(value)


DEFAULT_AAM_KIND = "full"


def default_voice_dir(kind: str = DEFAULT_AAM_KIND) -> Path:
    """var/voices/default for the default (full) AAM; var/voices/default-<kind> for the others."""
    return VAR_DIR / "voices" / ("default" if kind == DEFAULT_AAM_KIND else f"default-{kind}")


def default_corpus_dir() -> Path:
    return VAR_DIR / "corpus" / "default"


def ensure_default_voice(
    kind: str = DEFAULT_AAM_KIND, *, recording: Callable | None = None, training: Progress | None = None
) -> Path:
    """The default voice's directory (with an AAM of ``kind``), recording the corpus, building the
    AAM and training as needed. ``recording`` is ``record_corpus``'s progress factory, ``training``
    ``train_voice``'s progress; each is used only if that step runs."""
    import shutil

    voice_dir = default_voice_dir(kind)
    if (voice_dir / "voice.json").is_file():
        if _current(voice_dir) is not None:
            return voice_dir
        # A cache written by an older version of this software (refused, or without the GV model,
        # the backdrop layers or the speech streams that every default voice now has): rebuild it.
        shutil.rmtree(voice_dir)
        (VAR_DIR / "models" / f"default-{kind}.npz").unlink(missing_ok=True)
    from synthesis.aam import AAM, TrainingSet, save_model
    from synthesis.actor.corpus import record_corpus
    from synthesis.corpus import Corpus
    from synthesis.voice import train_voice

    corpus_dir = default_corpus_dir()
    if not (corpus_dir / "corpus.json").is_file():
        corpus_dir.parent.mkdir(parents=True, exist_ok=True)
        record_corpus(corpus_dir, sentences_per_emotion=sentences_per_emotion(), progress=recording, preview=True)
    model_path = VAR_DIR / "models" / f"default-{kind}.npz"
    if not model_path.is_file():
        model_path.parent.mkdir(parents=True, exist_ok=True)
        model = AAM(kind).fit(TrainingSet.from_corpus(Corpus.open(corpus_dir)))
        save_model(model, model_path)
    voice_dir.parent.mkdir(parents=True, exist_ok=True)
    # The acoustic streams do not depend on the AAM: another kind's voice takes the default
    # voice's when that one is built (manage.py demo_build builds it first), rather than training
    # them again (most of a voice's training time).
    shared = default_voice_dir(DEFAULT_AAM_KIND)
    # The shared voice as loaded by the check, so that it is read once.
    speech_from = _current(shared) if kind != DEFAULT_AAM_KIND else None
    train_voice(corpus_dir, model_path, voice_dir, speech_from=speech_from, progress=training)
    return voice_dir


def _current(voice_dir: Path) -> Voice | None:
    """The voice in ``voice_dir`` if it is one this version builds by default (the GV model, the
    backdrop layers and the speech streams), else None: an older cache is rebuilt, not reused."""
    from synthesis.errors import ModelFileError
    from synthesis.voice import load_voice

    if not (voice_dir / "voice.json").is_file():
        return None
    try:
        voice = load_voice(voice_dir)
    except ModelFileError:
        return None
    current = voice.gv is not None and voice.aam.backdrop_layers is not None and voice.speech is not None
    return voice if current else None
