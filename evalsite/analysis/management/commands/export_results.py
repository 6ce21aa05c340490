"""manage.py export_results SLUG [--format json|csv] [--responses] -o FILE"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

from django.core.management.base import BaseCommand, CommandError

from evalsite.analysis.export import responses_csv_chunks, responses_json_chunks, responses_metadata
from evalsite.analysis.results import export_metadata, results_build, results_csv
from evalsite.analysis.table import Filters
from evalsite.stats.inference import CI_METHODS
from evalsite.studies.models import Study


class Command(BaseCommand):
    help = "Write a study's results (or, with --responses, its raw responses) as JSON or CSV."

    def add_arguments(self, parser):
        parser.add_argument("slug")
        parser.add_argument("--format", choices=["json", "csv"], default="json")
        parser.add_argument("--responses", action="store_true", help="One row per response instead of the analysis.")
        parser.add_argument("--include-failed-attention", action="store_true")
        parser.add_argument("--ci", choices=list(CI_METHODS), default="wilson")
        parser.add_argument("-o", "--output", type=Path, required=True)

    def handle(self, *args, slug, format, responses, include_failed_attention, ci, output, **options):
        study = Study.objects.filter(slug=slug).first()
        if study is None:
            known = ", ".join(Study.objects.values_list("slug", flat=True)) or "none"
            raise CommandError(f"no study {slug!r} (studies: {known})", returncode=2)
        if not output.parent.is_dir():
            raise CommandError(f"{output.parent} is not a directory: create it first", returncode=2)
        filters = Filters(include_failed_attention=include_failed_attention)
        if responses:
            chunks = (
                responses_csv_chunks(study, filters)
                if format == "csv"
                else responses_json_chunks(study, filters, indent=1)
            )
            metadata = responses_metadata(study, filters)
        else:
            result = results_build(study, filters, ci_method=ci)
            chunks = [results_csv(result) if format == "csv" else json.dumps(result, indent=1)]
            metadata = export_metadata(result)
        # A CSV holds only its header and rows; what made it goes beside it (JSON says it itself).
        if format == "csv":
            side = output.with_name(output.name + ".meta.json")
            self._write(side, [json.dumps(metadata, indent=1) + "\n"])
        self._write(output, chunks)
        self.stdout.write(f"wrote {output}" + (f" and {side}" if format == "csv" else ""))

    def _write(self, output: Path, chunks) -> None:
        # Written beside the target and renamed: a failed export never leaves half a file.
        try:
            fd, staged = tempfile.mkstemp(dir=output.parent, prefix=f".{output.name}.")
            try:
                with os.fdopen(fd, "w", encoding="utf-8", newline="") as handle:
                    handle.writelines(chunks)
                os.replace(staged, output)
            except BaseException:
                Path(staged).unlink(missing_ok=True)
                raise
        except OSError as error:
            raise CommandError(f"cannot write {output}: {error.strerror}", returncode=2) from None
