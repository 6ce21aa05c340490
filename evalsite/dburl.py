"""Turn a ``DATABASE_URL`` into a Django ``DATABASES`` entry.

Only the two back ends the site supports are understood: ``sqlite:///path`` and
``postgres://user:password@host:port/name`` (``postgresql://`` too). Anything else is refused
with a message naming the URL's scheme, so that a typo cannot silently fall back to SQLite.
"""

from __future__ import annotations

from pathlib import Path
from urllib.parse import parse_qsl, unquote, urlsplit

SQLITE_OPTIONS = {
    # WAL lets the participant pages read while a response is being written; IMMEDIATE makes
    # writers take the lock up front instead of failing with "database is locked" on upgrade.
    "init_command": "PRAGMA journal_mode=WAL; PRAGMA synchronous=NORMAL; PRAGMA busy_timeout=5000;",
    "transaction_mode": "IMMEDIATE",
}


def sqlite_config(path: Path) -> dict:
    """Return the settings for an SQLite file at ``path``, in WAL mode."""
    return {
        "ENGINE": "django.db.backends.sqlite3",
        "NAME": str(path),
        "OPTIONS": dict(SQLITE_OPTIONS),
    }


def parse_database_url(url: str) -> dict:
    """Return the ``DATABASES['default']`` dict for ``url``.

    Raises ``ValueError`` naming the scheme when it is not sqlite or postgres.
    """
    parts = urlsplit(url)
    scheme = parts.scheme.lower()
    if scheme == "sqlite":
        # sqlite:///relative/or/absolute — the path is everything after the authority.
        path = unquote(parts.path)
        if not path or path == "/":
            raise ValueError(f"DATABASE_URL={url!r} names no SQLite file (use sqlite:////abs/path.sqlite3)")
        return sqlite_config(Path(path[1:] if path.startswith("//") else path))
    if scheme in {"postgres", "postgresql", "pgsql"}:
        options = dict(parse_qsl(parts.query))
        # Django turns psycopg's prepared statements off (for transaction-mode poolers). Its own
        # queries are bound on the client and never prepared anyway; the participant API's hot
        # statements (participation/rows.py) are, once a connection has run one this many times,
        # unless the URL says prepare_threshold=none.
        threshold = options.pop("prepare_threshold", "5")
        if threshold.lower() in ("", "none"):
            options["prepare_threshold"] = None
        elif threshold.isdigit():
            options["prepare_threshold"] = int(threshold)
        else:
            raise ValueError(f"DATABASE_URL has prepare_threshold={threshold!r}: use a whole number or none")
        config = {
            # Django's back end with a health check that needs no round trip (its module says why).
            "ENGINE": "evalsite.core.postgresql",
            "NAME": unquote(parts.path.lstrip("/")),
            "USER": unquote(parts.username or ""),
            "PASSWORD": unquote(parts.password or ""),
            "HOST": unquote(parts.hostname or ""),
            "PORT": str(parts.port or ""),
            "CONN_MAX_AGE": int(options.pop("conn_max_age", 60)),
            "CONN_HEALTH_CHECKS": True,
            "OPTIONS": options,
        }
        if not config["NAME"]:
            raise ValueError(f"DATABASE_URL={url!r} names no database (postgres://user:pw@host:5432/NAME)")
        return config
    raise ValueError(f"DATABASE_URL scheme {scheme!r} is not supported: use sqlite:/// or postgres://")
