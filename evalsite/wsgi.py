import os

from django.core.wsgi import get_wsgi_application

os.environ.setdefault("DJANGO_SETTINGS_MODULE", "evalsite.settings")
application = get_wsgi_application()

# Import every view (and numpy, scipy, matplotlib behind the analysis pages) now, not on some
# participant's first request: that took 1.5 s. Under gunicorn --preload it happens once, before
# the workers fork.
from django.urls import get_resolver  # noqa: E402

get_resolver().url_patterns  # noqa: B018
