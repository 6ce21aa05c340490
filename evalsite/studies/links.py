"""The address participants enter a study by, with the crowd platform's parameters.

The participant page (participation/views.py) reads the same names back, so this is the one
place that knows them.
"""

from __future__ import annotations

from django.urls import reverse

from evalsite.studies.models import Study

# Prolific fills these placeholders in the study link it gives each participant.
PROLIFIC_PARAMETERS = ("PROLIFIC_PID", "STUDY_ID", "SESSION_ID")
# Elsewhere the participant's id comes in one parameter; the platform's own placeholder for it
# replaces PARTICIPANT_ID (e.g. a worker id macro).
GENERIC_PARAMETER = "participant"


def participant_link(study: Study, base_url: str) -> str:
    """The link to give ``study``'s platform, its placeholders left for the platform to fill.

    base_url: the site's address as participants reach it, e.g. ``https://host``.
    """
    page = base_url.rstrip("/") + reverse("study-page", args=[study.slug])
    if study.platform == Study.Platform.PROLIFIC:
        return page + "?" + "&".join(f"{name}={{{{%{name}%}}}}" for name in PROLIFIC_PARAMETERS)
    return f"{page}?{GENERIC_PARAMETER}=PARTICIPANT_ID"


def try_link(copy: Study, participant: str) -> str:
    """The participant page of a try copy (``services.study_copy``), as ``participant``."""
    return reverse("study-page", args=[copy.slug]) + f"?{GENERIC_PARAMETER}={participant}"
