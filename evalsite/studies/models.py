"""What a study is made of: systems, sentences, stimuli, and studies with their items.

Nothing here decides anything; writes live in ``services``, reads in ``selectors``.
"""

from __future__ import annotations

import secrets

from django.db import models

from evalsite.tasks import kind_choices
from synthesis import EMOTIONS

EMOTION_CHOICES = [(name, name) for name in EMOTIONS]


def opaque_id() -> str:
    """A random identifier for anything a participant can see (stimulus URLs, file names)."""
    return secrets.token_hex(16)


class System(models.Model):
    """A producer of stimuli: an AAM variant, original footage, another group's published samples."""

    class Source(models.TextChoices):
        SYNTHESIZER = "synthesizer", "embedded synthesizer"
        ORIGINAL = "original", "original footage"
        EXTERNAL = "external", "external (imported files)"

    slug = models.SlugField(unique=True, help_text="Short name used in study specs, e.g. 'full' or 'original'.")
    name = models.CharField(max_length=200)
    source = models.CharField(max_length=20, choices=Source.choices, default=Source.EXTERNAL)
    description = models.TextField(blank=True)
    voice = models.CharField(
        max_length=500, blank=True, help_text="For synthesizer systems: the voice directory (blank: the default voice)."
    )

    class Meta:
        ordering = ["slug"]

    def __str__(self) -> str:
        return self.slug


class Sentence(models.Model):
    """A sentence that stimuli say; ``key`` is its stable name in specs and manifests."""

    key = models.SlugField(unique=True)
    text = models.TextField()

    class Meta:
        ordering = ["key"]

    def __str__(self) -> str:
        return self.key


class Stimulus(models.Model):
    """One media file shown to participants. Its file name and URL carry only ``public_id``."""

    class Modality(models.TextChoices):
        AUDIOVISUAL = "av", "video + audio"
        VIDEO = "video", "video only"
        AUDIO = "audio", "audio only"

    class Role(models.TextChoices):
        TEST = "test", "test"
        BROKEN = "broken", "deliberately broken (gold items)"
        TRAP = "trap", "trapping card"

    public_id = models.CharField(max_length=32, unique=True, default=opaque_id, editable=False)
    file = models.FileField(upload_to="stimuli/", max_length=300)
    system = models.ForeignKey(System, on_delete=models.PROTECT, related_name="stimuli")
    sentence = models.ForeignKey(Sentence, on_delete=models.PROTECT, related_name="stimuli", null=True, blank=True)
    emotion = models.CharField(max_length=20, choices=EMOTION_CHOICES, blank=True)
    modality = models.CharField(max_length=10, choices=Modality.choices, default=Modality.AUDIOVISUAL)
    role = models.CharField(max_length=10, choices=Role.choices, default=Role.TEST)
    trap_answer = models.CharField(
        max_length=40, blank=True, help_text="For trapping cards: the answer the card asks for."
    )
    duration = models.FloatField(help_text="Seconds.")
    width = models.PositiveIntegerField(null=True, blank=True)
    height = models.PositiveIntegerField(null=True, blank=True)
    checksum = models.CharField(max_length=64, help_text="SHA-256 of the file.")
    created = models.DateTimeField(auto_now_add=True)

    class Meta:
        ordering = ["system", "sentence", "emotion", "modality"]
        verbose_name_plural = "stimuli"
        indexes = [models.Index(fields=["system", "sentence", "emotion", "modality"])]

    def __str__(self) -> str:
        parts = [self.system.slug, self.sentence.key if self.sentence else "-", self.emotion or "-", self.modality]
        if self.role != self.Role.TEST:
            parts.append(self.role)
        return "/".join(parts)

    @property
    def media(self) -> str:
        return "audio" if self.modality == self.Modality.AUDIO else "video"


