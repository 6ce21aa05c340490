import socket

import pytest


@pytest.fixture
def unused_tcp_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


DATABASE_FIXTURES = {"db", "transactional_db", "django_db_setup", "live_server", "admin_client", "admin_user"}


def pytest_collection_modifyitems(config, items):
    """On the PostgreSQL run, only the tests that use a database: the others (statistics, files,
    commands in their own processes) do not depend on it, and the SQLite run has just run them."""
    import os

    if not os.environ.get("DATABASE_URL", "").startswith(("postgres", "postgresql")):
        return
    kept, dropped = [], []
    for item in items:
        uses_db = item.get_closest_marker("django_db") is not None or DATABASE_FIXTURES & set(item.fixturenames)
        (kept if uses_db else dropped).append(item)
    if dropped:
        config.hook.pytest_deselected(items=dropped)
        items[:] = kept
