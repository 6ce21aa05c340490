"""The admin's forms: choices instead of raw JSON, starting texts, and the item generation.

Each form only gathers and checks input; the rules live with the models (``Item.clean``,
``Study.clean``), the spec planner and ``generate``, so the admin and the spec files agree.
"""

from __future__ import annotations

import secrets

from django import forms

from evalsite.studies.generate import Design
from evalsite.studies.jobs import CHECK_SYSTEMS, card_answers, rated_synthesizers, validate_job
from evalsite.studies.models import EMOTION_CHOICES, Item, Sentence, Stimulus, Study, SynthesisJob, System
from evalsite.studies.spec import DEFAULT_CONSENT, LIMITS, practice_overlap_message
from evalsite.tasks import KINDS

CONDITION_CHOICES = Stimulus.Modality.choices


def kind_defaults() -> dict[str, str]:
    """Each task kind's starting instructions, which the study form offers (and swaps when the
    kind changes, until the text is edited)."""
    return {name: kind.instructions for name, kind in KINDS.items()}


def new_code(prefix: str) -> str:
    """A completion code nobody can guess, to replace with the platform's own where it has one."""
    return f"{prefix}-{secrets.token_hex(4).upper()}"


class StudyForm(forms.ModelForm):
    """A new study starts closed, with the standard consent, its kind's instructions and fresh codes."""

    class Meta:
        model = Study
        fields = [
            "slug", "title", "kind", "is_open", "ratings_per_item", "items_per_participant", "allow_replay",
            "reservation_timeout", "stopping_rule", "stopping_precision", "adaptive_assignment", "consent_text",
            "instructions", "platform", "completion_url", "code_completed", "code_failed_attention",
            "code_no_consent", "code_expired", "max_attention_failures",
        ]  # fmt: skip

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        if self.instance.pk is None and not self.is_bound:
            kind = self.initial.get("kind") or next(iter(KINDS))
            self.initial.setdefault("kind", kind)
            self.initial.setdefault("is_open", False)
            self.initial.setdefault("consent_text", DEFAULT_CONSENT)
            self.initial.setdefault("instructions", KINDS[kind].instructions)
            for field, prefix in (("code_completed", "DONE"), ("code_failed_attention", "ATTN")):
                self.initial.setdefault(field, new_code(prefix))
            self.initial.setdefault("code_no_consent", new_code("NOCON"))
        if "is_open" in self.fields:
            self.fields["is_open"].help_text = (
                "Participants can start only while this is ticked. A new study starts closed: "
                "generate its items, try it as a participant, then open it."
            )
        for name in ("code_completed", "code_failed_attention", "code_no_consent"):
            if name in self.fields:
                self.fields[
                    name
                ].help_text = (
                    "On Prolific, paste the code its study page gives for this outcome; elsewhere, keep this one."
                )


class SynthesisJobForm(forms.ModelForm):
    """Emotions and modalities as boxes to tick; trapping cards by the answer they ask for."""

    emotions = forms.MultipleChoiceField(
        choices=EMOTION_CHOICES, widget=forms.CheckboxSelectMultiple, required=False, initial=["neutral"]
    )
    modalities = forms.MultipleChoiceField(
        choices=CONDITION_CHOICES, widget=forms.CheckboxSelectMultiple, initial=["av"]
    )
    trap_answers = forms.MultipleChoiceField(
        label="trapping cards",
        choices=[],
        widget=forms.CheckboxSelectMultiple,
        required=False,
        help_text="Also make attention-check cards asking for these answers, in each modality.",
    )

    class Meta:
        model = SynthesisJob
        fields = ["system", "sentences", "emotions", "modalities", "trap_answers", "size"]

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.fields["trap_answers"].choices = [(a, a) for a in card_answers()]
        self.fields["system"].queryset = rated_synthesizers()
        self.fields["sentences"].required = False

    def clean(self):
        data = super().clean()
        sentences, emotions = data.get("sentences") or [], data.get("emotions") or []
        if not data.get("trap_answers") and not sentences:
            self.add_error("sentences", "choose the sentences to synthesize (or trapping cards to make)")
        if sentences and not emotions:
            self.add_error("emotions", "choose at least one emotion for the sentences")
        try:
            validate_job(emotions or ["neutral"], data.get("modalities") or [], data.get("size") or 0)
        except ValueError as error:
            raise forms.ValidationError(str(error)) from None
        return data


class ItemForm(forms.ModelForm):
    """An item of the study's inline: the expected answers picked from the kind's own.

    ``study_kind`` is set on a subclass made for each study (``item_form_for``): the inline's
    forms are made before their items know their study.
    """

    study_kind: str | None = None
    expected = forms.MultipleChoiceField(
        choices=[],
        required=False,
        widget=forms.CheckboxSelectMultiple,
        help_text="Gold and trap items: the answers that pass. A trap left blank takes its card's answer.",
    )

    class Meta:
        model = Item
        fields = ["role", "sentence", "emotion", "condition", "first", "second", "expected", "target_ratings"]

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        # (Before the study has a kind, every kind's answers: the model's rules then check them.)
        kind = KINDS.get(self.study_kind or "")
        answers = kind.all_canonical_answers() if kind else card_answers()
        self.fields["expected"].choices = [(a, a) for a in answers]

    def clean(self):
        data = super().clean()
        first, kind = data.get("first"), KINDS.get(self.study_kind or "")
        # A trapping card says what it asks for: left blank, its item expects that answer.
        blank_trap = data.get("role") == Item.Role.TRAP and not data.get("expected")
        blank_trap = blank_trap and first is not None and first.role == Stimulus.Role.TRAP
        if blank_trap and kind and (passing := kind.trap_expected(first.trap_answer)):
            data["expected"] = self.instance.expected = passing
        return data