class Study(models.Model):
    """A study of one task kind, with its settings, texts and completion codes."""

    class Platform(models.TextChoices):
        PROLIFIC = "prolific", "Prolific"
        GENERIC = "generic", "other (link + completion code)"

    class Stopping(models.TextChoices):
        NONE = "none", "never: until every item has its ratings"
        DECIDED = "decided", "when every comparison is decided"
        PRECISION = "precision", "when every interval is that narrow"

    slug = models.SlugField(unique=True)
    title = models.CharField(max_length=200)
    # The registered task kinds (evalsite/tasks), read when asked, so that a kind added by a module
    # needs no migration.
    kind = models.CharField(max_length=20, choices=kind_choices)
    is_open = models.BooleanField(default=True, help_text="Closed studies accept no new participants.")
    platform = models.CharField(max_length=20, choices=Platform.choices, default=Platform.PROLIFIC)
    ratings_per_item = models.PositiveIntegerField(default=10)
    items_per_participant = models.PositiveIntegerField(default=20)
    allow_replay = models.BooleanField(default=True)
    reservation_timeout = models.PositiveIntegerField(
        default=1800, help_text="Seconds an unanswered item stays reserved for a participant."
    )
    max_attention_failures = models.PositiveIntegerField(
        default=0, help_text="Attention-check items a participant may get wrong and still count as completed."
    )
    consent_text = models.TextField()
    instructions = models.TextField()
    completion_url = models.CharField(
        max_length=500,
        blank=True,
        help_text="Where finished participants go; '{code}' is replaced by the completion code. "
        "Blank for Prolific means https://app.prolific.com/submissions/complete?cc={code}.",
    )
    code_completed = models.CharField(max_length=40)
    code_failed_attention = models.CharField(max_length=40)
    code_no_consent = models.CharField(max_length=40)
    code_expired = models.CharField(
        max_length=40,
        blank=True,
        help_text="For a participant whose places all went to others while they were away, having "
        "answered nothing. Blank: the no-consent code (on Prolific, the participant returns the study).",
    )
    # Sequential stopping (docs/results-format.md): the analysis' anytime-valid confidence
    # sequences are checked as participants finish; the study closes itself once the rule holds.
    stopping_rule = models.CharField(max_length=10, choices=Stopping.choices, default=Stopping.NONE)
    stopping_precision = models.FloatField(
        null=True,
        blank=True,
        help_text="For 'that narrow': the largest half-width (a share or a rate; score points for realism).",
    )
    adaptive_assignment = models.BooleanField(
        default=False, help_text="Send new participants only to the items whose question is not yet decided."
    )
    stopped_at = models.DateTimeField(null=True, blank=True, editable=False)
    stopped_reason = models.TextField(blank=True, editable=False)
    settled_items = models.JSONField(default=list, blank=True, editable=False)
    # A copy of a study (the design page's dry run, or the admin's "try as participant") never
    # takes participants, whatever is_open says, and the admin lists it apart from real studies.
    dry_run_of = models.ForeignKey(
        "self", null=True, blank=True, editable=False, on_delete=models.CASCADE, related_name="dry_runs"
    )

    class CopyPurpose(models.TextChoices):
        DRY_RUN = "dry run", "dry run (simulated raters)"
        TRY = "try", "tried by staff as a participant"

    # What a copy (dry_run_of set) is for: who may start a session in it.
    copy_purpose = models.CharField(max_length=10, choices=CopyPurpose.choices, blank=True, editable=False)
    created = models.DateTimeField(auto_now_add=True)

    class Meta:
        ordering = ["slug"]
        verbose_name_plural = "studies"

    def __str__(self) -> str:
        return self.slug

    def clean(self):
        from django.core.exceptions import ValidationError

        from evalsite.tasks import KINDS

        problem = stopping_problem(self.kind, self.stopping_rule, self.stopping_precision, KINDS)
        if problem:
            raise ValidationError({problem[0]: problem[1]})
        if self.dry_run_of_id and self.is_open:
            raise ValidationError({"is_open": "a dry run's copy holds simulated raters only and cannot be opened"})
        # The spec files' rules (spec.py), for a study set up or edited in the admin.
        from evalsite.studies.spec import LIMITS, completion_url_problem

        problems = {
            name: f"at most {most:,}"
            for name, most in LIMITS.items()
            if isinstance(getattr(self, name), int) and getattr(self, name) > most
        }
        if url_problem := completion_url_problem(self.completion_url, self.platform):
            problems["completion_url"] = url_problem.replace("'completion_url' ", "")
        if problems:
            raise ValidationError(problems)

    @property
    def accepts_participants(self) -> bool:
        return self.is_open and self.dry_run_of_id is None

    def accepts(self, *, simulated: bool = False, staff: bool = False) -> bool:
        """Whether a session may start: in an open study; in a dry run's copy for its simulated
        raters only, and in a try copy for staff only, whatever ``is_open`` says."""
        if self.dry_run_of_id is None:
            return self.is_open
        return simulated if self.copy_purpose == self.CopyPurpose.DRY_RUN else staff


def stopping_problem(kind: str, rule: str, precision, kinds) -> tuple[str, str] | None:
    """(field, message) of what is wrong with a stopping rule, or None: one rule for the spec files
    and the admin."""
    if rule not in Study.Stopping.values:
        return "stopping_rule", f"rule {rule!r} is not one of {', '.join(Study.Stopping.values)}"
    if rule != Study.Stopping.NONE and kind in kinds and rule not in kinds[kind].stopping_rules:
        return "stopping_rule", f"a {kind} study cannot stop {rule!r}"
    valid_precision = isinstance(precision, int | float) and not isinstance(precision, bool) and 0 < precision < 4
    if rule == Study.Stopping.PRECISION and not valid_precision:
        return "stopping_precision", f"give the half-width to reach, a number above 0, not {precision!r}"
    return None


