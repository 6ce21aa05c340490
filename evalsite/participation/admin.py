"""Admin views of sessions and responses: read-only, because a crowd study's data is collected once."""

from __future__ import annotations

from django.contrib import admin

from evalsite.participation.models import Assignment, PlaybackEvent, Response, Session


class ReadOnlyAdmin(admin.ModelAdmin):
    def has_add_permission(self, request):
        return False

    def has_change_permission(self, request, obj=None):
        return False

    def has_delete_permission(self, request, obj=None):
        return request.user.is_superuser


class AssignmentInline(admin.TabularInline):
    model = Assignment
    extra = 0
    fields = ["position", "item", "swapped", "served", "answered", "withdrawn"]
    readonly_fields = fields
    can_delete = False

    def has_add_permission(self, request, obj=None):
        return False


@admin.register(Session)
class SessionAdmin(ReadOnlyAdmin):
    list_display = ["participant_id", "study", "status", "started", "last_seen", "finished"]
    list_filter = ["study", "status"]
    search_fields = ["participant_id"]
    readonly_fields = [f.name for f in Session._meta.fields if f.name != "token"]
    exclude = ["token"]
    inlines = [AssignmentInline]


@admin.register(Response)
class ResponseAdmin(ReadOnlyAdmin):
    list_display = ["assignment", "answer", "canonical", "correct", "response_ms", "created"]
    list_filter = ["study", "correct"]


@admin.register(PlaybackEvent)
class PlaybackEventAdmin(ReadOnlyAdmin):
    list_display = ["created", "session", "item", "slot", "event", "detail"]
    list_filter = ["event", "session__study"]
