"""Test settings: the site's own settings, served over plain HTTP as the test servers are."""

import os

os.environ.setdefault("DJANGO_HTTPS", "0")

from evalsite.settings import *  # noqa: F403

# The manifest needs collectstatic; the test servers find static files through the finders.
STORAGES = {**STORAGES, "staticfiles": {"BACKEND": "django.contrib.staticfiles.storage.StaticFilesStorage"}}  # noqa: F405

# Jobs run inline in tests; one test runs the real database worker in a child process.
TASKS = {"default": {"BACKEND": "django_tasks.backends.immediate.ImmediateBackend"}}

# Each test process keeps its cache in memory; tests/conftest.py empties it before every test.
CACHES = {"default": {"BACKEND": "django.core.cache.backends.locmem.LocMemCache"}}
