"""Dry runs' copies linked to their study, and closed: before this, a copy was an open study that
anyone with its slug could take part in."""

import re

import django.db.models.deletion
from django.db import migrations, models

COPY = re.compile(r"^(?P<slug>.+)-dry-run-\d+$")


def link_copies(apps, schema_editor):
    Study = apps.get_model("studies", "Study")
    by_slug = {s.slug: s for s in Study.objects.all()}
    for study in by_slug.values():
        match = COPY.match(study.slug)
        if match and study.title.startswith("[dry run") and match["slug"] in by_slug:
            study.dry_run_of, study.is_open = by_slug[match["slug"]], False
            study.save(update_fields=["dry_run_of", "is_open"])


class Migration(migrations.Migration):
    dependencies = [
        ("studies", "0006_code_expired"),
    ]

    operations = [
        migrations.AddField(
            model_name="study",
            name="dry_run_of",
            field=models.ForeignKey(
                blank=True,
                editable=False,
                null=True,
                on_delete=django.db.models.deletion.CASCADE,
                related_name="dry_runs",
                to="studies.study",
            ),
        ),
        migrations.RunPython(link_copies, migrations.RunPython.noop),
    ]
