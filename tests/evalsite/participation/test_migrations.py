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


@pytest.mark.django_db(transaction=True)
def test_sessions_shown_an_item_before_first_served_existed_are_not_provisional(clip_library, media_root):
    from evalsite.participation.models import Assignment, Session

    add_stimuli(clip_library, systems=["base", "full"], sentences=["s1", "s2"], emotions=["happy"])
    study = create_study(kind="preference", systems=["base", "full"], sentences=["s1", "s2"], emotions=["happy"])
    take_study(study, "shown", seed=1)
    try:
        _migrate(("participation", "0006_start_windows"))
        _migrate(("participation", "0007_first_served"))  # the fill runs over the stored sessions
    finally:
        _migrate()
    session = Session.objects.get(participant_id="shown")
    first = Assignment.objects.filter(session=session).order_by("served").first().served
    assert session.first_served == first


@pytest.mark.django_db(transaction=True)
def test_dry_run_copies_made_before_the_link_are_linked_and_closed(clip_library, media_root):
    from evalsite.studies.models import Study

    add_stimuli(clip_library, systems=["full"], sentences=["s1"], emotions=["happy"])
    study = create_study(kind="realism", systems=["full"], sentences=["s1"], emotions=["happy"])
    try:
        _migrate(("studies", "0006_code_expired"))
        with connection.cursor() as cursor:  # a copy as the old design page made it: open, unlinked
            cursor.execute(
                f"INSERT INTO {Study._meta.db_table} (slug, title, kind, is_open, platform, ratings_per_item, "  # noqa: S608
                "items_per_participant, allow_replay, reservation_timeout, max_attention_failures, consent_text, "
                "instructions, completion_url, code_completed, code_failed_attention, code_no_consent, code_expired, "
                "stopping_rule, adaptive_assignment, settled_items, stopped_reason, created) "
                "SELECT slug || '-dry-run-1', '[dry run 1] ' || title, kind, %s, platform, ratings_per_item, "
                "items_per_participant, allow_replay, reservation_timeout, max_attention_failures, consent_text, "
                "instructions, completion_url, code_completed, code_failed_attention, code_no_consent, code_expired, "
                "stopping_rule, adaptive_assignment, settled_items, stopped_reason, created "
                f"FROM {Study._meta.db_table} WHERE id = %s",
                [True, study.pk],
            )
        _migrate(("studies", "0007_dry_run_of"))
    finally:
        _migrate()
    copy = Study.objects.get(slug=f"{study.slug}-dry-run-1")
    assert copy.dry_run_of_id == study.pk and not copy.is_open and not copy.accepts_participants
    assert Study.objects.get(pk=study.pk).dry_run_of_id is None
