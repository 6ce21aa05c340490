"""Stimulus files are served by opaque id, with HTTP range requests (206) for seeking and Safari."""

from __future__ import annotations

import pytest

from tests.evalsite.factories import add_stimuli

pytestmark = pytest.mark.django_db


@pytest.fixture
def stimulus(clip_library, media_root):
    return add_stimuli(clip_library, systems=["full"], sentences=["s1"], emotions=["sad"], seconds=0.5)[0]


def body(response) -> bytes:
    return b"".join(response.streaming_content)


def test_whole_file(client, stimulus):
    response = client.get(f"/media/s/{stimulus.public_id}")
    assert response.status_code == 200
    assert response["Content-Type"] == "video/mp4" and response["Accept-Ranges"] == "bytes"
    data = body(response)
    assert data == stimulus.file.open("rb").read() and data[4:8] == b"ftyp"
    assert int(response["Content-Length"]) == len(data)
    # No file name anywhere in the headers (Django's FileResponse would send one).
    assert "Content-Disposition" not in response
    assert not any(stimulus.public_id in v for k, v in response.headers.items())


@pytest.mark.parametrize(
    ("header", "first", "last"), [("bytes=0-99", 0, 99), ("bytes=100-", 100, None), ("bytes=-50", None, None)]
)
def test_ranges(client, stimulus, header, first, last):
    whole = stimulus.file.open("rb").read()
    size = len(whole)
    response = client.get(f"/media/s/{stimulus.public_id}", HTTP_RANGE=header)
    assert response.status_code == 206
    if first is None:
        first, last = size - 50, size - 1
    last = size - 1 if last is None else last
    assert response["Content-Range"] == f"bytes {first}-{last}/{size}"
    assert body(response) == whole[first : last + 1]
    assert int(response["Content-Length"]) == last - first + 1


def test_unsatisfiable_range_is_416(client, stimulus):
    size = stimulus.file.size
    response = client.get(f"/media/s/{stimulus.public_id}", HTTP_RANGE=f"bytes={size + 10}-")
    assert response.status_code == 416 and response["Content-Range"] == f"bytes */{size}"


def test_unknown_stimulus_is_404(client, stimulus):
    assert client.get("/media/s/0123456789abcdef0123456789abcdef").status_code == 404


def test_the_url_and_file_name_say_nothing_about_the_system(stimulus):
    assert "full" not in stimulus.file.name and stimulus.public_id in stimulus.file.name
