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

    study = models.ForeignKey(Study, on_delete=models.PROTECT, related_name="sessions")
    token = models.CharField(max_length=64, unique=True, default=session_token, editable=False)
    participant_id = models.CharField(max_length=200)
    platform = models.JSONField(default=dict, blank=True, help_text="Platform parameters (Prolific's IDs).")
    status = models.CharField(max_length=20, choices=Status.choices, default=Status.ACTIVE)
    seed = models.BigIntegerField(help_text="Seeds this participant's item order.")
    user_agent = models.CharField(max_length=400, blank=True)
    started = models.DateTimeField()
    last_seen = models.DateTimeField()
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
    """A participant's answer to one assignment; ``answer`` as on screen, ``canonical`` as analysed."""

    assignment = models.OneToOneField(Assignment, on_delete=models.PROTECT, related_name="response")
    answer = models.CharField(max_length=40)
    canonical = models.CharField(max_length=40)
    correct = models.BooleanField(null=True, help_text="Attention checks only: whether the answer passed.")
    response_ms = models.PositiveIntegerField()
    played = models.JSONField(default=dict, help_text="Seconds played per slot, as the browser reported.")
    created = models.DateTimeField()

    class Meta:
        ordering = ["created"]

    def __str__(self) -> str:
        return f"{self.assignment}: {self.answer}"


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
