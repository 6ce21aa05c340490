"""Session.first_served: until a session is first shown an item its places are provisional.
Existing sessions get the first showing of their earliest served assignment; one never served
stays provisional (and, older than the provisional time, has no live places: on its return it
takes the lapsed path, which keeps its items where they still have room)."""

from django.db import migrations, models
from django.db.models import Min


def fill_first_served(apps, schema_editor):
    Session = apps.get_model("participation", "Session")
    served = Session.objects.annotate(first=Min("assignments__served")).filter(first__isnull=False)
    for session in served.only("pk").iterator(chunk_size=2000):
        Session.objects.filter(pk=session.pk).update(first_served=session.first)


class Migration(migrations.Migration):
    dependencies = [
        ("participation", "0006_start_windows"),
    ]

    operations = [
        migrations.AddField(
            model_name="session",
            name="first_served",
            field=models.DateTimeField(blank=True, null=True),
        ),
        migrations.RunPython(fill_first_served, migrations.RunPython.noop),
    ]
