"""A small TOML writer for scenario dicts (what tomllib reads back to the same dict)."""
from __future__ import annotations

import json
import re

_BARE = re.compile(r"[A-Za-z0-9_-]+")


def _key(k: str) -> str:
    return k if _BARE.fullmatch(k) else json.dumps(k)


def _value(v) -> str:
    if isinstance(v, dict):          # inline table (inside an array)
        return "{ " + ", ".join(f"{_key(k)} = {_value(x)}" for k, x in v.items()) + " }"
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, float) and v != v:
        return "nan"
    return json.dumps(v)


def dump_toml(d: dict, prefix: str = "") -> str:
    """Minimal TOML writer for scenario dicts (tables, arrays of tables, scalars, arrays)."""
    scalars, tables, arrays = [], [], []
    for k, v in d.items():
        if isinstance(v, dict):
            tables.append((k, v))
        elif isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
            arrays.append((k, v))
        else:
            scalars.append(f"{_key(k)} = {_value(v)}")
    lines = scalars[:]
    for k, v in tables:
        name = f"{prefix}{_key(k)}"
        lines += ["", f"[{name}]", dump_toml(v, name + ".")]
    for k, items in arrays:
        name = f"{prefix}{_key(k)}"
        for item in items:
            lines += ["", f"[[{name}]]", dump_toml(item, name + ".")]
    return "\n".join(x for x in lines if x is not None)
