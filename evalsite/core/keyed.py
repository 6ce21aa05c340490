"""The site's keyed digest: what an export, a rate limit or a resume code may show or store of
a value without revealing it (an HMAC-SHA256 with the site's secret key)."""

from __future__ import annotations

import hashlib
import hmac

from django.conf import settings


def site_digest(text: str) -> bytes:
    """HMAC-SHA256 of ``text`` under ``SECRET_KEY``: stable within the site, not reversible."""
    return hmac.new(settings.SECRET_KEY.encode(), text.encode(), hashlib.sha256).digest()
