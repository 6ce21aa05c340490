"""manage.py import_stimuli MANIFEST.csv [--face-height 200] — other systems' files as stimuli."""

from __future__ import annotations

from pathlib import Path

from django.core.management.base import BaseCommand, CommandError
from tqdm import tqdm

from evalsite.studies.importing import read_manifest, stimuli_import


class Command(BaseCommand):
    help = "Import media files listed in a CSV manifest (file,system,sentence,text,emotion,modality); all or nothing."

    def add_arguments(self, parser):
        parser.add_argument("manifest", type=Path)
        parser.add_argument(
            "--face-height", type=int, default=None, metavar="PX", help="Scale videos so the face is about PX high."
        )

    def handle(self, *args, manifest: Path, face_height: int | None, **options):
        if face_height is not None and not 32 <= face_height <= 2000:
            raise CommandError(f"--face-height {face_height} must be between 32 and 2000 pixels", returncode=2)
        try:
            rows = read_manifest(manifest)
        except OSError as error:
            raise CommandError(f"cannot read {manifest}: {error.strerror}", returncode=2) from None
        except ValueError as error:
            raise CommandError(str(error), returncode=2) from None
        try:
            with tqdm(total=len(rows), desc="import", unit="file") as progress:
                created = stimuli_import(rows=rows, face_px=face_height, progress=progress)
        except (ValueError, OSError) as error:
            raise CommandError(f"nothing imported: {_reason(error)}", returncode=2) from None
        self.stdout.write(f"imported {len(created)} stimuli from {manifest}")


def _reason(error: Exception) -> str:
    """The error's message; an ``OSError`` the import raised itself names its file in the message
    already, without Python's ``[Errno N]`` in front."""
    if isinstance(error, OSError) and error.strerror and error.filename is None:
        return error.strerror
    return str(error)
