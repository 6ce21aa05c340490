"""A study's results as JSON and CSV, each stating the filters used (raw responses: export.py)."""

from __future__ import annotations

import csv
import io

import numpy as np
from django.utils import timezone

from evalsite.analysis.table import Filters, load_table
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


def results_csv(result: dict) -> str:
    """results.csv: a header and the kind's rows, nothing else, so that ``pandas.read_csv`` and
    R's ``read.csv`` read it as it is; the study, filters and options that made it are in
    ``export_metadata`` (results.json, the CSV's ``Link``, ``export_results``' side file)."""
    kind = result["study"]["kind"]
    task = kind_of(kind)
    rows = task.csv_rows(result[kind])
    # A kind that declares no columns (a quick new kind) gets its first row's keys.
    columns = list(task.csv_columns) or (list(rows[0]) if rows else [])
    out = io.StringIO()
    if columns:
        writer = csv.DictWriter(out, fieldnames=columns, lineterminator="\n")
        writer.writeheader()
        writer.writerows(rows)
    return out.getvalue()


def export_metadata(result: dict) -> dict:
    """What made a results export: ``{"study", "filters", "options"}``."""
    return {"study": result["study"]["slug"], "filters": result["filters"], "options": result["options"]}
