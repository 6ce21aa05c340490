"""Django settings, all from environment variables (see docs/configuration.md).

Development needs none of them: the defaults give an SQLite database in WAL mode and media
under ``var/``, and a secret key generated once into ``var/secret_key``. Production sets
``DJANGO_SECRET_KEY``, ``DJANGO_DEBUG=0``, ``DJANGO_ALLOWED_HOSTS`` and ``DATABASE_URL``;
``manage.py check --deploy`` is then clean.
"""

from __future__ import annotations

import os
import secrets
from pathlib import Path

from django.core.exceptions import ImproperlyConfigured

from evalsite.dburl import parse_database_url, sqlite_config

BASE_DIR = Path(__file__).resolve().parent.parent
VAR_DIR = Path(os.environ.get("EVALSITE_VAR_DIR", BASE_DIR / "var"))


def env_bool(name: str, default: bool) -> bool:
    value = os.environ.get(name)
    if value is None or value == "":
        return default
    if value.lower() in {"1", "true", "yes", "on"}:
        return True
    if value.lower() in {"0", "false", "no", "off"}:
        return False
    raise ValueError(f"{name}={value!r} is not a boolean: use 1 or 0")


def env_list(name: str, default: list[str]) -> list[str]:
    value = os.environ.get(name)
    if not value:
        return default
    return [item.strip() for item in value.split(",") if item.strip()]


def local_secret_key(path: Path) -> str:
    """Read, or create once with mode 0600, a secret key kept beside the local database."""
    if path.exists():
        return path.read_text().strip()
    path.parent.mkdir(parents=True, exist_ok=True)
    key = secrets.token_urlsafe(50)
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    with os.fdopen(fd, "w") as handle:
        handle.write(key)
    return key


DEBUG = env_bool("DJANGO_DEBUG", False)
SECRET_KEY = os.environ.get("DJANGO_SECRET_KEY") or local_secret_key(VAR_DIR / "secret_key")
ALLOWED_HOSTS = env_list("DJANGO_ALLOWED_HOSTS", ["127.0.0.1", "localhost", "[::1]"])
CSRF_TRUSTED_ORIGINS = env_list("DJANGO_CSRF_TRUSTED_ORIGINS", [])

# Behind TLS (the production default) every cookie is secure and HTTP is redirected. The local
# demo serves plain HTTP on loopback and turns this off with DJANGO_HTTPS=0.
HTTPS = env_bool("DJANGO_HTTPS", not DEBUG)
SECURE_SSL_REDIRECT = HTTPS
SESSION_COOKIE_SECURE = HTTPS
CSRF_COOKIE_SECURE = HTTPS
SECURE_HSTS_SECONDS = int(os.environ.get("DJANGO_HSTS_SECONDS", 31536000 if HTTPS else 0))
SECURE_HSTS_INCLUDE_SUBDOMAINS = HTTPS
SECURE_HSTS_PRELOAD = HTTPS
SECURE_PROXY_SSL_HEADER = ("HTTP_X_FORWARDED_PROTO", "https") if HTTPS else None
SECURE_REFERRER_POLICY = "same-origin"
SECURE_CONTENT_TYPE_NOSNIFF = True
SECURE_CROSS_ORIGIN_OPENER_POLICY = "same-origin"
X_FRAME_OPTIONS = "DENY"
# /healthz answers load balancers over plain HTTP inside the deployment.
SECURE_REDIRECT_EXEMPT = [r"^healthz$"]

INSTALLED_APPS = [
    "django.contrib.admin",
    "django.contrib.auth",
    "django.contrib.contenttypes",
    "django.contrib.sessions",
    "django.contrib.messages",
    "whitenoise.runserver_nostatic",
    "django.contrib.staticfiles",
    "axes",
    "django_tasks",
    "django_tasks_db",
    "evalsite.core",
    "evalsite.tasks",
    "evalsite.studies",
    "evalsite.participation",
    "evalsite.analysis",
    "evalsite.demo",
]

# The task kinds studies can be of, one module each (docs/architecture.md: adding a kind).
EVALSITE_TASK_KINDS = ["evalsite.tasks.preference", "evalsite.tasks.realism", "evalsite.tasks.emotion"]

MIDDLEWARE = [
    "django.middleware.security.SecurityMiddleware",
    "whitenoise.middleware.WhiteNoiseMiddleware",
    "django.contrib.sessions.middleware.SessionMiddleware",
    "django.middleware.common.CommonMiddleware",
    "django.middleware.csrf.CsrfViewMiddleware",
    "django.contrib.auth.middleware.AuthenticationMiddleware",
    "django.contrib.messages.middleware.MessageMiddleware",
    "django.middleware.clickjacking.XFrameOptionsMiddleware",
    "evalsite.core.middleware.ApiErrorMiddleware",
    "evalsite.core.middleware.SecurityHeadersMiddleware",
    # Last, as django-axes asks: it turns a locked-out login into its 429 page.
    "axes.middleware.AxesMiddleware",
]

# Password guessing on the admin login: five failures for one username from one address lock that
# pair out for 15 minutes (django-axes; attempts are rows in the database, shared by all workers).
AUTHENTICATION_BACKENDS = ["axes.backends.AxesStandaloneBackend", "django.contrib.auth.backends.ModelBackend"]
AXES_FAILURE_LIMIT = int(os.environ.get("EVALSITE_LOGIN_FAILURE_LIMIT", 5))


