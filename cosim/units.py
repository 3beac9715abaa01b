"""Small SI unit algebra: parse unit strings, compare them, convert quantities at scenario edges.

A unit string is a product of factors separated by spaces, ``*`` or ``/`` with optional integer
powers: ``"m/s"``, ``"kg m^-3"``, ``"N*m"``, ``"1"`` (dimensionless), ``"rad/s"``.
Radian is kept as its own dimension so that an angle is never connected to a plain number by
mistake; ``deg`` is radian scaled by pi/180 and may only be converted at scenario edges.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass

# dimension order: m, kg, s, A, K, rad
_DIMS = ("m", "kg", "s", "A", "K", "rad")


def _d(m=0, kg=0, s=0, A=0, K=0, rad=0):
    return (m, kg, s, A, K, rad)


# symbol -> (scale to SI, dimension vector)
_UNITS: dict[str, tuple[float, tuple[int, ...]]] = {
    "1": (1.0, _d()),
    "m": (1.0, _d(m=1)),
    "km": (1e3, _d(m=1)),
    "cm": (1e-2, _d(m=1)),
    "mm": (1e-3, _d(m=1)),
    "ft": (0.3048, _d(m=1)),
    "in": (0.0254, _d(m=1)),
    "kg": (1.0, _d(kg=1)),
    "g": (1e-3, _d(kg=1)),
    "s": (1.0, _d(s=1)),
    "ms": (1e-3, _d(s=1)),
    "min": (60.0, _d(s=1)),
    "h": (3600.0, _d(s=1)),
    "A": (1.0, _d(A=1)),
    "K": (1.0, _d(K=1)),
    "rad": (1.0, _d(rad=1)),
    "deg": (math.pi / 180.0, _d(rad=1)),
    "rev": (2.0 * math.pi, _d(rad=1)),
    "rpm": (2.0 * math.pi / 60.0, _d(rad=1, s=-1)),
    "Hz": (1.0, _d(s=-1)),
    "N": (1.0, _d(kg=1, m=1, s=-2)),
    "Pa": (1.0, _d(kg=1, m=-1, s=-2)),
    "J": (1.0, _d(kg=1, m=2, s=-2)),
    "W": (1.0, _d(kg=1, m=2, s=-3)),
    "kW": (1e3, _d(kg=1, m=2, s=-3)),
    "kN": (1e3, _d(kg=1, m=1, s=-2)),
    "kPa": (1e3, _d(kg=1, m=-1, s=-2)),
    "kt": (1852.0 / 3600.0, _d(m=1, s=-1)),
    "dB": (1.0, _d()),
}

_TOKEN = re.compile(r"\s*([*/]?)\s*([A-Za-z]+|1)(?:\^?(-?\d+))?")


class UnitError(ValueError):
    """A unit string that cannot be parsed."""


@dataclass(frozen=True)
class Unit:
    text: str
    scale: float
    dims: tuple[int, ...]

    def same_dimension(self, other: "Unit") -> bool:
        return self.dims == other.dims

    def __eq__(self, other: object) -> bool:  # equal means interchangeable without conversion
        return isinstance(other, Unit) and self.dims == other.dims and math.isclose(
            self.scale, other.scale, rel_tol=1e-12)

    def __hash__(self) -> int:
        return hash(self.dims)

    def describe(self) -> str:
        parts = [f"{n}^{p}" if p != 1 else n for n, p in zip(_DIMS, self.dims) if p]
        return " ".join(parts) or "dimensionless"


def parse_unit(text: str) -> Unit:
    """Parse ``text`` into a :class:`Unit`; raise :class:`UnitError` naming the bad factor."""
    if not isinstance(text, str) or not text.strip():
        raise UnitError(f"unit must be a non-empty string, got {text!r}")
    s = text.strip()
    scale = 1.0
    dims = [0] * len(_DIMS)
    pos = 0
    first = True
    while pos < len(s):
        m = _TOKEN.match(s, pos)
        if not m or m.end() == pos:
            raise UnitError(f"cannot parse unit {text!r} at {s[pos:]!r}")
        op, sym, power = m.group(1), m.group(2), m.group(3)
        if sym not in _UNITS:
            known = ", ".join(sorted(_UNITS))
            raise UnitError(f"unknown unit {sym!r} in {text!r}; known units: {known}")
        p = int(power) if power else 1
        if op == "/":
            p = -p
        elif first and op:
            raise UnitError(f"unit {text!r} starts with an operator")
        f, dv = _UNITS[sym]
        scale *= f ** p
        for i, dp in enumerate(dv):
            dims[i] += dp * p
        pos = m.end()
        first = False
    return Unit(text, scale, tuple(dims))


def units_compatible(a: str, b: str) -> bool:
    """True when a value in unit ``a`` can be used as unit ``b`` without any conversion."""
    return parse_unit(a) == parse_unit(b)


def convert(value: float, from_unit: str, to_unit: str) -> float:
    """Convert ``value`` from one unit to another of the same dimension (scenario edges only)."""
    fu, tu = parse_unit(from_unit), parse_unit(to_unit)
    if not fu.same_dimension(tu):
        raise UnitError(
            f"cannot convert {from_unit!r} ({fu.describe()}) to {to_unit!r} ({tu.describe()})")
    return value * fu.scale / tu.scale
