"""manage.py create_study SPEC.json — create a study from a spec (docs/study-spec.md)."""

from __future__ import annotations

import json
from pathlib import Path

from django.core.management.base import BaseCommand, CommandError

from evalsite.studies.services import study_create
from evalsite.studies.spec import SpecError, plan_study


class Command(BaseCommand):
    help = "Create a study and its items from a JSON spec; every problem in the spec is reported, nothing is created."

    def add_arguments(self, parser):
        parser.add_argument("spec", type=Path)

    def handle(self, *args, spec: Path, **options):
        try:
            data = json.loads(spec.read_text(encoding="utf-8"))
        except OSError as error:
            raise CommandError(f"cannot read {spec}: {error.strerror}", returncode=2) from None
        except ValueError as error:
            raise CommandError(f"{spec} is not JSON: {error}", returncode=2) from None
        except RecursionError:
            raise CommandError(f"{spec} nests too deeply to be a study spec", returncode=2) from None
        try:
            plan = plan_study(data)
        except SpecError as error:
            raise CommandError(f"{spec}: " + "; ".join(error.problems), returncode=2) from None
        study = study_create(plan=plan)
        rated = sum(1 for item in plan.items if item["role"] == "test")
        self.stdout.write(
            f"created study {study.slug!r} ({study.get_kind_display()}): {rated} items x {study.ratings_per_item} "
            f"ratings, {len(plan.items) - rated} practice/attention items; participants start at /s/{study.slug}/"
        )
