"""The study admin's own pages: generating a study's items, and trying a study as a participant.

Thin views: the form gathers the design, ``generate`` plans and writes the items, and
``services.study_copy`` makes the copy a staff member tries.
"""

from __future__ import annotations

from django.contrib import messages
from django.http import HttpResponseNotAllowed, HttpResponseRedirect
from django.shortcuts import get_object_or_404
from django.template.response import TemplateResponse
from django.urls import reverse

from evalsite.studies.forms import GenerateItemsForm
from evalsite.studies.generate import plan_generation
from evalsite.studies.models import Study
from evalsite.tasks import KINDS


def generate_items(model_admin):
    """The "Generate items" page of a study: preview the design's counts and cost, then make the
    items (replacing the study's, as long as nobody has taken part)."""

    def view(request, pk: int):
        from evalsite.studies.generate import items_replace
        from evalsite.studies.jobs import rated_synthesizers, synthesis_job_create

        study = get_object_or_404(Study, pk=pk)
        if not model_admin.has_change_permission(request, study):
            return HttpResponseRedirect(reverse("admin:index"))
        form = GenerateItemsForm(request.POST or None, study=study)
        generation = None
        if request.method == "POST" and form.is_valid():
            design = form.design()
            generation = plan_generation(study, design)
            if "_cards" in request.POST and generation.missing_cards:
                voice = rated_synthesizers().first()
                if voice is None:
                    messages.error(request, "There is no synthesizer system to speak the cards: add one first.")
                else:
                    answers = sorted({answer for answer, _ in generation.missing_cards})
                    modalities = sorted({modality for _, modality in generation.missing_cards})
                    job = synthesis_job_create(system=voice, sentences=[], emotions=[], modalities=modalities,
                                               trap_answers=answers)  # fmt: skip
                    messages.info(request, f"Queued {job}: the cards appear under Stimuli when it is done.")
            elif "_generate" in request.POST and not generation.problems:
                try:
                    made = items_replace(study, generation, design.ratings_per_item)
                except ValueError as error:
                    messages.error(request, str(error))
                else:
                    messages.success(
                        request,
                        f"{made} item{'' if made == 1 else 's'} made for {study.slug!r}. Try it as a "
                        "participant, then tick 'is open' to let participants in.",
                    )
                    return HttpResponseRedirect(reverse("admin:studies_study_change", args=[study.pk]))
        context = {
            **model_admin.admin_site.each_context(request),
            "opts": Study._meta,
            "original": study,
            "title": f"Generate the items of {study.slug}",
            "form": form,
            "generation": generation,
            "paired": KINDS[study.kind].paired,
            "has_sessions": study.sessions.exists(),
            "existing_items": study.items.count(),
        }
        return TemplateResponse(request, "admin/studies/study/generate.html", context)

    return view


def try_study(model_admin):
    """POST: a fresh try copy of the study, and its participant page, as this staff member."""

    def view(request, pk: int):
        from evalsite.studies.links import try_link
        from evalsite.studies.services import study_copy

        if request.method != "POST":
            return HttpResponseNotAllowed(["POST"])
        study = get_object_or_404(Study, pk=pk)
        if not model_admin.has_change_permission(request, study):
            return HttpResponseRedirect(reverse("admin:index"))
        if not study.items.exists():
            messages.error(request, f"Study {study.slug!r} has no items to try: generate them first.")
            return HttpResponseRedirect(reverse("admin:studies_study_change", args=[study.pk]))
        copy = study_copy(study, purpose=Study.CopyPurpose.TRY)
        return HttpResponseRedirect(try_link(copy, f"try-{request.user.get_username()}"))

    return view
