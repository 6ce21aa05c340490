"""Who may resume an unfinished session: the browser that started it, or its participant with
proof from elsewhere. Knowing a participant id is not enough (it is often public: a Prolific
id appears in every URL the participant opens).

- The page makes a random *browser key* before its first start and keeps it (``localStorage``);
  the session stores its SHA-256. The same browser resumes with it after a reload, a double
  click or a repeated request.
- From another browser or device: the session's *resume code*, shown to the participant on the
  page (ten characters from an HMAC of the session's token with the site's key), or Prolific's
  per-submission ``SESSION_ID``, which Prolific puts in the participant's own link only.
"""

from __future__ import annotations

import base64
import hashlib
import hmac

from evalsite.core.keyed import site_digest

MAX_KEY = 200  # characters of a browser key (the page sends 43)
_RESUME_CODE_CHARACTERS = 10  # base32: 50 bits


def key_hash(key: str) -> str:
    """The stored form of a browser key."""
    return hashlib.sha256(key.encode()).hexdigest()


def resume_code(token: str) -> str:
    """``ABCDE-FGHIJ``: the resume code of the session with this token."""
    code = base64.b32encode(site_digest(f"resume:{token}")).decode()[:_RESUME_CODE_CHARACTERS]
    return f"{code[:5]}-{code[5:]}"


def _normalised(code: str) -> str:
    return "".join(code.split()).replace("-", "").upper()


def may_resume(session, *, key: str | None, code: str | None, platform: dict, prolific: bool) -> bool:
    """Whether this start request proves it comes from the session's participant."""
    if key and session.browser_key_hash and _same(key_hash(key), session.browser_key_hash):
        return True
    if code and _same(_normalised(code), _normalised(resume_code(session.token))):
        return True
    submission = str(platform.get("SESSION_ID", "")) if prolific else ""
    stored = str(session.platform.get("SESSION_ID", ""))
    return bool(submission) and _same(submission, stored)


def _same(given: str, known: str) -> bool:
    """A constant-time comparison; as bytes, since compare_digest refuses non-ASCII strings (a
    resume code typed with an accent had been a 500)."""
    return hmac.compare_digest(given.encode("utf-8"), known.encode("utf-8"))
