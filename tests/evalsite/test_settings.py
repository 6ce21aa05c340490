"""Settings come from the environment; production variables give a clean ``check --deploy``."""

from pathlib import Path

import pytest

from evalsite.dburl import parse_database_url
from tests.evalsite.helpers import manage

PRODUCTION = {
    "DJANGO_SECRET_KEY": "k" * 20 + "Qx7-vLp9_rT2mZ8wN4bY6cH1jF3sD5gA0eU" + "z" * 20,
    "DJANGO_DEBUG": "0",
    "DJANGO_ALLOWED_HOSTS": "vtts.example.org",
}


@pytest.mark.slow
def test_check_deploy_with_production_variables_is_clean(tmp_path):
    result = manage(
        "check", "--deploy", "--fail-level", "WARNING", env={**PRODUCTION, "EVALSITE_VAR_DIR": str(tmp_path)}
    )
    assert result.returncode == 0, result.stderr
    assert "WARNING" not in result.stderr + result.stdout
    assert "no issues" in result.stdout


@pytest.mark.slow
def test_check_deploy_warns_about_debug(tmp_path):
    """The check above could fail: with DEBUG on, Django's deploy check complains."""
    result = manage("check", "--deploy", env={**PRODUCTION, "DJANGO_DEBUG": "1", "EVALSITE_VAR_DIR": str(tmp_path)})
    assert "security.W018" in result.stderr + result.stdout


def test_default_database_is_sqlite_in_wal_mode_under_var(tmp_path):
    result = manage(
        "shell",
        "-v",
        "0",
        "-c",
        "from django.db import connection;"
        "c = connection.cursor(); c.execute('PRAGMA journal_mode'); print(c.fetchone()[0]);"
        "print(connection.settings_dict['NAME'])",
        env={"EVALSITE_VAR_DIR": str(tmp_path)},
    )
    assert result.returncode == 0, result.stderr
    mode, name = result.stdout.split()
    assert mode == "wal"
    assert Path(name) == tmp_path / "db.sqlite3"


def test_secret_key_is_generated_once_with_private_mode(tmp_path):
    for _ in range(2):
        result = manage(
            "shell",
            "-v",
            "0",
            "-c",
            "from django.conf import settings; print(settings.SECRET_KEY)",
            env={"EVALSITE_VAR_DIR": str(tmp_path)},
        )
        assert result.returncode == 0, result.stderr
    key_file = tmp_path / "secret_key"
    assert key_file.stat().st_mode & 0o777 == 0o600
    assert result.stdout.strip() == key_file.read_text().strip()
    assert len(key_file.read_text().strip()) >= 50


def test_bad_boolean_names_the_variable(tmp_path):
    result = manage("check", env={"DJANGO_DEBUG": "maybe", "EVALSITE_VAR_DIR": str(tmp_path)})
    assert result.returncode != 0
    assert "DJANGO_DEBUG='maybe'" in result.stderr


@pytest.mark.parametrize(
    ("url", "expected"),
    [
        (
            "postgres://vtts:s%40cret@db.internal:6543/studies",
            {
                "ENGINE": "evalsite.core.postgresql",
                "NAME": "studies",
                "USER": "vtts",
                "PASSWORD": "s@cret",
                "HOST": "db.internal",
                "PORT": "6543",
            },
        ),
        (
            "postgresql://localhost/evalsite",
            {"ENGINE": "evalsite.core.postgresql", "NAME": "evalsite", "HOST": "localhost", "PORT": ""},
        ),
        (
            "postgres:///evalsite?host=/run/postgresql",
            {"NAME": "evalsite", "HOST": "", "OPTIONS": {"host": "/run/postgresql", "prepare_threshold": 5}},
        ),
        (
            "sqlite:////srv/vtts/db.sqlite3",
            {"ENGINE": "django.db.backends.sqlite3", "NAME": "/srv/vtts/db.sqlite3"},
        ),
    ],
)
def test_database_url_parsing(url, expected):
    config = parse_database_url(url)
    for key, value in expected.items():
        assert config[key] == value, key


@pytest.mark.parametrize(
    ("query", "threshold"), [("", 5), ("?prepare_threshold=0", 0), ("?prepare_threshold=none", None)]
)
def test_postgres_prepared_statements_are_on_unless_the_url_turns_them_off(query, threshold):
    assert parse_database_url(f"postgres://h/db{query}")["OPTIONS"]["prepare_threshold"] == threshold


def test_a_prepare_threshold_that_is_not_a_number_is_refused():
    with pytest.raises(ValueError, match="prepare_threshold='often'"):
        parse_database_url("postgres://h/db?prepare_threshold=often")


def test_sqlite_url_is_in_wal_mode():
    assert "journal_mode=WAL" in parse_database_url("sqlite:////tmp/x.sqlite3")["OPTIONS"]["init_command"]


@pytest.mark.parametrize("url", ["mysql://u@h/db", "sqlite://", "postgres://host/"])
def test_unsupported_database_url_is_refused(url):
    with pytest.raises(ValueError, match="DATABASE_URL"):
        parse_database_url(url)