# Session starts (participation/ratelimit.py): "N/SECONDS", or "0" for no limit. Per address: a
# participant starts once and resumes a few times; a lab or campus behind one address starts
# more. Per study: far above Prolific's launch rate for a study of thousands (docs/reliability.md).
def _rate_limit(name: str, default: str) -> tuple[int, int] | None:
    """``"30/60"`` -> (30, 60): at most 30 in any fixed 60-second window; ``"0"`` -> None."""
    text = os.environ.get(name, default).strip()
    if text in ("0", ""):
        return None
    count, _, seconds = text.partition("/")
    try:
        limit = (int(count), int(seconds or 60))
    except ValueError:
        limit = (0, 0)
    if min(limit) < 1:
        raise ImproperlyConfigured(f"{name}={text!r}: give N/SECONDS with both at least 1, or 0 for no limit")
    return limit


def _positive_whole(name: str, default: str) -> int:
    text = os.environ.get(name, default).strip()
    if not text.isdigit() or int(text) < 1:
        raise ImproperlyConfigured(f"{name}={text!r}: give a whole number, at least 1")
    return int(text)


EVALSITE_STARTS_PER_ADDRESS = _rate_limit("EVALSITE_STARTS_PER_ADDRESS", "30/60")
EVALSITE_STARTS_PER_STUDY = _rate_limit("EVALSITE_STARTS_PER_STUDY", "600/60")
# A session's places are provisional until it loads its first item: they lapse after this many
# seconds (the page loads it at once), and a study holds at most this many such sessions at a
# time, so that a burst of scripted starts cannot take a study's places (429 beyond it).
EVALSITE_PROVISIONAL_RESERVATION = _positive_whole("EVALSITE_PROVISIONAL_RESERVATION", "60")
EVALSITE_PROVISIONAL_SESSIONS_PER_STUDY = _positive_whole("EVALSITE_PROVISIONAL_SESSIONS_PER_STUDY", "200")
# Behind a reverse proxy, the header holding the client's address (e.g. HTTP_X_FORWARDED_FOR).
EVALSITE_CLIENT_ADDRESS_HEADER = os.environ.get("EVALSITE_CLIENT_ADDRESS_HEADER", "")
AXES_COOLOFF_TIME = 0.25  # hours
AXES_LOCKOUT_PARAMETERS = [["username", "ip_address"]]
AXES_RESET_ON_SUCCESS = True
AXES_VERBOSE = False

# A Content Security Policy: everything from this site only; no inline script anywhere (the pages
# pass their data in JSON blocks and load their scripts as files). Inline style attributes remain
# allowed because the Django admin uses them.
CONTENT_SECURITY_POLICY = (
    "default-src 'self'; script-src 'self'; style-src 'self' 'unsafe-inline'; img-src 'self' data:; "
    "media-src 'self'; object-src 'none'; base-uri 'self'; form-action 'self'; frame-ancestors 'none'"
)
PERMISSIONS_POLICY = "camera=(), microphone=(), geolocation=(), payment=(), usb=()"
# Browsers need no more than this to play the clips; the API refuses larger bodies itself.
DATA_UPLOAD_MAX_MEMORY_SIZE = 2 * 1024 * 1024

# Background jobs (stimulus synthesis) are rows in the database; `manage.py db_worker` runs them
# (make demo and make serve start one).
TASKS = {"default": {"BACKEND": "django_tasks_db.DatabaseBackend"}}
# Computed study results (evalsite/analysis/cache.py): files under var/, shared by every worker
# process of the site and by the job worker that recomputes them.
CACHES = {
    "default": {
        "BACKEND": "django.core.cache.backends.filebased.FileBasedCache",
        "LOCATION": str(VAR_DIR / "cache"),
        "TIMEOUT": 30 * 24 * 3600,
        "OPTIONS": {"MAX_ENTRIES": 2000},
    }
}

ROOT_URLCONF = "evalsite.urls"
WSGI_APPLICATION = "evalsite.wsgi.application"

TEMPLATES = [
    {
        "BACKEND": "django.template.backends.django.DjangoTemplates",
        "DIRS": [BASE_DIR / "evalsite" / "templates"],
        "APP_DIRS": True,
        "OPTIONS": {
            "context_processors": [
                "django.template.context_processors.request",
                "django.contrib.auth.context_processors.auth",
                "django.contrib.messages.context_processors.messages",
            ],
        },
    },
]

_database_url = os.environ.get("DATABASE_URL")
DATABASES = {"default": parse_database_url(_database_url) if _database_url else sqlite_config(VAR_DIR / "db.sqlite3")}
DEFAULT_AUTO_FIELD = "django.db.models.BigAutoField"

AUTH_PASSWORD_VALIDATORS = [
    {"NAME": "django.contrib.auth.password_validation.UserAttributeSimilarityValidator"},
    {"NAME": "django.contrib.auth.password_validation.MinimumLengthValidator"},
    {"NAME": "django.contrib.auth.password_validation.CommonPasswordValidator"},
    {"NAME": "django.contrib.auth.password_validation.NumericPasswordValidator"},
]

LANGUAGE_CODE = "en-us"
TIME_ZONE = "UTC"
USE_I18N = True
USE_TZ = True

STATIC_URL = "static/"
STATIC_ROOT = VAR_DIR / "static"
MEDIA_URL = "media/"
MEDIA_ROOT = Path(os.environ.get("DJANGO_MEDIA_ROOT", VAR_DIR / "media"))
STORAGES = {
    "default": {"BACKEND": "django.core.files.storage.FileSystemStorage"},
    "staticfiles": {
        "BACKEND": (
            "django.contrib.staticfiles.storage.StaticFilesStorage"
            if DEBUG
            else "whitenoise.storage.CompressedManifestStaticFilesStorage"
        )
    },
}

LOGGING = {
    "version": 1,
    "disable_existing_loggers": False,
    "handlers": {"console": {"class": "logging.StreamHandler"}},
    "root": {"handlers": ["console"], "level": os.environ.get("DJANGO_LOG_LEVEL", "INFO")},
}