class Item(models.Model):
    """One thing to rate: a pair (preference) or one stimulus (realism, emotion).

    ``role`` separates the rated items from the practice item and the attention checks (gold and
    trapping items), which are shown to every participant and never analysed as data.
    """

    class Role(models.TextChoices):
        TEST = "test", "test"
        PRACTICE = "practice", "practice"
        GOLD = "gold", "gold (known answer)"
        TRAP = "trap", "trapping card"

    study = models.ForeignKey(Study, on_delete=models.CASCADE, related_name="items")
    role = models.CharField(max_length=10, choices=Role.choices, default=Role.TEST)
    sentence = models.ForeignKey(Sentence, on_delete=models.PROTECT, null=True, blank=True)
    emotion = models.CharField(max_length=20, choices=EMOTION_CHOICES, blank=True, help_text="The true emotion.")
    condition = models.CharField(
        max_length=10, choices=Stimulus.Modality.choices, default=Stimulus.Modality.AUDIOVISUAL
    )
    first = models.ForeignKey(Stimulus, on_delete=models.PROTECT, related_name="+")
    second = models.ForeignKey(
        Stimulus, on_delete=models.PROTECT, related_name="+", null=True, blank=True, help_text="Preference only."
    )
    expected = models.JSONField(
        default=list, blank=True, help_text="Attention checks: the answers that pass, in the kind's canonical terms."
    )
    target_ratings = models.PositiveIntegerField()
    # Counters kept by the participation services in the same transaction as each answer (and
    # taken back when a session fails its attention checks), so that assigning items to a new
    # participant reads one row per item instead of counting every response.
    complete_ratings = models.PositiveIntegerField(default=0, editable=False)
    complete_swapped = models.PositiveIntegerField(
        default=0, editable=False, help_text="Of the complete ratings, those shown in swapped order."
    )

    class Meta:
        ordering = ["study", "id"]

    def __str__(self) -> str:
        label = str(self.first) if self.second is None else f"{self.first} vs {self.second}"
        return f"{self.study.slug}#{self.pk} {label}"

    def clean(self):
        """The kind's item rules (``TaskKind.item_problems``), as a spec's items are checked."""
        from django.core.exceptions import ObjectDoesNotExist, ValidationError

        from evalsite.tasks import KINDS

        try:
            kind = KINDS.get(self.study.kind)  # (an inline's item has its unsaved study)
        except ObjectDoesNotExist:
            return
        if kind is None:
            return
        problems = kind.item_problems(
            role=self.role,
            first=self.first if self.first_id else None,
            second=self.second if self.second_id else None,
            emotion=self.emotion,
            expected=self.expected,
        )
        if problems:
            raise ValidationError(problems)

    @property
    def is_attention_check(self) -> bool:
        return self.role in (self.Role.GOLD, self.Role.TRAP)


class SynthesisJob(models.Model):
    """Stimuli to render with the embedded synthesizer, run by the background worker.

    The worker updates ``done`` as it goes, so the admin shows the job's progress.
    """

    class Status(models.TextChoices):
        QUEUED = "queued", "queued"
        RUNNING = "running", "running"
        DONE = "done", "done"
        FAILED = "failed", "failed"

    system = models.ForeignKey(System, on_delete=models.PROTECT, limit_choices_to={"source": System.Source.SYNTHESIZER})
    sentences = models.ManyToManyField(Sentence)
    emotions = models.JSONField(default=list, help_text='Emotion names, e.g. ["happy", "sad"].')
    modalities = models.JSONField(default=list, help_text='Any of "av", "video", "audio".')
    trap_answers = models.JSONField(
        default=list,
        blank=True,
        help_text="Trapping cards to make as well, in each modality: the answers they ask for "
        "(system 'attention-cards').",
    )
    size = models.PositiveIntegerField(default=256, help_text="Frame size in pixels.")
    status = models.CharField(max_length=10, choices=Status.choices, default=Status.QUEUED)
    total = models.PositiveIntegerField(default=0)
    done = models.PositiveIntegerField(default=0)
    message = models.TextField(blank=True)
    created = models.DateTimeField(auto_now_add=True)
    finished = models.DateTimeField(null=True, blank=True)

    class Meta:
        ordering = ["-created"]

    def __str__(self) -> str:
        return f"synthesis job {self.pk} ({self.system.slug})"
