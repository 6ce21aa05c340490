"""The PostgreSQL back end's health check: no round trip for a live connection, and a connection
the server dropped is found out and replaced before the request's first query."""

from __future__ import annotations

import select
import time

import pytest
from django.db import DEFAULT_DB_ALIAS, connection, connections

from tests.evalsite.helpers import second_connection

pytestmark = [
    pytest.mark.skipif(connection.vendor != "postgresql", reason="the PostgreSQL back end's"),
    pytest.mark.django_db(transaction=True),  # the server side must see this connection's queries
]


@pytest.fixture
def other():
    with second_connection() as other:
        yield other


def _backend_pid() -> int:
    with connection.cursor() as cursor:
        cursor.execute("SELECT pg_backend_pid()")
        return cursor.fetchone()[0]


def _last_query(other, pid: int) -> str:
    return other.execute("SELECT query FROM pg_stat_activity WHERE pid = %s", [pid]).fetchone()[0]


def test_a_live_connection_is_usable_without_a_round_trip(other):
    assert connection.settings_dict["CONN_HEALTH_CHECKS"] is True
    pid = _backend_pid()
    with connection.cursor() as cursor:
        cursor.execute("SELECT 'before the check'")
    assert connection.is_usable()
    assert _last_query(other, pid) == "SELECT 'before the check'"  # nothing was sent
    # Django's own check asks the server (this is what the back end spares each request).
    from django.db.backends.postgresql.base import DatabaseWrapper

    assert DatabaseWrapper.is_usable(connections[DEFAULT_DB_ALIAS])
    assert _last_query(other, pid) == "SELECT 1"


def test_a_connection_the_server_dropped_is_replaced_before_the_first_query(other):
    pid = _backend_pid()
    assert other.execute("SELECT pg_terminate_backend(%s)", [pid]).fetchone()[0]
    socket = connection.connection.fileno()
    deadline = time.monotonic() + 5
    while not select.select([socket], [], [], 0.05)[0] and time.monotonic() < deadline:
        pass  # the server's FATAL and the socket's end arrive
    assert not connection.is_usable()
    connection.health_check_done = False  # as at the start of a request
    assert _backend_pid() != pid  # reconnected, and the query ran


def test_a_connection_in_an_aborted_transaction_is_not_usable():
    """As with Django's own check, whose SELECT 1 would fail there."""
    from django.db import DatabaseError, transaction

    with transaction.atomic():
        with pytest.raises(DatabaseError), connection.cursor() as cursor:
            cursor.execute("SELECT no_such_column FROM participation_session")
        assert not connection.is_usable()
        transaction.set_rollback(True)
    assert connection.is_usable()
