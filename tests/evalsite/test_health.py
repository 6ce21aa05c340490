import pytest
from django.db import DatabaseError

pytestmark = pytest.mark.django_db


def test_healthz_reports_database_ok(client):
    from django.db import connection

    response = client.get("/healthz")
    assert response.status_code == 200
    assert response["Content-Type"] == "application/json"
    body = response.json()
    # The suite runs on SQLite and, in CI, again on PostgreSQL.
    assert body == {"status": "ok", "database": {"vendor": connection.vendor, "status": "ok"}}
    assert connection.vendor in ("sqlite", "postgresql")


def test_healthz_reports_unreachable_database_as_503(client, monkeypatch):
    from django.db import connection
    from django.db.backends.utils import CursorWrapper

    def refuse(self, sql, params=None):
        raise DatabaseError("could not connect to server")

    monkeypatch.setattr(CursorWrapper, "execute", refuse)
    response = client.get("/healthz")
    assert response.status_code == 503
    assert response.json()["database"] == {
        "vendor": connection.vendor,
        "status": "error",
        "message": "could not connect to server",
    }


def test_healthz_refuses_post(client):
    assert client.post("/healthz").status_code == 405
