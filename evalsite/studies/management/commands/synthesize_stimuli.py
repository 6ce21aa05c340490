"""manage.py synthesize_stimuli — queue (or run) the embedded synthesizer over sentences."""

from __future__ import annotations

from pathlib import Path

from django.core.management.base import BaseCommand, CommandError
from django.db import transaction
from tqdm import tqdm

from evalsite.studies.jobs import (
    broken_stimuli_create,
    synthesis_job_create,
    synthesis_job_run,
    trap_stimuli_create,
    validate_job,
    voice_for,
)
from evalsite.studies.models import Sentence, SynthesisJob, System
from evalsite.studies.services import sentence_get_or_create
from synthesis import EMOTIONS


def read_sentences(path: Path) -> list[tuple[str, str]]:
    """(key, text) from a file of one sentence per line ('#' comments; 'key<TAB>text' or just text)."""
    rows = []
    for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1):
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        key, _, text = line.partition("\t") if "\t" in line else (f"{path.stem}-{number:03d}", "", line)
        rows.append((key.strip(), text.strip()))
    return rows


class Command(BaseCommand):
    help = "Synthesize stimuli for sentences in emotions and modalities, as a background job (or now, with --wait)."

    def add_arguments(self, parser):
        parser.add_argument("--system", required=True, help="Slug of the synthesizer system (created if new).")
        parser.add_argument(
            "--voice", default="", help="Voice directory for a new system (default: the embedded voice)."
        )
        parser.add_argument("--sentences", type=Path, help="File of sentences to add ('key<TAB>text' or one per line).")
        parser.add_argument("--keys", nargs="*", default=[], help="Keys of sentences already in the database.")
        parser.add_argument("--emotions", nargs="+", default=list(EMOTIONS))
        parser.add_argument("--modalities", nargs="+", default=["av"], choices=["av", "video", "audio"])
        parser.add_argument("--size", type=int, default=256)
        parser.add_argument("--wait", action="store_true", help="Run the job here, with a progress bar.")
        parser.add_argument(
            "--traps",
            nargs="+",
            default=[],
            metavar="ANSWER",
            help="Also make trapping-card clips asking for these answers ('first' for preference), now.",
        )
        parser.add_argument(
            "--broken",
            action="store_true",
            help="Make deliberately broken clips of the sentences (for gold items), now, instead of a job.",
        )

    def handle(self, *args, **o):
        try:
            validate_job(o["emotions"], o["modalities"], o["size"])
            rows = read_sentences(o["sentences"]) if o["sentences"] else []
        except ValueError as error:
            raise CommandError(str(error), returncode=2) from None
        except OSError as error:
            raise CommandError(f"cannot read {o['sentences']}: {error.strerror}", returncode=2) from None
        if not rows and not o["keys"] and not o["traps"]:
            raise CommandError("give sentences (--sentences FILE or --keys) or --traps", returncode=2)
        known = set(Sentence.objects.filter(key__in=o["keys"]).values_list("key", flat=True))
        if missing := sorted(set(o["keys"]) - known):
            raise CommandError(
                f"no sentence with key {', '.join(missing)}: add them with --sentences FILE", returncode=2
            )
        try:
            with transaction.atomic():
                system, _ = System.objects.get_or_create(
                    slug=o["system"],
                    defaults={"name": o["system"], "source": System.Source.SYNTHESIZER, "voice": o["voice"]},
                )
                sentences = list(Sentence.objects.filter(key__in=o["keys"]))
                sentences += [sentence_get_or_create(key=key, text=text) for key, text in rows]
                job = None
                if sentences and not o["broken"]:
                    job = synthesis_job_create(
                        system=system,
                        sentences=sentences,
                        emotions=o["emotions"],
                        modalities=o["modalities"],
                        size=o["size"],
                        enqueue=not o["wait"],
                    )
        except ValueError as error:
            raise CommandError(str(error), returncode=2) from None
        if o["traps"]:
            traps = trap_stimuli_create(
                answers=o["traps"], modalities=o["modalities"], size=o["size"], voice=voice_for(system)
            )
            self.stdout.write(f"made {len(traps)} trapping-card stimuli (system 'attention-cards')")
        if o["broken"]:
            made = broken_stimuli_create(
                sentences=sentences,
                emotions=o["emotions"],
                modalities=o["modalities"],
                size=o["size"],
                voice=voice_for(system),
            )
            self.stdout.write(f"made {len(made)} broken clips (system 'broken-clips')")
        if job is None:
            return
        if not o["wait"]:
            self.stdout.write(
                f"queued synthesis job {job.pk}: {job.total} stimuli; the worker (manage.py db_worker) runs it"
            )
            return
        with tqdm(total=job.total, desc=f"job {job.pk}", unit="clip") as progress:
            job = synthesis_job_run(job, progress=progress)
        if job.status != SynthesisJob.Status.DONE:
            raise CommandError(f"synthesis job {job.pk} failed: {job.message}", returncode=1)
        self.stdout.write(f"synthesis job {job.pk}: {job.total} stimuli ready")
