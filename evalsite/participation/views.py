"""The participant pages: one page per study, driven by the participant API."""

from __future__ import annotations

from django.shortcuts import get_object_or_404, render
from django.templatetags.static import static
from django.views.decorators.http import require_safe

from evalsite.participation.briefing import briefing
from evalsite.studies.links import GENERIC_PARAMETER, PROLIFIC_PARAMETERS
from evalsite.studies.models import Study
from evalsite.tasks import kind_of

# Spoken numbers for the sound check (festival's voice, static/participation/sound/).
SOUND_CHECK_DIGITS = (3, 5, 8)


def participant_from_query(query) -> tuple[str, dict]:
    """The participant's id and platform parameters from the entry URL's query string."""
    # (Cut to what the API takes, so that an over-long parameter cannot strand the participant.)
    platform = {name: query[name][:100] for name in PROLIFIC_PARAMETERS if query.get(name)}
    participant = query.get("PROLIFIC_PID") or query.get(GENERIC_PARAMETER) or ""
    return participant.strip()[:200], platform


@require_safe
def study_page(request, slug: str):
    """Consent, instructions (with what the study holds: ``briefing``), the tasks and the
    completion code."""
    study = get_object_or_404(Study, slug=slug)
    participant, platform = participant_from_query(request.GET)
    kind = kind_of(study)
    told = briefing(study)
    config = {
        "slug": study.slug,
        "participant": participant,
        "platform": platform,
        "task": kind.name,
        "allowReplay": study.allow_replay,
        # A study with sound starts with a sound check: a spoken number to pick out.
        "soundCheck": [
            {"digit": digit, "url": static(f"participation/sound/{digit}.m4a")} for digit in SOUND_CHECK_DIGITS
        ]
        if told.sound
        else [],
    }
    return render(
        request,
        "participation/study.html",
        {
            "study": study,
            "kind": kind,
            "config": config,
            "open": study.accepts(staff=request.user.is_staff),
            "briefing": told,
        },
    )
