"""Any ApiError escaping a view becomes ``{"error", "message"}`` with its status."""

import pytest
from django.test import override_settings
from django.urls import path

from evalsite.core import errors


def conflict_view(request):
    raise errors.Conflict("item 7 was already answered", code="already_answered")


def plain_error_view(request):
    raise errors.NotFound("no such session")


urlpatterns = [path("conflict", conflict_view), path("missing", plain_error_view)]


@override_settings(ROOT_URLCONF=__name__)
@pytest.mark.parametrize(
    ("url", "status", "body"),
    [
        ("/conflict", 409, {"error": "already_answered", "message": "item 7 was already answered"}),
        ("/missing", 404, {"error": "not_found", "message": "no such session"}),
    ],
)
def test_api_error_is_rendered_as_json(client, url, status, body):
    response = client.get(url)
    assert response.status_code == status
    assert response.json() == body
