"""The demo's studies, built from the default actor: the paper's three studies over the four AAMs
and the actor's own recordings ("original footage").

Everything is idempotent: systems, sentences and stimuli that exist are kept, studies that exist
are left alone, so a second ``make demo`` starts in seconds.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

from django.db import transaction

from evalsite.studies.jobs import stimuli_synthesize, stimulus_exists, trap_stimuli_create
from evalsite.studies.models import Stimulus, Study, System
from evalsite.studies.services import sentence_get_or_create, stimulus_create, study_create
from evalsite.studies.spec import plan_study
from synthesis import EMOTIONS

AAM_KINDS = ("base", "decomp", "regions", "full")
RECOGNITION_SYSTEM = "regions"  # the paper's emotion study used AAM_regions
CODES = {
    "aam-preference": {"completed": "PREF-DONE", "failed_attention": "PREF-ATTN", "no_consent": "PREF-NOCON"},
    "realism": {"completed": "REAL-DONE", "failed_attention": "REAL-ATTN", "no_consent": "REAL-NOCON"},
    "emotion-recognition": {"completed": "EMO-DONE", "failed_attention": "EMO-ATTN", "no_consent": "EMO-NOCON"},
}


# Held-out sentences the demo's studies use: one for practice and two to rate, each in every
# emotion by four voices (72 synthesized clips); a corpus with more keeps its others for the
# user's own studies.
DEMO_SENTENCES = 3


def demo_sentences(corpus) -> list[str]:
    """The texts of the held-out sentences the demo uses: the first ``DEMO_SENTENCES`` in order."""
    return sorted({clip["text"] for clip in corpus.clips(kind="speech", split="test")})[:DEMO_SENTENCES]


def demo_stimuli(*, corpus_dir: Path, voices: dict[str, Path], size: int = 256, progress=None) -> dict:
    """Synthesize and import every stimulus the demo studies need; returns how many were made."""
    from synthesis.corpus import Corpus
    from synthesis.voice import Synthesizer

    corpus = Corpus.open(corpus_dir)
    texts = demo_sentences(corpus)
    tests = [clip for clip in corpus.clips(kind="speech", split="test") if clip["text"] in texts]
    sentences = {text: sentence_get_or_create(key=f"test-{i + 1:02d}", text=text) for i, text in enumerate(texts)}
    made = 0
    original, _ = System.objects.get_or_create(
        slug="original",
        defaults={"name": "Original footage (the default actor's recordings)", "source": System.Source.ORIGINAL},
    )
    with tempfile.TemporaryDirectory() as scratch:
        scratch = Path(scratch)
        for clip in tests:
            sentence = sentences[clip["text"]]
            # (stimulus_create re-encodes each: the silent video loses the clip's audio there.)
            video = corpus.root / clip["video"]
            sources = {"av": video, "video": video, "audio": corpus.root / clip["audio"]}
            for modality in ("av", "video", "audio"):
                if stimulus_exists(system=original, sentence=sentence, emotion=clip["emotion"], modality=modality):
                    continue
                path = sources[modality]
                stimulus_create(
                    path=path, system=original, sentence=sentence, emotion=clip["emotion"], modality=modality
                )
                made += 1
        for kind in AAM_KINDS:
            system, _ = System.objects.update_or_create(
                slug=kind,
                defaults={"name": f"AAM {kind}", "source": System.Source.SYNTHESIZER, "voice": str(voices[kind])},
            )
            synthesizer = Synthesizer(voices[kind])
            modalities = ("av", "video", "audio") if kind == RECOGNITION_SYSTEM else ("av", "video")
            for sentence in sentences.values():
                for emotion in EMOTIONS:
                    made += len(
                        stimuli_synthesize(
                            synthesizer=synthesizer,
                            system=system,
                            sentence=sentence,
                            emotion=emotion,
                            modalities=modalities,
                            size=size,
                            scratch=scratch,
                        )
                    )
                    if progress is not None:
                        progress.update(1)
    if not Stimulus.objects.filter(system__slug="attention-cards").exists():
        voice = voices[RECOGNITION_SYSTEM]
        made += len(trap_stimuli_create(answers=["first"], modalities=["video"], size=size, voice=voice))
        made += len(trap_stimuli_create(answers=["1"], modalities=["av"], size=size, voice=voice))
        made += len(trap_stimuli_create(answers=["sad"], modalities=["av", "video", "audio"], size=size, voice=voice))
    return {"stimuli_made": made, "sentences": [s.key for s in sentences.values()]}


def demo_specs(sentences: list[str]) -> list[dict]:
    """The three studies of the paper's section 5.2, over the demo's systems.

    The first held-out sentence is kept for the practice items, so that no practice clip is
    also rated; the studies rate the others (a corpus with one held-out sentence gives no
    practice item).
    """
    first = {"sentence": sentences[0], "emotion": "happy"}
    practising, sentences = len(sentences) > 1, sentences[1:] or sentences
    systems = [*AAM_KINDS, "original"]
    specs = [
        {
            "slug": "aam-preference",
            "title": "Which talking face looks more natural?",
            "kind": "preference",
            "systems": systems,
            "sentences": sentences,
            "emotions": list(EMOTIONS),
            "conditions": ["video"],  # as in the paper: without audio, to judge the face model
            "ratings_per_item": 10,
            "items_per_participant": 20,
            "platform": "generic",
            "codes": CODES["aam-preference"],
            "practice": {
                "first": {**first, "system": "original", "modality": "video"},
                "second": {**first, "system": "base", "modality": "video"},
            },
            "traps": [
                {
                    "first": {"system": "attention-cards", "role": "trap", "trap_answer": "first", "modality": "video"},
                    "second": {**first, "system": "full", "modality": "video"},
                }
            ],
        },
        {
            "slug": "realism",
            "title": "How real does this talking face look?",
            "kind": "realism",
            "systems": systems,
            "sentences": sentences,
            "emotions": list(EMOTIONS),
            "ratings_per_item": 10,
            "items_per_participant": 16,
            "platform": "generic",
            "codes": CODES["realism"],
            "practice": {"first": {**first, "system": "original"}},
            "traps": [{"first": {"system": "attention-cards", "role": "trap", "trap_answer": "1", "modality": "av"}}],
        },
        {
            "slug": "emotion-recognition",
            "title": "Which emotion is the speaker expressing?",
            "kind": "emotion",
            "systems": [RECOGNITION_SYSTEM, "original"],
            "sentences": sentences,
            "emotions": list(EMOTIONS),
            "conditions": ["av", "video", "audio"],
            "ratings_per_item": 20,
            "items_per_participant": 24,
            "platform": "generic",
            "codes": CODES["emotion-recognition"],
            "practice": {"first": {**first, "system": "original"}},
            "traps": [
                {"first": {"system": "attention-cards", "role": "trap", "trap_answer": "sad", "modality": m}}
                for m in ("av", "audio")
            ],
        },
    ]
    return specs if practising else [{k: v for k, v in spec.items() if k != "practice"} for spec in specs]


@transaction.atomic
def demo_studies(sentences: list[str]) -> list[Study]:
    """Create the demo's studies that do not exist yet."""
    out = []
    for spec in demo_specs(sentences):
        study = Study.objects.filter(slug=spec["slug"]).first()
        out.append(study or study_create(plan=plan_study(spec)))
    return out
