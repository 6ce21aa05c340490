"""Django's PostgreSQL back end, with a connection health check that needs no round trip.

With ``CONN_HEALTH_CHECKS`` Django asks every request's reused connection ``SELECT 1`` before
its first query: one round trip of the four that an answer takes, 130 us of wall time and 66 us
of the site's CPU on the benchmark machine, and the server's share (benchmarks/health_check.py). An
idle connection hears nothing from the server unless the
server is going away: a restart or a terminated backend sends its ``FATAL`` and closes the
socket, which then polls readable. So a connection whose socket has nothing to read is taken as
usable, and one that has something is asked ``SELECT 1`` as before (a notice or a parameter
change is then read and found harmless). A server that vanished without a word is found out by
the request's first query, which then fails as with any unreachable database: a 503 that the
client repeats.
"""

from __future__ import annotations

import select

from django.db.backends.postgresql import base
from psycopg.pq import TransactionStatus

# Where Django's ``SELECT 1`` would be refused or could not be sent: an aborted transaction
# (Django's test teardown relies on that answer), or a connection in an unknown state.
_UNUSABLE = (TransactionStatus.INERROR, TransactionStatus.UNKNOWN)


class DatabaseWrapper(base.DatabaseWrapper):
    def is_usable(self) -> bool:
        connection = self.connection
        if connection is None or connection.closed or connection.broken:
            return False
        if connection.info.transaction_status in _UNUSABLE:
            return False
        try:
            readable, _, _ = select.select([connection.fileno()], [], [], 0)
        except (OSError, ValueError):  # the socket is gone
            return False
        return super().is_usable() if readable else True
