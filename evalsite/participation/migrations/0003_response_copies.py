"""Responses carry copies of their assignment's study, session, item and side (see Response).

The columns are added nullable, filled from the assignments, then made required, and the
analysis index is built last (once, over the filled rows).
"""

import django.db.models.deletion
from django.db import migrations, models
from django.db.models import OuterRef, Subquery


def copy_from_assignments(apps, schema_editor):
    Assignment = apps.get_model("participation", "Assignment")
    Response = apps.get_model("participation", "Response")
    of_assignment = Assignment.objects.filter(pk=OuterRef("assignment_id"))
    Response.objects.using(schema_editor.connection.alias).update(
        study_id=Subquery(of_assignment.values("session__study_id")[:1]),
        session_id=Subquery(of_assignment.values("session_id")[:1]),
        item_id=Subquery(of_assignment.values("item_id")[:1]),
        swapped=Subquery(of_assignment.values("swapped")[:1]),
    )


class Migration(migrations.Migration):
    dependencies = [
        ("participation", "0002_reservation_indexes"),
        ("studies", "0005_sequential_stopping"),
    ]

    operations = [
        migrations.AddField(
            model_name="response",
            name="study",
            field=models.ForeignKey(
                null=True, editable=False, db_index=False, on_delete=django.db.models.deletion.PROTECT, related_name="+",
                to="studies.study",
            ),
        ),
        migrations.AddField(
            model_name="response",
            name="session",
            field=models.ForeignKey(
                null=True, editable=False, db_index=False, on_delete=django.db.models.deletion.PROTECT, related_name="+",
                to="participation.session",
            ),
        ),
        migrations.AddField(
            model_name="response",
            name="item",
            field=models.ForeignKey(
                null=True, editable=False, db_index=False, on_delete=django.db.models.deletion.PROTECT, related_name="+",
                to="studies.item",
            ),
        ),
        migrations.AddField(
            model_name="response",
            name="swapped",
            field=models.BooleanField(null=True, editable=False),
        ),
        migrations.RunPython(copy_from_assignments, migrations.RunPython.noop),
        migrations.AlterField(
            model_name="response",
            name="study",
            field=models.ForeignKey(
                editable=False, db_index=False, on_delete=django.db.models.deletion.PROTECT, related_name="+", to="studies.study"
            ),
        ),
        migrations.AlterField(
            model_name="response",
            name="session",
            field=models.ForeignKey(
                editable=False, db_index=False, on_delete=django.db.models.deletion.PROTECT, related_name="+",
                to="participation.session",
            ),
        ),
        migrations.AlterField(
            model_name="response",
            name="item",
            field=models.ForeignKey(
                editable=False, db_index=False, on_delete=django.db.models.deletion.PROTECT, related_name="+", to="studies.item"
            ),
        ),
        migrations.AlterField(
            model_name="response",
            name="swapped",
            field=models.BooleanField(editable=False),
        ),
        migrations.AddIndex(
            model_name="response",
            index=models.Index(
                fields=["study", "id", "session", "item", "swapped", "canonical"], name="response_analysis"
            ),
        ),
    ]
