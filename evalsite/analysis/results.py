"""A study's results (JSON and CSV) and its raw responses, each stating the filters used."""

from __future__ import annotations

import csv
import hashlib
import hmac
import io
import json

import numpy as np
from django.conf import settings
from django.utils import timezone

from evalsite.analysis.table import Filters, load_table
from evalsite.participation.models import Response
from evalsite.studies.models import Study
from evalsite.tasks import kind_of

FORMAT_VERSION = 1
DEFAULT_FILTERS = Filters()


def results_build(
    study: Study,
    filters: Filters = DEFAULT_FILTERS,
    *,
    ci_method: str = "wilson",
    seed: int = 0,
    options: dict | None = None,
) -> dict:
    """The analysis of ``study`` as a JSON-ready dict (docs/results-format.md); ``options``: the
    kind's analysis options (ValueError naming a bad one)."""
    kind = kind_of(study)
    options = kind.option_values(options)
    table = load_table(study, filters)
    analysis = kind.analyse(table, ci_method=ci_method, rng=np.random.default_rng(seed), options=options)
    return {
        "format_version": FORMAT_VERSION,
        "study": {"slug": study.slug, "title": study.title, "kind": study.kind},
        "generated": timezone.now().isoformat(timespec="seconds"),
        "filters": filters.describe(),
        "options": {"ci_method": ci_method, "confidence": 0.95, "bootstrap_seed": seed, **options},
        "n_responses": table.n,
        "n_participants": int(len(np.unique(table.session))) if table.n else 0,
        study.kind: analysis,
    }


def _csv_text(rows: list[dict], preamble: dict) -> str:
    """CSV with '#' lines first that say what the file holds and which filters made it."""
    out = io.StringIO()
    for key, value in preamble.items():
        out.write(f"# {key}: {json.dumps(value) if not isinstance(value, str) else value}\n")
    if rows:
        writer = csv.DictWriter(out, fieldnames=list(rows[0]), lineterminator="\n")
        writer.writeheader()
        writer.writerows(rows)
    return out.getvalue()


def results_csv(result: dict) -> str:
    kind = result["study"]["kind"]
    rows = kind_of(kind).csv_rows(result[kind])
    return _csv_text(
        rows, {"study": result["study"]["slug"], "filters": result["filters"], "options": result["options"]}
    )


def pseudonym(participant_id: str) -> str:
    """A stable pseudonym: the platform's ID never leaves the site in an export."""
    digest = hmac.new(settings.SECRET_KEY.encode(), participant_id.encode(), hashlib.sha256).hexdigest()
    return f"P-{digest[:12]}"


def response_rows(study: Study, filters: Filters = DEFAULT_FILTERS, *, all_items: bool = True) -> list[dict]:
    """One tidy row per response: who (pseudonym), what, where on screen, the answer, timings."""
    kind = kind_of(study)
    query = (
        Response.objects.filter(assignment__item__study=study, assignment__session__status__in=filters.statuses())
        .select_related(
            "assignment__session", "assignment__item__first__system", "assignment__item__second__system",
            "assignment__item__sentence",
        )
        .order_by("id")
    )  # fmt: skip
    if not all_items:
        query = query.filter(assignment__item__role="test")
    rows = []
    for response in query.iterator(chunk_size=2000):
        a, item = response.assignment, response.assignment.item
        slots = kind.slot_stimuli(item, swapped=a.swapped)
        rows.append(
            {
                "response": response.pk,
                "participant": pseudonym(a.session.participant_id),
                "session_status": a.session.status,
                "item": item.pk,
                "item_role": item.role,
                "position": a.position,
                "first_system": item.first.system.slug,
                "second_system": item.second.system.slug if item.second else "",
                **{f"{slot}_system": stimulus.system.slug for slot, stimulus in slots},
                "sentence": item.sentence.key if item.sentence else "",
                "emotion": item.emotion,
                "condition": item.condition,
                "answer": response.answer,
                "canonical": response.canonical,
                "correct": "" if response.correct is None else response.correct,
                "response_ms": response.response_ms,
                "played": json.dumps(response.played, sort_keys=True),
                "served": a.served.isoformat() if a.served else "",
                "answered": response.created.isoformat(),
            }
        )
    return rows


def responses_csv(study: Study, filters: Filters = DEFAULT_FILTERS) -> str:
    return _csv_text(response_rows(study, filters), {"study": study.slug, "filters": filters.describe()})


def responses_json(study: Study, filters: Filters = DEFAULT_FILTERS) -> dict:
    return {"study": study.slug, "filters": filters.describe(), "responses": response_rows(study, filters)}
