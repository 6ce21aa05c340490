"""Migrations that move data, run over data: a site upgraded with responses already stored."""

from __future__ import annotations

import pytest
from django.db import connection
from django.db.migrations.executor import MigrationExecutor
from django.db.models import F, Q

from evalsite.participation.models import Response
from tests.evalsite.factories import add_stimuli, create_study, take_study

BEFORE_COPIES = ("participation", "0002_reservation_indexes")


def _migrate(target=None) -> None:
    """To ``target``, or (None) to the latest migration of every app, as the other tests expect."""
    executor = MigrationExecutor(connection)
    executor.loader.build_graph()
    executor.migrate([target] if target else executor.loader.graph.leaf_nodes())


@pytest.mark.django_db(transaction=True)
def test_responses_stored_before_the_copies_get_their_assignments_values(clip_library, media_root):
    add_stimuli(clip_library, systems=["base", "full"], sentences=["s1", "s2"], emotions=["happy"])
    study = create_study(
        kind="preference", systems=["base", "full"], sentences=["s1", "s2"], emotions=["happy"], ratings_per_item=4
    )
    for k in range(3):
        take_study(study, f"p{k}", seed=k)
    stored = Response.objects.count()
    assert stored > 0
    try:
        _migrate(BEFORE_COPIES)  # the columns go; the responses stay
        with connection.cursor() as cursor:
            columns = {c.name for c in connection.introspection.get_table_description(cursor, Response._meta.db_table)}
        assert "session_id" not in columns and "swapped" not in columns
    finally:
        _migrate()
    assert Response.objects.count() == stored
    disagree = ~Q(session_id=F("assignment__session_id")) | ~Q(item_id=F("assignment__item_id"))
    disagree |= ~Q(swapped=F("assignment__swapped")) | ~Q(study_id=F("assignment__session__study_id"))
    assert not Response.objects.filter(disagree).exists()
