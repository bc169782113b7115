"""Python values as TOML text: what `Spec.from_dict` and `Spec.with_` hand the engine's parser."""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from typing import Any


def value(v: Any) -> str:
    """One TOML value: a number, a string, a boolean, a list (an axis) or a table (a range)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if hasattr(v, "tolist") and not isinstance(v, (str, bytes)):  # NumPy scalars and arrays
        return value(v.tolist())
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        # A JSON string is a TOML basic string (the same escapes).
        return json.dumps(v, ensure_ascii=False)
    if isinstance(v, Mapping):
        return "{ " + ", ".join(f"{key(k)} = {value(x)}" for k, x in v.items()) + " }"
    if isinstance(v, (list, tuple, range)):
        return "[" + ", ".join(value(x) for x in v) + "]"
    if hasattr(v, "__fspath__"):
        return value(str(v.__fspath__()))
    raise TypeError(f"{v!r} ({type(v).__name__}) has no TOML form: give a number, a string, "
                    "a boolean, a list or a dict")


def key(k: str) -> str:
    """A bare key where TOML allows one, else a quoted key (`"lift_coefficients[0]"`)."""
    if k and all(c.isalnum() or c in "_-" for c in k):
        return k
    return json.dumps(k)


def dumps(d: Mapping[str, Any]) -> str:
    """A spec as TOML: each top-level dict is a section (`[wing]`), its values as values."""
    lines: list[str] = []
    for name, body in d.items():
        if not isinstance(body, Mapping):
            lines.append(f"{key(name)} = {value(body)}")
    for name, body in d.items():
        if isinstance(body, Mapping):
            lines.append(f"\n[{key(name)}]")
            lines.extend(f"{key(k)} = {value(v)}" for k, v in body.items())
    return "\n".join(lines).lstrip("\n") + "\n"
