"""What participation tells the layers above it, without knowing them."""

from django.dispatch import Signal

# Sent once a session's completion is committed, with ``session``: the analysis checks the
# study's stopping rule then (evalsite/analysis/apps.py).
session_finished = Signal()
