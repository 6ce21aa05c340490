"""Admin for researchers: systems, sentences, stimuli, studies and their items."""

from __future__ import annotations

from django.contrib import admin
from django.db.models import Count, Q, Sum
from django.http import HttpResponseRedirect
from django.urls import reverse
from django.utils.html import format_html

from evalsite.studies.forms import ItemFormSet, StimulusUploadForm, StudyForm, SynthesisJobForm, item_form_for
from evalsite.studies.models import Item, Sentence, Stimulus, Study, SynthesisJob, System


@admin.register(System)
class SystemAdmin(admin.ModelAdmin):
    list_display = ["slug", "name", "source", "n_stimuli"]
    list_filter = ["source"]
    search_fields = ["slug", "name"]

    def get_queryset(self, request):
        return super().get_queryset(request).annotate(stimulus_count=Count("stimuli"))

    @admin.display(description="stimuli", ordering="stimulus_count")
    def n_stimuli(self, obj):
        return obj.stimulus_count


@admin.register(Sentence)
class SentenceAdmin(admin.ModelAdmin):
    list_display = ["key", "text"]
    search_fields = ["key", "text"]
    actions = ["synthesize"]

    @admin.action(description="Synthesize stimuli: every synthesizer system, six emotions, video + audio")
    def synthesize(self, request, queryset):
        from evalsite.studies.jobs import rated_synthesizers, synthesis_job_create

        # (Not the attention checks' systems: their clips are cards and broken clips, made apart.)
        systems = rated_synthesizers()
        if not systems:
            self.message_user(request, "There is no synthesizer system; add one first.", level="error")
            return
        from synthesis import EMOTIONS

        jobs = [
            synthesis_job_create(system=system, sentences=list(queryset), emotions=list(EMOTIONS), modalities=["av"])
            for system in systems
        ]
        self.message_user(request, f"Queued {len(jobs)} synthesis job(s); their progress is under Synthesis jobs.")


@admin.register(SynthesisJob)
class SynthesisJobAdmin(admin.ModelAdmin):
    form = SynthesisJobForm
    list_display = ["pk", "system", "status", "progress", "created", "finished", "message"]
    list_filter = ["status", "system"]
    filter_horizontal = ["sentences"]
    readonly_fields = ["status", "total", "done", "message", "created", "finished", "progress"]

    def get_readonly_fields(self, request, obj=None):
        # A job is what it was queued as: to make other clips, add another job.
        if obj is None:
            return self.readonly_fields
        return [*self.readonly_fields, "system", "sentences", "emotions", "modalities", "trap_answers", "size"]

    @admin.display(description="progress")
    def progress(self, obj):
        percent = round(100 * obj.done / obj.total) if obj.total else 0
        return format_html('<progress value="{}" max="100"></progress> {} / {}', percent, obj.done, obj.total)

    def save_related(self, request, form, formsets, change):
        """A job added here is queued like one from the command or the sentence action."""
        super().save_related(request, form, formsets, change)
        if change:
            return
        from django.db import transaction

        from evalsite.studies.jobs import job_total, run_synthesis_job

        job = form.instance
        job.total = job_total(job.sentences.count(), job.emotions, job.modalities, job.trap_answers)
        job.save(update_fields=["total"])
        transaction.on_commit(lambda: run_synthesis_job.enqueue(job.pk))


@admin.register(Stimulus)
class StimulusAdmin(admin.ModelAdmin):
    list_display = ["__str__", "system", "sentence", "emotion", "modality", "role", "duration", "preview"]
    list_filter = ["system", "modality", "emotion", "role"]
    search_fields = ["public_id", "sentence__key", "sentence__text"]
    readonly_fields = ["public_id", "checksum", "duration", "width", "height", "created", "preview"]
    raw_id_fields = ["sentence"]

    def get_form(self, request, obj=None, **kwargs):
        if obj is None:
            kwargs["form"] = StimulusUploadForm
        return super().get_form(request, obj, **kwargs)

    def get_fields(self, request, obj=None):
        if obj is None:
            return ["upload", "system", "sentence", "emotion", "modality", "role", "trap_answer"]
        return super().get_fields(request, obj)

    def get_readonly_fields(self, request, obj=None):
        # A stored file is never replaced here: add a new stimulus instead.
        return self.readonly_fields if obj is None else [*self.readonly_fields, "file"]

    def save_model(self, request, obj, form, change):
        if change:
            return super().save_model(request, obj, form, change)
        from evalsite.studies.services import stimulus_create

        try:
            created = stimulus_create(
                path=form.normalised,
                system=obj.system,
                sentence=obj.sentence,
                emotion=obj.emotion,
                modality=obj.modality,
                role=obj.role,
                trap_answer=obj.trap_answer,
            )
        finally:
            form.scratch.cleanup()
        obj.__dict__.update(created.__dict__)  # the admin goes on with the stored row

    @admin.display(description="file")
    def preview(self, obj):
        if not obj.pk:
            return "-"
        return format_html('<a href="{}">play</a>', reverse("stimulus-media", args=[obj.public_id]))


