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
                study=study, participant_id=f"dry-{r}", consent=True, now=now, seed=seed * 100_003 + r, simulated=True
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


MAX_DRY_RUN_RATERS = 2000
MAX_BEHAVIOUR_CHARS = 20_000


def parse_dry_run(study, behaviour_text: str, raters_text: str) -> tuple[dict, int]:
    """The design page's form as (behaviour, raters); ``ValueError`` says what is wrong.

    The behaviour is read as strict JSON of bounded size and depth (a deeply nested one had
    reached the simulation and failed there with a 500) and checked against the kind's declared
    parameters.
    """
    from evalsite.core import jsonbody
    from evalsite.core.errors import BadRequest

    try:
        raters = int(raters_text)
    except (TypeError, ValueError):
        raise ValueError(f"raters must be a whole number, not {raters_text!r}") from None
    if not 1 <= raters <= MAX_DRY_RUN_RATERS:
        raise ValueError(f"raters must be between 1 and {MAX_DRY_RUN_RATERS}, not {raters}")
    if len(behaviour_text) > MAX_BEHAVIOUR_CHARS:
        raise ValueError(f"the behaviour has {len(behaviour_text):,} characters; at most {MAX_BEHAVIOUR_CHARS:,}")
    try:
        behaviour = jsonbody.parse(behaviour_text.encode("utf-8", "surrogatepass"))
    except BadRequest as error:
        raise ValueError(str(error).replace("the body", "the behaviour")) from None
    if problems := kind_of(study).behaviour_problems(behaviour):
        raise ValueError("; ".join(problems))
    return behaviour, raters


def dry_run(study, behaviour: dict, raters: int):
    """A copy of ``study`` filled with ``raters`` simulated raters of ``behaviour``; all or nothing:
    a simulation that fails leaves no copy behind."""
    from django.db import transaction

    with transaction.atomic():
        copy = study_copy_for_dry_run(study)
        simulate_raters(copy, behaviour, raters)
    return copy


def study_copy_for_dry_run(study):
    """A copy of ``study`` and its items for simulated raters (see ``studies.services.study_copy``)."""
    from evalsite.studies.models import Study
    from evalsite.studies.services import study_copy

    return study_copy(study, purpose=Study.CopyPurpose.DRY_RUN)
