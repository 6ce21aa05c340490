"""Study-design aids: what a study's analysis would look like with simulated raters of stated
behaviour (the dry run). How many ratings a study needs is ``evalsite.stats.power``, asked through
each kind's ``power``."""

from __future__ import annotations

import datetime as dt

import numpy as np

from evalsite.tasks import kind_of


def simulate_raters(study, behaviour: dict, n_raters: int, *, seed: int = 0) -> dict:
    """Fill ``study`` (a copy made for the dry run) with simulated raters through the real services.

    behaviour: what the kind's ``simulated_answer`` reads (its ``default_behaviour`` shows the
    shape), and for every kind ``{"careless": share of raters who answer at random}``.
    """
    from evalsite.core.errors import Conflict
    from evalsite.participation import services

    rng = np.random.default_rng(seed)
    kind = kind_of(study)
    now = dt.datetime(2026, 1, 1, tzinfo=dt.UTC)
    outcome = {"started": 0, "completed": 0, "refused": 0}
    for r in range(n_raters):
        now += dt.timedelta(minutes=1)
        try:
            session = services.session_start(
                study=study, participant_id=f"dry-{r}", consent=True, now=now, seed=seed * 100_003 + r
            )
        except Conflict:
            outcome["refused"] += 1
            continue
        outcome["started"] += 1
        session = session.session
        careless = rng.random() < float(behaviour.get("careless", 0.0))
        while (current := services.current_assignment(session, now=now)) is not None:
            item = current.item
            slots = kind.slot_stimuli(item, swapped=current.swapped)
            played = {slot: stimulus.duration for slot, stimulus in slots}
            now += dt.timedelta(seconds=max(s.duration for _, s in slots) + 2)
            answer = kind.simulate(behaviour, item, swapped=current.swapped, careless=careless, rng=rng)
            services.response_record(
                session=session, item=item.pk, answer=answer, response_ms=2000, played=played, now=now
            )
        services.session_complete(session=session, now=now)
        outcome["completed"] += 1
    return outcome


def study_copy_for_dry_run(study):
    """A copy of ``study`` and its items under a new slug, for simulated raters only."""
    from django.db import transaction

    from evalsite.studies.models import Item, Study

    with transaction.atomic():
        n = Study.objects.filter(slug__startswith=f"{study.slug}-dry-run-").count() + 1
        copy = Study.objects.get(pk=study.pk)
        copy.pk = None
        copy.slug, copy.title, copy.is_open = f"{study.slug}-dry-run-{n}", f"[dry run {n}] {study.title}", True
        copy.save()
        items = list(Item.objects.filter(study=study))
        for item in items:
            item.pk, item.study = None, copy
        Item.objects.bulk_create(items)
    return copy
