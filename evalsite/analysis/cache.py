"""A study's results computed once per change of its data, so that pages, figures and exports
answer at once however many responses there are.

A result is stored in Django's cache (a file cache shared by the site's processes, see
settings.CACHES) under the study and the options it was computed with, beside the study's data
*fingerprint*: the sum of its test items' complete-rating counters, which the participation
services keep in the same transaction as every answer (and take back when a session fails its
attention checks), and the number of sessions that failed. A request whose fingerprint matches
gets the stored result; one whose data moved on gets the stored result at once, marked stale, while
a background job computes the new one (at most one job per result at a time); a request with
nothing stored computes it there and then.
"""

from __future__ import annotations

import hashlib
import json

from django.core.cache import cache
from django.db.models import Count, Q, Sum

from evalsite.analysis.results import FORMAT_VERSION, results_build
from evalsite.analysis.table import Filters
from evalsite.studies.models import Item, Study
from evalsite.tasks import kind_of

# A recomputation that died is retried after this long.
COMPUTING_TIMEOUT = 600
RESULT_TIMEOUT = 30 * 24 * 3600


def fingerprint(study: Study) -> list[int]:
    """What changes whenever the study's analysed data do (two small aggregate queries)."""
    items = Item.objects.filter(study=study, role=Item.Role.TEST).aggregate(
        done=Sum("complete_ratings"), swapped=Sum("complete_swapped"), n=Count("id")
    )
    failed = study.sessions.aggregate(n=Count("id", filter=Q(status="failed_attention")))["n"]
    return [items["done"] or 0, items["swapped"] or 0, items["n"], failed]


def _key(study: Study, filters: Filters, ci_method: str, options: dict | None) -> str:
    # The kind's defaults filled in, so that no options and the default options share one result
    # (the page asks with them spelled out, the stopping check without).
    options = kind_of(study).option_values(options)
    described = json.dumps(
        [FORMAT_VERSION, study.pk, study.created.isoformat(), filters.describe(), ci_method, options],
        sort_keys=True,
    )
    return "results:" + hashlib.sha256(described.encode()).hexdigest()


def cached_results(study: Study, filters: Filters, *, ci_method: str = "wilson", options: dict | None = None) -> dict:
    """The study's results for these options: stored, stale (with ``stale`` saying so, and a
    recomputation queued), or computed now when nothing is stored."""
    key = _key(study, filters, ci_method, options)
    current = fingerprint(study)
    stored = cache.get(key)
    if stored is not None and stored["fingerprint"] == current:
        return stored["result"]
    if stored is not None:
        if cache.add(f"{key}:computing", True, COMPUTING_TIMEOUT):
            from evalsite.analysis.jobs import recompute_results

            recompute_results.enqueue(study.pk, filters.include_failed_attention, ci_method, options or {})
        return {
            **stored["result"],
            "stale": {
                "note": "new responses have come in since this was computed; the new results are being computed",
                "computed_at_responses": stored["result"]["n_responses"],
            },
        }
    return store(study, filters, ci_method=ci_method, options=options, fingerprint_=current)


def store(
    study: Study, filters: Filters, *, ci_method: str, options: dict | None, fingerprint_: list[int] | None = None
) -> dict:
    """Compute the results and store them with the fingerprint read before computing (so that an
    answer that arrives meanwhile makes the stored result stale, never hides in it)."""
    key = _key(study, filters, ci_method, options)
    current = fingerprint_ if fingerprint_ is not None else fingerprint(study)
    result = results_build(study, filters, ci_method=ci_method, options=options)
    cache.set(key, {"fingerprint": current, "result": result}, RESULT_TIMEOUT)
    cache.delete(f"{key}:computing")
    return result
