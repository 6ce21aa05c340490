"""A participant's session, the items assigned to it, its responses and playback events."""

from __future__ import annotations

import secrets

from django.db import models

from evalsite.participation.rules import pending_q
from evalsite.studies.models import Item, Study


def session_token() -> str:
    """An unguessable session token (256 bits)."""
    return secrets.token_urlsafe(32)


class Session(models.Model):
    """One participant taking one study. ``participant_id`` is unique per study: no second go."""

    class Status(models.TextChoices):
        ACTIVE = "active", "in progress"
        COMPLETED = "completed", "completed"
        FAILED_ATTENTION = "failed_attention", "failed attention checks"
        NO_CONSENT = "no_consent", "declined consent"
        EXPIRED = "expired", "places given to others while away, nothing answered"

    study = models.ForeignKey(Study, on_delete=models.PROTECT, related_name="sessions")
    token = models.CharField(max_length=64, unique=True, default=session_token, editable=False)
    participant_id = models.CharField(max_length=200)
    platform = models.JSONField(default=dict, blank=True, help_text="Platform parameters (Prolific's IDs).")
    status = models.CharField(max_length=20, choices=Status.choices, default=Status.ACTIVE)
    seed = models.BigIntegerField(help_text="Seeds this participant's item order.")
    user_agent = models.CharField(max_length=400, blank=True)
    browser_key_hash = models.CharField(
        max_length=64, blank=True, editable=False, help_text="SHA-256 of the starting browser's key (resume.py)."
    )
    started = models.DateTimeField()
    last_seen = models.DateTimeField()
    # When the session was first shown an item. Until then its reservations are provisional:
    # they lapse after EVALSITE_PROVISIONAL_RESERVATION seconds, so that starts which never load
    # an item (a script filling a study) hold places briefly, not for the whole time-out.
    first_served = models.DateTimeField(null=True, blank=True)
    finished = models.DateTimeField(null=True, blank=True)

    class Meta:
        ordering = ["study", "started"]
        constraints = [models.UniqueConstraint(fields=["study", "participant_id"], name="one_session_per_participant")]
        # Every session start counts the live sessions' reservations (assignment.item_fills).
        indexes = [
            models.Index(fields=["study", "last_seen"], condition=models.Q(status="active"), name="live_session")
        ]

    def __str__(self) -> str:
        return f"{self.study.slug}: {self.participant_id}"

    @property
    def is_active(self) -> bool:
        return self.status == self.Status.ACTIVE


class Assignment(models.Model):
    """An item given to a session, at a position in its order, in a screen order.

    An assignment without a response is a *reservation*: it holds a place in the item's quota
    while its session is live (seen within the study's reservation time-out). Only answered
    assignments count as ratings.
    """

    session = models.ForeignKey(Session, on_delete=models.CASCADE, related_name="assignments")
    item = models.ForeignKey(Item, on_delete=models.PROTECT, related_name="assignments")
    position = models.PositiveIntegerField()
    swapped = models.BooleanField(default=False, help_text="Preference: the item's second stimulus is on the left.")
    served = models.DateTimeField(null=True, blank=True, help_text="When the item was first sent to the browser.")
    answered = models.DateTimeField(null=True, blank=True)
    withdrawn = models.BooleanField(
        default=False, help_text="Given to someone else after the reservation expired; not shown any more."
    )

    class Meta:
        ordering = ["session", "position"]
        constraints = [
            models.UniqueConstraint(fields=["session", "item"], name="one_assignment_per_item"),
            models.UniqueConstraint(fields=["session", "position"], name="one_item_per_position"),
        ]
        indexes = [
            models.Index(fields=["item", "answered"]),
            # The reservations: without it each session start read every assignment ever made.
            models.Index(
                fields=["session", "item", "swapped"],
                condition=pending_q(),
                name="pending_assignment",
            ),
        ]

    def __str__(self) -> str:
        return f"{self.session} #{self.position}: item {self.item_id}"


class Response(models.Model):
    """A participant's answer to one assignment; ``answer`` as on screen, ``canonical`` as analysed.

    ``study``, ``session``, ``item`` and ``swapped`` are copies of the assignment's (which never
    change once it is made), so that analysis reads one table through one index: joining a
    million assignments to their responses was most of a million-response study's load time.
    Build responses with :meth:`answering`, which fills them in.
    """

    assignment = models.OneToOneField(Assignment, on_delete=models.PROTECT, related_name="response")
    # No index of their own (the analysis index leads with the study): each index is one more
    # write on every answer, and only a superuser's deletion would look responses up by them.
    study = models.ForeignKey(Study, on_delete=models.PROTECT, related_name="+", editable=False, db_index=False)
    session = models.ForeignKey(Session, on_delete=models.PROTECT, related_name="+", editable=False, db_index=False)
    item = models.ForeignKey(Item, on_delete=models.PROTECT, related_name="+", editable=False, db_index=False)
    swapped = models.BooleanField(editable=False)
    answer = models.CharField(max_length=40)
    canonical = models.CharField(max_length=40)
    correct = models.BooleanField(null=True, help_text="Attention checks only: whether the answer passed.")
    response_ms = models.PositiveIntegerField()
    played = models.JSONField(default=dict, help_text="Seconds played per slot, as the browser reported.")
    created = models.DateTimeField()

    class Meta:
        ordering = ["created"]
        indexes = [
            # Covering, in arrival order within a study: the analysis load reads nothing else
            # (evalsite/analysis/table.py). Key columns rather than INCLUDE, so SQLite's covers too.
            models.Index(fields=["study", "id", "session", "item", "swapped", "canonical"], name="response_analysis"),
        ]

    def __str__(self) -> str:
        return f"{self.assignment}: {self.answer}"

    @classmethod
    def answering(cls, assignment: Assignment, **fields) -> Response:
        """An unsaved response to ``assignment`` with the assignment's study, session, item and
        side copied in; ``fields`` are the answer's own (answer, canonical, response_ms ...)."""
        return cls(
            assignment=assignment,
            study_id=assignment.session.study_id,
            session_id=assignment.session_id,
            item_id=assignment.item_id,
            swapped=assignment.swapped,
            **fields,
        )


class PlaybackEvent(models.Model):
    """Something the browser reported about playback, a failure above all."""

    session = models.ForeignKey(Session, on_delete=models.CASCADE, related_name="playback_events")
    item = models.ForeignKey(Item, on_delete=models.SET_NULL, null=True, blank=True)
    slot = models.CharField(max_length=10, blank=True)
    event = models.CharField(max_length=20)
    detail = models.TextField(blank=True)
    created = models.DateTimeField()

    class Meta:
        ordering = ["created"]

    def __str__(self) -> str:
        return f"{self.session}: {self.event} {self.slot}"


class StartWindow(models.Model):
    """How many session starts one key (a client address's hash, a study) made in one window of
    time; see ratelimit.py."""

    name = models.CharField(max_length=80)
    bucket = models.BigIntegerField(help_text="Seconds since the epoch divided by the limit's window.")
    count = models.PositiveIntegerField(default=0)

    class Meta:
        constraints = [models.UniqueConstraint(fields=["name", "bucket"], name="one_count_per_window")]

    def __str__(self) -> str:
        return f"{self.name} @ {self.bucket}: {self.count}"
