"""Serving stimulus files by their opaque id, with HTTP range requests.

Browsers seek in a video with ``Range: bytes=...`` and Safari will not play an MP4 at all from
a server that ignores it; Django's ``FileResponse`` always sends the whole file, so ranges are
handled here: one range per request (what media elements ask for), 206 with ``Content-Range``,
416 for a range outside the file.
"""

from __future__ import annotations

import mimetypes
import re
from pathlib import Path

from django.http import Http404, HttpResponse, StreamingHttpResponse
from django.views.decorators.http import require_safe

from evalsite.studies.models import Stimulus

CONTENT_TYPES = {".mp4": "video/mp4", ".m4a": "audio/mp4"}
RANGE = re.compile(r"^bytes=(\d*)-(\d*)$")
CHUNK = 64 * 1024


def _content_type(name: str) -> str:
    # Fixed per suffix (not the platform's mimetypes tables, which differ between machines).
    return CONTENT_TYPES.get(Path(name).suffix.lower()) or mimetypes.guess_type(name)[0] or "application/octet-stream"


def _byte_range(header: str, size: int) -> tuple[int, int] | None:
    """(first, last) inclusive for a single-range header; None when it cannot be satisfied."""
    match = RANGE.match(header.strip())
    if not match or (not match.group(1) and not match.group(2)):
        return None
    first, last = match.groups()
    if not first:  # suffix range: the last N bytes
        length = int(last)
        if length == 0:
            return None
        return max(size - length, 0), size - 1
    start = int(first)
    end = min(int(last), size - 1) if last else size - 1
    if start >= size or end < start:
        return None
    return start, end


def _read(handle, start: int, length: int):
    handle.seek(start)
    try:
        while length > 0:
            chunk = handle.read(min(CHUNK, length))
            if not chunk:
                break
            length -= len(chunk)
            yield chunk
    finally:
        handle.close()


@require_safe
def stimulus_media(request, public_id: str):
    """The file of a stimulus; its name and headers say nothing about where it came from."""
    stimulus = Stimulus.objects.filter(public_id=public_id).first()
    if stimulus is None or not stimulus.file:
        raise Http404("no such stimulus")
    try:
        handle = stimulus.file.open("rb")
    except FileNotFoundError:
        raise Http404("the stimulus file is missing") from None
    size = stimulus.file.size
    content_type = _content_type(stimulus.file.name)
    header = request.META.get("HTTP_RANGE")
    if not header:
        # Not FileResponse: it adds Content-Disposition with the file's name.
        response = StreamingHttpResponse(_read(handle, 0, size), content_type=content_type)
        response["Content-Length"] = str(size)
    else:
        span = _byte_range(header, size)
        if span is None:
            handle.close()
            response = HttpResponse(status=416)
            response["Content-Range"] = f"bytes */{size}"
            return response
        first, last = span
        response = StreamingHttpResponse(_read(handle, first, last - first + 1), status=206, content_type=content_type)
        response["Content-Range"] = f"bytes {first}-{last}/{size}"
        response["Content-Length"] = str(last - first + 1)
    response["Accept-Ranges"] = "bytes"
    response["Cache-Control"] = "private, max-age=3600"
    # No file name: a Content-Disposition would be one more place a system's name could leak.
    return response