class ItemInline(admin.TabularInline):
    model = Item
    formset = ItemFormSet
    extra = 0
    fields = ["role", "sentence", "emotion", "condition", "first", "second", "expected", "target_ratings", "complete"]
    readonly_fields = ["complete"]
    raw_id_fields = ["first", "second", "sentence"]
    show_change_link = True

    def get_formset(self, request, obj=None, **kwargs):
        kwargs["form"] = item_form_for(obj)  # expected answers among the study's kind's
        return super().get_formset(request, obj, **kwargs)

    @admin.display(description="complete ratings")
    def complete(self, obj):
        # The counter the participation services keep with every answer (answers of sessions
        # that failed their attention checks taken back), as the assignment of items reads it.
        return obj.complete_ratings if obj.pk else "-"


class DryRunFilter(admin.SimpleListFilter):
    """Studies by default; the design page's dry-run copies apart, on request."""

    title = "studies or dry runs"
    parameter_name = "dry_runs"

    def lookups(self, request, model_admin):
        return [("only", "dry runs"), ("all", "all")]

    def choices(self, changelist):
        # "studies" is the default (no parameter), as Django's "All" would otherwise be.
        yield {
            "selected": self.value() is None,
            "query_string": changelist.get_query_string(remove=[self.parameter_name]),
            "display": "studies",
        }
        for value, label in self.lookup_choices:
            yield {
                "selected": self.value() == value,
                "query_string": changelist.get_query_string({self.parameter_name: value}),
                "display": label,
            }

    def queryset(self, request, queryset):
        if self.value() == "only":
            return queryset.filter(dry_run_of__isnull=False)
        if self.value() == "all":
            return queryset
        return queryset.filter(dry_run_of__isnull=True)


@admin.register(Study)
class StudyAdmin(admin.ModelAdmin):
    form = StudyForm
    list_display = ["slug", "title", "kind", "is_open", "n_items", "ratings", "participants", "link"]
    list_filter = [DryRunFilter, "kind", "is_open", "platform"]
    search_fields = ["slug", "title"]
    inlines = [ItemInline]
    readonly_fields = ["stopped_at", "stopped_reason", "dry_run_of"]
    fieldsets = [
        (None, {"fields": ["slug", "title", "kind", "is_open", "dry_run_of"]}),
        (
            "Design",
            {"fields": ["ratings_per_item", "items_per_participant", "allow_replay", "reservation_timeout"]},
        ),
        (
            "Sequential stopping",
            {"fields": ["stopping_rule", "stopping_precision", "adaptive_assignment", "stopped_at", "stopped_reason"]},
        ),
        ("Texts", {"fields": ["consent_text", "instructions"]}),
        (
            "Crowd platform",
            {
                "fields": [
                    "platform",
                    "completion_url",
                    "code_completed",
                    "code_failed_attention",
                    "code_no_consent",
                    "code_expired",
                    "max_attention_failures",
                ]
            },
        ),
    ]

    def get_urls(self):
        from django.urls import path

        from evalsite.studies.admin_views import generate_items, try_study

        wrap = self.admin_site.admin_view
        return [
            path("<int:pk>/generate/", wrap(generate_items(self)), name="studies_study_generate"),
            path("<int:pk>/try/", wrap(try_study(self)), name="studies_study_try"),
            *super().get_urls(),
        ]

    def changeform_view(self, request, object_id=None, form_url="", extra_context=None):
        from evalsite.studies.forms import kind_defaults
        from evalsite.studies.links import participant_link

        extra = {"kind_defaults": kind_defaults(), **(extra_context or {})}
        study = self.get_object(request, object_id) if object_id else None
        if study is not None and study.dry_run_of_id is None:
            extra["participant_link"] = participant_link(study, request.build_absolute_uri("/"))
        return super().changeform_view(request, object_id, form_url, extra)

    def response_add(self, request, obj, post_url_continue=None):
        # A new study has no items yet: its next step is to generate them.
        if "_continue" not in request.POST and "_addanother" not in request.POST:
            self.message_user(request, f"Study {obj.slug!r} added, closed. Now choose what its items cross.")
            return HttpResponseRedirect(reverse("admin:studies_study_generate", args=[obj.pk]))
        return super().response_add(request, obj, post_url_continue)

    def get_queryset(self, request):
        return (
            super()
            .get_queryset(request)
            .annotate(
                item_count=Count("items", filter=Q(items__role=Item.Role.TEST), distinct=True),
                session_count=Count("sessions", distinct=True),
            )
        )

    @admin.display(description="items", ordering="item_count")
    def n_items(self, obj):
        return obj.item_count

    @admin.display(description="participants", ordering="session_count")
    def participants(self, obj):
        return obj.session_count

    @admin.display(description="complete ratings / target")
    def ratings(self, obj):
        totals = obj.items.filter(role=Item.Role.TEST).aggregate(
            done=Sum("complete_ratings"), target=Sum("target_ratings")
        )
        return f"{totals['done'] or 0} / {totals['target'] or 0}"

    @admin.display(description="links")
    def link(self, obj):
        return format_html(
            '<a href="{}">participant page</a> · <a href="{}">results</a> · <a href="{}">design</a>',
            reverse("study-page", args=[obj.slug]),
            reverse("results-page", args=[obj.slug]),
            reverse("design-page", args=[obj.slug]),
        )
