"""Request bodies checked against the JSON Schema that the OpenAPI document publishes.

One schema per endpoint is both what the document says and what the API enforces, so the two
cannot drift apart. This reads the subset of JSON Schema those schemas use: ``type`` (one name or
a list), ``required``, ``properties``, ``additionalProperties`` (a schema or false),
``maxProperties``, ``propertyNames``, ``enum``, ``minLength``/``maxLength``, ``pattern`` (a
Python regular expression, searched as JSON Schema does, so keep to the syntax both share),
``minimum``/``maximum``; ``x-pattern-says`` words a pattern for its refusal. A property's
``x-error`` names the error code its failure is reported with (the code the service would give
for the same value), so clients see one code per field whichever layer refused it.
"""

from __future__ import annotations

import re

from evalsite.core.errors import BadRequest

_TYPES = {
    "object": lambda v: isinstance(v, dict),
    "array": lambda v: isinstance(v, list),
    "string": lambda v: isinstance(v, str),
    # bool is an int in Python; JSON keeps them apart.
    # As JSON Schema has it, 1.0 is an integer (a number with no fraction); validate_body hands
    # the view an int for it.
    "integer": lambda v: (isinstance(v, int) and not isinstance(v, bool)) or (isinstance(v, float) and v.is_integer()),
    "number": lambda v: isinstance(v, (int, float)) and not isinstance(v, bool),
    "boolean": lambda v: isinstance(v, bool),
    "null": lambda v: v is None,
}


def validate_body(body: dict, schema: dict) -> None:
    """Raise ``BadRequest`` naming the first field of ``body`` that ``schema`` refuses.

    A valid body's integer fields given as integral floats (``1.0``) become ints, in place.
    """
    problem = _problem(body, schema, "the body")
    if problem is not None:
        message, code = problem
        raise BadRequest(message, code=code or "invalid_body")
    for name, inner in schema.get("properties", {}).items():
        value = body.get(name)
        if isinstance(value, float) and "integer" in _names(inner.get("type")):
            body[name] = int(value)


def _names(types) -> list[str]:
    return [types] if isinstance(types, str) else list(types or [])


def _problem(value, schema: dict, where: str, code: str | None = None) -> tuple[str, str | None] | None:
    code = schema.get("x-error", code)
    types = schema.get("type")
    if types is not None:
        names = _names(types)
        if not any(_TYPES[name](value) for name in names):
            return f"{where} must be {' or '.join(names)}, not {_short(value)}", code
    if "enum" in schema and value not in schema["enum"]:
        choices = ", ".join(repr(c) for c in schema["enum"])
        return f"{where} must be one of {choices}, not {_short(value)}", code
    if isinstance(value, str):
        if "pattern" in schema and not re.search(schema["pattern"], value):
            return (
                f"{where} {_short(value)} is not allowed here ({schema.get('x-pattern-says', 'see the API document')})",
                code,
            )
        if len(value) < schema.get("minLength", 0):
            return f"{where} must have at least {schema['minLength']} characters", code
        if "maxLength" in schema and len(value) > schema["maxLength"]:
            return f"{where} has {len(value)} characters; at most {schema['maxLength']}", code
    if _TYPES["number"](value):
        if "minimum" in schema and value < schema["minimum"]:
            return f"{where} must be at least {schema['minimum']}, not {value}", code
        if "maximum" in schema and value > schema["maximum"]:
            return f"{where} must be at most {schema['maximum']}, not {value}", code
    if isinstance(value, dict):
        return _object_problem(value, schema, where, code)
    return None


def _object_problem(value: dict, schema: dict, where: str, code: str | None):
    properties = schema.get("properties", {})
    for name in schema.get("required", ()):
        if name not in value:
            return f"{name} is required", properties.get(name, {}).get("x-error", code)
    if "maxProperties" in schema and len(value) > schema["maxProperties"]:
        return f"{where} has {len(value)} entries; at most {schema['maxProperties']}", code
    extra = schema.get("additionalProperties", True)
    names = schema.get("propertyNames")
    for name, item in value.items():
        if names is not None and (found := _problem(name, names, f"a key of {where}", code)) is not None:
            return found
        inner = f"{name}" if where == "the body" else f"{where}[{name!r}]"
        if name in properties:
            found = _problem(item, properties[name], inner, code)
        elif extra is False:
            found = (f"{inner} is not a field of this request", code)
        elif isinstance(extra, dict):
            found = _problem(item, extra, inner, code)
        else:
            found = None
        if found is not None:
            return found
    return None


def _short(value) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."
