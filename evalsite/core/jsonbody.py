"""Request bodies as strict JSON: what ``json.loads`` accepts but no JSON peer may send is refused.

Python's parser takes ``NaN`` and ``Infinity``, nests until it overflows the stack (a
RecursionError: a 500), returns integers of any size (2**63 overflows the database) and strings
with lone surrogates (which no database can store). Each is a 400 here, before a view sees it.
"""

from __future__ import annotations

import json
import math

from evalsite.core.errors import BadRequest

MAX_DEPTH = 8  # the API's deepest body is 2 (an object of objects); room for future fields
INT_RANGE = 2**63  # integers must fit a signed 64-bit column


def _refuse_constant(name: str):
    raise BadRequest(f"{name} is not a JSON number", code="malformed_json")


def parse(raw: bytes) -> dict:
    """The body's JSON object; ``BadRequest`` (``malformed_json``) for anything else."""
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise BadRequest("the body is not UTF-8", code="malformed_json") from None
    # A cheap bound before parsing: nesting deeper than the limit cannot parse into an allowed body.
    if _bracket_depth(text) > MAX_DEPTH:
        raise BadRequest(f"the body nests deeper than {MAX_DEPTH} levels", code="malformed_json")
    try:
        body = json.loads(text or "{}", parse_constant=_refuse_constant)
    except ValueError as error:
        raise BadRequest(f"the body is not JSON: {error}", code="malformed_json") from None
    if not isinstance(body, dict):
        raise BadRequest("the body must be a JSON object", code="malformed_json")
    _check_values(body)
    return body


def _bracket_depth(text: str) -> int:
    """The deepest nesting of [ and { outside strings."""
    depth = deepest = 0
    in_string = escaped = False
    for char in text:
        if in_string:
            if escaped:
                escaped = False
            elif char == "\\":
                escaped = True
            elif char == '"':
                in_string = False
        elif char == '"':
            in_string = True
        elif char in "[{":
            depth += 1
            deepest = max(deepest, depth)
        elif char in "]}":
            depth -= 1
    return deepest


def _check_values(value) -> None:
    """Every string storable as UTF-8, every integer within 64 bits, every float finite."""
    pending = [value]
    while pending:
        item = pending.pop()
        if isinstance(item, dict):
            pending.extend(item.keys())
            pending.extend(item.values())
        elif isinstance(item, list):
            pending.extend(item)
        elif isinstance(item, str):
            try:
                item.encode("utf-8")
            except UnicodeEncodeError:
                raise BadRequest("a string holds a lone surrogate (not Unicode text)", code="malformed_json") from None
        elif isinstance(item, int) and not isinstance(item, bool) and not -INT_RANGE <= item < INT_RANGE:
            raise BadRequest(f"the number {item} is outside the 64-bit range", code="malformed_json")
        elif isinstance(item, float) and not math.isfinite(item):  # 1e400 parses as infinity
            raise BadRequest("a number is too large to be finite", code="malformed_json")
