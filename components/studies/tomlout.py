"""A small TOML writer for scenario dicts (the standard library reads TOML but does not write
it): tables, arrays of tables, inline tables inside arrays, scalars, arrays. Used to store the
exact scenario a reduced-resolution run used, so that its log describes the run."""
from __future__ import annotations

import json
import math
import re

_BARE = re.compile(r"^[A-Za-z0-9_-]+$")


def _key(k: str) -> str:
    return k if _BARE.match(k) else json.dumps(k)


def _value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if not math.isfinite(v):
            raise ValueError(f"TOML cannot hold {v!r} here")
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{_key(k)} = {_value(x)}" for k, x in v.items()) + " }"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {type(v).__name__} to TOML")


def dumps(d: dict, prefix: str = "") -> str:
    """TOML text for ``d`` (nested dicts become [tables], lists of dicts [[arrays of tables]]
    at the top of a table and inline tables deeper down)."""
    lines, tables, arrays = [], [], []
    for k, v in d.items():
        if isinstance(v, dict) and v:
            tables.append((k, v))
        elif isinstance(v, list) and v and all(isinstance(x, dict) for x in v) and not prefix:
            arrays.append((k, v))
        else:
            lines.append(f"{_key(k)} = {_value(v)}")
    for k, v in tables:
        name = f"{prefix}{_key(k)}"
        lines += ["", f"[{name}]", dumps(v, name + ".")]
    for k, items in arrays:
        for item in items:
            lines += ["", f"[[{prefix}{_key(k)}]]"]
            lines += [f"{_key(a)} = {_value(b)}" for a, b in item.items()]
    return "\n".join(lines).strip("\n") + "\n"
