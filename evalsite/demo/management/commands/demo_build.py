"""manage.py demo_build — the default actor's four voices, the stimuli and the paper's three studies."""

from __future__ import annotations

import time

from django.core.management.base import BaseCommand
from tqdm import tqdm

from evalsite.demo.build import AAM_KINDS, demo_sentences, demo_stimuli, demo_studies
from synthesis import EMOTIONS


class Command(BaseCommand):
    help = "Build (or reuse) the demo: one voice per AAM kind, the stimuli, and the three studies."

    def add_arguments(self, parser):
        parser.add_argument("--size", type=int, default=256, help="Frame size of the synthesized stimuli.")

    def handle(self, *args, size: int, **options):
        from synthesis.commands.progress import CountBar, frame_bar
        from synthesis.corpus import Corpus
        from synthesis.defaults import DEFAULT_AAM_KIND, default_corpus_dir, ensure_default_voice

        start = time.perf_counter()
        voices = {}
        # The default kind first: the other kinds' voices take its acoustic streams.
        for kind in sorted(AAM_KINDS, key=lambda kind: kind != DEFAULT_AAM_KIND):
            self.stdout.write(f"voice with the {kind} AAM ...")
            with CountBar(f"training the {kind} voice", "step") as training:
                voices[kind] = ensure_default_voice(
                    kind, recording=frame_bar("recording the default actor"), training=training
                )
        corpus_dir = default_corpus_dir()
        n_sentences = len(demo_sentences(Corpus.open(corpus_dir)))
        with tqdm(total=len(AAM_KINDS) * n_sentences * len(EMOTIONS), desc="demo stimuli", unit="clip") as progress:
            made = demo_stimuli(corpus_dir=corpus_dir, voices=voices, size=size, progress=progress)
        studies = demo_studies(made["sentences"])
        self.stdout.write(
            f"demo ready in {time.perf_counter() - start:.0f} s: {made['stimuli_made']} new stimuli; studies "
            + ", ".join(f"{s.slug} ({s.items.filter(role='test').count()} items)" for s in studies)
        )
