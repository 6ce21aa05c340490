"""Studies that stop when they have an answer: a study's stopping rule checked against the
anytime-valid confidence sequences of its analysis, as participants finish.

Because a confidence sequence covers the truth at every moment at once, the study may be stopped
the first time the rule holds, at a moment chosen by looking at the data, without the
optional-stopping bias a fixed-sample interval would suffer (benchmarks/sequential_savings.py).
Adaptive assignment, where the study asks for it, records the items whose question is settled,
and session starts give them to no one new.
"""

from __future__ import annotations

from django.core.cache import cache
from django.utils import timezone
from django_tasks import task

from evalsite.analysis import cache as results_cache
from evalsite.analysis.table import Filters
from evalsite.studies.models import Item, Study
from evalsite.tasks import kind_of

# One check per study at a time; finishing participants in between are covered by that check.
CHECK_INTERVAL = 30


def _watched(study: Study) -> bool:
    """Whether the study has a stopping rule or adaptive assignment to keep up to date."""
    return study.stopping_rule != Study.Stopping.NONE or study.adaptive_assignment


def check_stopping(study: Study) -> str | None:
    """Apply the study's stopping rule to its current data; returns the reason it stopped, if it did."""
    if not _watched(study):
        return None
    if study.stopped_at is not None:
        return study.stopped_reason
    kind = kind_of(study)
    result = results_cache.store(study, Filters(), ci_method="wilson", options=None)[kind.name]
    changed = []
    if study.adaptive_assignment:
        items = Item.objects.filter(study=study, role=Item.Role.TEST).select_related("first__system", "second__system")
        settled = sorted(kind.settled_items(result, items))
        if settled != study.settled_items:
            study.settled_items = settled
            changed.append("settled_items")
    reason = None
    if study.stopping_rule != Study.Stopping.NONE:
        reason = kind.stopping_reason(result, study.stopping_rule, study.stopping_precision)
    if reason:
        study.is_open, study.stopped_at, study.stopped_reason = False, timezone.now(), reason
        changed += ["is_open", "stopped_at", "stopped_reason"]
    if changed:
        study.save(update_fields=changed)
    return reason


@task()
def check_stopping_job(study_id: int) -> str:
    cache.delete(f"stopping-check:{study_id}")
    study = Study.objects.filter(pk=study_id).first()
    return (check_stopping(study) or "") if study is not None else ""


def on_session_finished(sender, *, session, **kwargs) -> None:
    """Queue a check of the study's rule (at most one waiting per study)."""
    study = session.study
    if _watched(study) and cache.add(f"stopping-check:{study.pk}", True, CHECK_INTERVAL):
        check_stopping_job.enqueue(study.pk)
