"""Observer sets: points, lines, planes, spheres and hemispheres, fixed in the ground frame G or
moving with the vehicle (positions in the body frame B, carried by the vehicle's motion).

Each observer table (scenario or case) has ``name``, ``type`` and ``frame`` (``"ground"`` or
``"vehicle"``) and, by type (lengths in m, angles in degrees):
  point:      position_m = [x, y, z]
  line:       start_m, end_m, n                          (n points, ends included)
  plane:      origin_m, edge1_m, edge2_m, n1, n2         (grid origin + i/(n1-1) edge1 + j/(n2-1) edge2)
  sphere:     center_m, radius_m, azimuth_deg = [start, stop, n], elevation_deg = [start, stop, n]
  hemisphere: as sphere; ``side`` "lower" (default, elevation -90..0) or "upper" (0..90)
Azimuth is measured in the frame's x-y plane from +x toward +y, elevation from that plane toward
+z: p = c + R (cos el cos az, cos el sin az, sin el). Grids are laid out [elevation, azimuth] and
[n1, n2], flattened row-major into the observer index.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .f1a import AcousticsError

TYPES = ("point", "line", "plane", "sphere", "hemisphere")


@dataclass
class ObserverGroup:
    name: str
    type: str
    frame: str
    start: int            # first observer index
    shape: tuple          # grid shape ((), (n,), (n1, n2), (n_el, n_az))
    axes: dict = field(default_factory=dict)   # e.g. azimuth_deg, elevation_deg arrays

    @property
    def size(self):
        return int(np.prod(self.shape)) if self.shape else 1


@dataclass
class ObserverSet:
    positions: np.ndarray          # [observer, 3] in G (ground) or B (vehicle)
    moving: np.ndarray             # [observer] True: vehicle frame
    groups: list

    def names(self):
        out = []
        for g in self.groups:
            out += [g.name] if not g.shape else [f"{g.name}[{i}]" for i in range(g.size)]
        return out

    def group(self, name):
        for g in self.groups:
            if g.name == name:
                return g
        raise AcousticsError(f"no observer group {name!r}; have {', '.join(g.name for g in self.groups)}")


def _vec(spec, key, where):
    if key not in spec:
        raise AcousticsError(f"{where}: missing {key!r} (three numbers in m)")
    v = np.asarray(spec[key], float)
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise AcousticsError(f"{where}.{key} must be three finite numbers, got {spec[key]!r}")
    return v


def _range(spec, key, where, default):
    r = spec.get(key, default)
    if not (isinstance(r, (list, tuple)) and len(r) == 3 and int(r[2]) == r[2] and r[2] >= 1):
        raise AcousticsError(f"{where}.{key} must be [start, stop, n] (degrees, n >= 1), got {r!r}")
    return np.linspace(float(r[0]), float(r[1]), int(r[2]))


def _count(spec, key, where):
    n = spec.get(key)
    if not (isinstance(n, int) and not isinstance(n, bool) and n >= 1):
        raise AcousticsError(f"{where}.{key} must be an integer >= 1, got {n!r}")
    return n


def _points(spec, where):
    kind = spec.get("type", "point")
    if kind == "point":
        return _vec(spec, "position_m", where)[None], (), {}
    if kind == "line":
        n = _count(spec, "n", where)
        s = np.linspace(0, 1, n) if n > 1 else np.zeros(1)
        a, b = _vec(spec, "start_m", where), _vec(spec, "end_m", where)
        return a + s[:, None] * (b - a), (n,), {"s": s}
    if kind == "plane":
        n1, n2 = _count(spec, "n1", where), _count(spec, "n2", where)
        o, e1, e2 = (_vec(spec, k, where) for k in ("origin_m", "edge1_m", "edge2_m"))
        s1 = np.linspace(0, 1, n1) if n1 > 1 else np.zeros(1)
        s2 = np.linspace(0, 1, n2) if n2 > 1 else np.zeros(1)
        pts = o + s1[:, None, None] * e1 + s2[None, :, None] * e2
        return pts.reshape(-1, 3), (n1, n2), {"s1": s1, "s2": s2}
    if kind in ("sphere", "hemisphere"):
        c = _vec(spec, "center_m", where)
        R = spec.get("radius_m")
        if not (isinstance(R, (int, float)) and R > 0):
            raise AcousticsError(f"{where}.radius_m must be a positive number, got {R!r}")
        if kind == "sphere":
            el_default = [-90.0, 90.0, 19]
        else:
            side = spec.get("side", "lower")
            if side not in ("lower", "upper"):
                raise AcousticsError(f"{where}.side must be 'lower' or 'upper', got {side!r}")
            el_default = [-90.0, 0.0, 10] if side == "lower" else [0.0, 90.0, 10]
        az = _range(spec, "azimuth_deg", where, [0.0, 350.0, 36])
        el = _range(spec, "elevation_deg", where, el_default)
        A, E = np.meshgrid(np.radians(az), np.radians(el))
        d = np.stack([np.cos(E) * np.cos(A), np.cos(E) * np.sin(A), np.sin(E)], -1)
        return (c + R * d).reshape(-1, 3), (el.size, az.size), {"azimuth_deg": az, "elevation_deg": el}
    raise AcousticsError(f"{where}.type {kind!r} is not one of {', '.join(TYPES)}")


def build_observers(specs, where="observers") -> ObserverSet:
    """An :class:`ObserverSet` from a list of observer tables (module doc)."""
    if not isinstance(specs, (list, tuple)) or not specs:
        raise AcousticsError(f"{where}: give a non-empty list of observer tables")
    pos, moving, groups, names = [], [], [], set()
    start = 0
    for i, spec in enumerate(specs):
        w = f"{where}[{i}]"
        if not isinstance(spec, dict):
            raise AcousticsError(f"{w} must be a table, got {spec!r}")
        name = spec.get("name", f"obs{i}")
        if name in names:
            raise AcousticsError(f"{w}: observer name {name!r} used twice")
        names.add(name)
        frame = spec.get("frame", "ground")
        if frame not in ("ground", "vehicle"):
            raise AcousticsError(f"{w}.frame must be 'ground' or 'vehicle', got {frame!r}")
        p, shape, axes = _points(spec, w)
        pos.append(p)
        moving.append(np.full(len(p), frame == "vehicle"))
        groups.append(ObserverGroup(name, spec.get("type", "point"), frame, start, shape, axes))
        start += len(p)
    return ObserverSet(np.concatenate(pos), np.concatenate(moving), groups)
