"""Prepare the local demo: migrate, ensure a staff account, and print where everything is."""

from __future__ import annotations

import os
import secrets
from pathlib import Path

from django.conf import settings
from django.contrib.auth import get_user_model
from django.core.management import call_command
from django.core.management.base import BaseCommand


def demo_password(path: Path) -> str:
    """Return the demo admin password, generating it once into ``path`` (mode 0600)."""
    if path.exists():
        return path.read_text().strip()
    path.parent.mkdir(parents=True, exist_ok=True)
    password = secrets.token_urlsafe(12)
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    with os.fdopen(fd, "w") as handle:
        handle.write(password)
    return password


class Command(BaseCommand):
    help = "Migrate, create the demo staff account 'admin' once, and print the demo's URLs."

    def add_arguments(self, parser):
        parser.add_argument("--base-url", default="http://127.0.0.1:8000")

    def handle(self, *args, base_url: str, **options):
        call_command("migrate", interactive=False, verbosity=0)
        password = demo_password(settings.VAR_DIR / "admin-password")
        user_model = get_user_model()
        user, created = user_model.objects.get_or_create(
            username="admin", defaults={"is_staff": True, "is_superuser": True}
        )
        if created or not user.check_password(password):
            user.is_staff = user.is_superuser = True
            user.set_password(password)
            user.save()
        base_url = base_url.rstrip("/")
        lines = [
            "",
            "Expressive VTTS evaluation site",
            f"  admin:    {base_url}/admin/   user: admin   password: {password}",
            f"  health:   {base_url}/healthz",
        ]
        lines += self.participant_lines(base_url)
        self.stdout.write("\n".join(lines) + "\n")

    def participant_lines(self, base_url: str) -> list[str]:
        """One participant link per study; studies arrive with the study app."""
        from django.apps import apps

        if not apps.is_installed("evalsite.studies"):
            return ["  participant links: none yet (no studies have been set up)"]
        study_model = apps.get_model("studies", "Study")
        studies = list(study_model.objects.order_by("slug"))
        if not studies:
            return ["  participant links: none yet (no studies have been set up)"]
        lines = []
        for study in studies:
            lines += [
                f"  study {study.slug}: {study.title}",
                f"    participant link: {base_url}/s/{study.slug}/?participant=YOUR-ID",
                f"    results (staff):  {base_url}/studies/{study.slug}/results/",
            ]
        return lines
