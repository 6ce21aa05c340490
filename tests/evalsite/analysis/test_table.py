"""The analysis loader against the ORM, on responses given through the participants' own path."""

from __future__ import annotations

import numpy as np
import pytest
from django.db import connection
from django.db.models import F, Q

from evalsite.analysis import table as table_module
from evalsite.analysis.table import Filters, load_table
from evalsite.participation import rules
from evalsite.participation.models import Assignment, Response, Session
from evalsite.studies.models import Item
from tests.evalsite.factories import take_study

pytestmark = pytest.mark.django_db


def _orm_rows(study, statuses) -> list[tuple[int, int, bool, str]]:
    """(session, item, swapped, canonical) of every counted response, by response id, from the
    assignments (the loader reads the responses' own copies instead)."""
    answered = Assignment.objects.filter(
        rules.answered_q(), session__study=study, session__status__in=statuses, item__role=Item.Role.TEST
    )
    return list(
        answered.order_by("response__id").values_list("session_id", "item_id", "swapped", "response__canonical")
    )


def test_the_loader_reads_what_the_assignments_say(preference_study):
    sessions = [take_study(preference_study, f"p{k}", seed=k) for k in range(4)]
    take_study(preference_study, "half-way", seed=9, answers=2)  # active: counted
    Session.objects.filter(pk=sessions[0].pk).update(status=Session.Status.FAILED_ATTENTION)
    for filters in (Filters(), Filters(include_failed_attention=True)):
        table = load_table(preference_study, filters)
        expected = _orm_rows(preference_study, filters.statuses())
        assert table.n == len(expected) > 0
        got = [
            (int(s), int(table.items.ids[i]), bool(w), table.answers[a])
            for s, i, w, a in zip(table.session, table.item, table.swapped, table.answer, strict=True)
        ]
        assert got == expected
    assert load_table(preference_study).n < load_table(preference_study, Filters(include_failed_attention=True)).n


def test_postgresql_reads_the_same_rows_in_many_blocks_of_ids(preference_study, monkeypatch):
    if connection.vendor != "postgresql":
        pytest.skip("the blocks of ids are PostgreSQL's (SQLite packs one string)")
    for k in range(3):
        take_study(preference_study, f"p{k}", seed=k)
    whole = load_table(preference_study)
    monkeypatch.setattr(table_module, "_IDS_PER_BLOCK", 2)
    blocks = load_table(preference_study)
    assert whole.n > 4 and np.array_equal(whole.session, blocks.session)
    assert np.array_equal(whole.item, blocks.item) and np.array_equal(whole.answer, blocks.answer)


def test_a_response_copies_its_assignment_and_only_answered_kept_assignments_have_one(preference_study):
    for k in range(3):
        take_study(preference_study, f"p{k}", seed=k)
    responses = Response.objects.all()
    assert responses.count() > 0
    disagree = ~Q(session_id=F("assignment__session_id")) | ~Q(item_id=F("assignment__item_id"))
    disagree |= ~Q(swapped=F("assignment__swapped")) | ~Q(study_id=F("assignment__session__study_id"))
    assert not responses.filter(disagree).exists()
    # The loader takes the responses for the answered, kept assignments: one for one.
    assert Assignment.objects.filter(rules.answered_q()).count() == responses.count()
    assert not responses.filter(Q(assignment__answered__isnull=True) | Q(assignment__withdrawn=True)).exists()