class ItemFormSet(forms.BaseInlineFormSet):
    """The study's items together: a practice item may not show a clip the study rates (the rule
    ``spec.item_list_problems`` applies to spec files)."""

    def clean(self):
        super().clean()
        kept = [f for f in self.forms if getattr(f, "cleaned_data", None) and not f.cleaned_data.get("DELETE")]

        def shown(data) -> set[int]:
            return {s.pk for s in (data.get("first"), data.get("second")) if s is not None}

        rated = set().union(*(shown(f.cleaned_data) for f in kept if f.cleaned_data.get("role") == Item.Role.TEST))
        for form in kept:
            data = form.cleaned_data
            if data.get("role") == Item.Role.PRACTICE and shown(data) & rated:
                form.add_error("first", practice_overlap_message(data.get("first"), data.get("second")))


def item_form_for(study: Study | None) -> type[ItemForm]:
    return type("ItemForm", (ItemForm,), {"study_kind": study.kind if study is not None else None})


class GenerateItemsForm(forms.Form):
    """The factors crossed into a study's items, its checks, and the pay, for ``generate``."""

    systems = forms.ModelMultipleChoiceField(
        queryset=System.objects.none(), to_field_name="slug", widget=forms.CheckboxSelectMultiple
    )
    sentences = forms.ModelMultipleChoiceField(
        queryset=Sentence.objects.all(),
        to_field_name="key",
        widget=forms.CheckboxSelectMultiple(attrs={"class": "sentence-choices"}),
    )
    emotions = forms.MultipleChoiceField(choices=EMOTION_CHOICES, widget=forms.CheckboxSelectMultiple)
    conditions = forms.MultipleChoiceField(
        choices=CONDITION_CHOICES, widget=forms.CheckboxSelectMultiple, initial=["av"]
    )
    ratings_per_item = forms.IntegerField(min_value=1, max_value=LIMITS["ratings_per_item"])
    practice_sentence = forms.ModelChoiceField(
        queryset=Sentence.objects.all(),
        to_field_name="key",
        required=False,
        empty_label="no practice item",
        help_text="A sentence the study does not rate; its clip of the first system, emotion and condition.",
    )
    trapping_cards = forms.BooleanField(
        required=False, help_text="One attention-check card per condition, shown to every participant."
    )
    seconds_per_answer = forms.FloatField(min_value=0, max_value=600, initial=5)
    pay_per_hour = forms.DecimalField(min_value=0, max_digits=8, decimal_places=2, initial=9)
    platform_fee_percent = forms.DecimalField(
        min_value=0, max_value=200, max_digits=5, decimal_places=1, initial=0, label="Platform fee (%)"
    )

    def __init__(self, *args, study: Study, **kwargs):
        super().__init__(*args, **kwargs)
        self.study = study
        self.fields["systems"].queryset = System.objects.exclude(slug__in=CHECK_SYSTEMS)
        self.fields["ratings_per_item"].initial = study.ratings_per_item
        if study.platform == Study.Platform.PROLIFIC:
            self.fields["platform_fee_percent"].help_text = "Prolific's service fee: see its current pricing."
        if KINDS[study.kind].paired:
            self.fields["systems"].help_text = "Every pair of the chosen systems is compared."

    def design(self) -> Design:
        data = self.cleaned_data
        return Design(
            systems=[s.slug for s in data["systems"]],
            sentences=[s.key for s in data["sentences"]],
            emotions=list(data["emotions"]),
            conditions=list(data["conditions"]),
            ratings_per_item=data["ratings_per_item"],
            practice_sentence=data["practice_sentence"].key if data.get("practice_sentence") else "",
            trapping_cards=data["trapping_cards"],
            seconds_per_answer=data["seconds_per_answer"],
            pay_per_hour=float(data["pay_per_hour"]),
            platform_fee_percent=float(data["platform_fee_percent"]),
        )


class StimulusUploadForm(forms.ModelForm):
    """Adding a stimulus: the uploaded file is re-encoded as every stimulus is (normalise.py) and
    stored under an opaque name, or refused with ffmpeg's reason; nothing is left behind."""

    upload = forms.FileField(help_text="Any video or audio file ffmpeg reads; it is re-encoded on the way in.")

    class Meta:
        model = Stimulus
        fields = ["system", "sentence", "emotion", "modality", "role", "trap_answer"]

    def clean(self):
        import tempfile
        from pathlib import Path

        from evalsite.studies.normalise import SUFFIX, normalise
        from evalsite.studies.services import MEDIA_SUFFIXES

        data = super().clean()
        upload, modality = data.get("upload"), data.get("modality")
        if upload is None or not modality:
            return data
        suffix = Path(upload.name).suffix.lower()
        if suffix not in MEDIA_SUFFIXES:
            raise forms.ValidationError(
                {"upload": f"{suffix or 'no suffix'}: give one of {', '.join(sorted(MEDIA_SUFFIXES))}"}
            )
        self.scratch = tempfile.TemporaryDirectory(prefix="vtts-upload-")
        source = Path(self.scratch.name) / f"upload{suffix}"
        with open(source, "wb") as handle:
            for chunk in upload.chunks():
                handle.write(chunk)
        self.normalised = Path(self.scratch.name) / f"normalised{SUFFIX[modality]}"
        try:
            normalise(source, self.normalised, modality)
        except ValueError as error:
            self.scratch.cleanup()
            raise forms.ValidationError({"upload": str(error).replace("upload" + suffix, upload.name)}) from None
        finally:
            source.unlink(missing_ok=True)
        return data
