"""Background recomputation of a study's results (``analysis.cache``), run by django-tasks'
database worker beside the site, so that no request waits for a large study's statistics."""

from __future__ import annotations

from django_tasks import task

from evalsite.analysis.table import Filters
from evalsite.studies.models import Study


@task()
def recompute_results(study_id: int, include_failed_attention: bool, ci_method: str, options: dict) -> int:
    """Compute and store one result of a study; returns its number of responses."""
    from evalsite.analysis.cache import store

    study = Study.objects.filter(pk=study_id).first()
    if study is None:  # deleted meanwhile
        return 0
    filters = Filters(include_failed_attention=include_failed_attention)
    return store(study, filters, ci_method=ci_method, options=options or None)["n_responses"]
