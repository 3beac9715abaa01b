"""Reader and solver for the neutral standalone-noise case format
(``../shared/references/anopp2_crotor/case.json``; additions in README.md).

A rigid rotor turns about ``kinematics.rotation_axis`` at ``omega_rad_s``; its hub starts at
``hub_position_at_t0_m`` and moves at ``hub_velocity_m_s``; loads per span on the fluid are
``-thrust_per_span * axis + torque_force_per_span * e_circumferential`` (steady in the blade frame,
or periodic with ``loads_by_azimuth``); compact thickness uses the section area
``section_area_over_chord_squared * chord^2`` (or ``section_area_m2``).

Radial integration of the lifting line (``rotor.radial_integration``): ``"elements"`` (default)
puts one compact source at each station with the weight ``element_width_m`` (midpoint rule over
elements that may reach the hub and tip); ``"trapezoid"`` takes the stations as the nodes of a
data line from the first to the last station, as NASA ANOPP2's compact acoustic data line does:
the weights are the trapezoidal ones, (r[i+1] - r[i-1])/2 inside and half the end gaps at the ends,
and nothing lies between the hub and the first station or between the last station and the tip.
"""
from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .f1a import AcousticsError, advanced_pressure, check_finite
from .sources import rotor_compact_sources

AXES = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0)}
RADIAL_INTEGRATION = ("elements", "trapezoid")


def _get(d, key, where, kind=None):
    if not isinstance(d, dict) or key not in d:
        raise AcousticsError(f"case file: missing field {where}.{key}")
    val = d[key]
    if kind is not None and not isinstance(val, kind):
        raise AcousticsError(f"case file: {where}.{key} must be {kind.__name__ if isinstance(kind, type) else kind}, got {val!r}")
    return val


def _vector(d, key, where, n=3):
    val = _get(d, key, where)
    arr = check_finite(f"case file {where}.{key}", np.asarray(val, float))
    if arr.shape != (n,):
        raise AcousticsError(f"case file: {where}.{key} must be a list of {n} numbers, got {val!r}")
    return arr


def _direction(text, where):
    """'+y' style axis named in a kinematics sentence."""
    m = re.search(r"from\s*([+-]?)([xyz])\b", str(text))
    if not m:
        raise AcousticsError(f"case file: cannot read the blade reference direction from {where} "
                             f"({text!r}); write 'measured from +y' or give blade_reference_direction")
    return (-1.0 if m.group(1) == "-" else 1.0) * np.asarray(AXES[m.group(2)])


def trapezoid_weights(radius):
    """Trapezoidal-rule weights [station] (m) of a line with nodes at ``radius`` (increasing):
    sum(w f) integrates the piecewise-linear f from radius[0] to radius[-1]."""
    r = np.asarray(radius, float)
    gaps = np.diff(r)
    if r.size < 2 or not np.all(gaps > 0):
        raise AcousticsError("radial_integration 'trapezoid' needs at least two strictly increasing "
                             f"element radii, got {r.tolist()}")
    w = np.zeros_like(r)
    w[:-1] += 0.5 * gaps
    w[1:] += 0.5 * gaps
    return w


def radial_weights(radius, width, rule, where="rotor.radial_integration"):
    """Quadrature weight [station] (m) of each compact source: ``width`` for 'elements', the
    trapezoidal weights of the stations for 'trapezoid' (module doc)."""
    if rule == "elements":
        if width is None:
            raise AcousticsError("case file: missing field rotor.element_width_m "
                                 "(needed for radial_integration 'elements')")
        return width
    if rule == "trapezoid":
        return trapezoid_weights(radius)
    raise AcousticsError(f"case file: {where} is {rule!r}; valid: {', '.join(map(repr, RADIAL_INTEGRATION))}")


@dataclass
class Observer:
    name: str
    position_m: np.ndarray
    moving: bool


@dataclass
class Case:
    path: str
    rho0: float
    c0: float
    n_blades: int
    radius: np.ndarray
    dr: np.ndarray           # quadrature weight per station (m), per radial_integration
    chord: np.ndarray
    area: np.ndarray
    axis: np.ndarray
    ref_dir: np.ndarray
    rotation_sign: float
    hub0: np.ndarray
    v_hub: np.ndarray
    observers: dict
    cases: list
    radial_integration: str = "elements"

    def entry(self, case_id=None):
        if case_id is None:
            return self.cases[0]
        for c in self.cases:
            if c.get("id") == case_id:
                return c
        raise AcousticsError(f"case file {self.path}: no case with id {case_id!r}; valid: "
                             f"{', '.join(str(c.get('id')) for c in self.cases)}")


def load_case(path, radial_integration=None) -> Case:
    """Read a case file; ``radial_integration`` ('elements' or 'trapezoid') overrides the file's
    ``rotor.radial_integration`` (module doc)."""
    path = str(path)
    try:
        d = json.loads(Path(path).read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise AcousticsError(f"case file {path}: {exc}") from None
    air, rotor, kin = _get(d, "air", "case"), _get(d, "rotor", "case"), _get(d, "kinematics", "case")
    rho0 = float(_get(air, "density_kg_m3", "air"))
    c0 = float(_get(air, "speed_of_sound_m_s", "air"))
    if not (rho0 > 0 and c0 > 0):
        raise AcousticsError("case file: air.density_kg_m3 and air.speed_of_sound_m_s must be positive")
    nb = _get(rotor, "num_blades", "rotor", int)
    radius = check_finite("case file rotor.element_radius_m", _get(rotor, "element_radius_m", "rotor"))
    ne = radius.size
    rule = rotor.get("radial_integration", "elements") if radial_integration is None else radial_integration
    where = "rotor.radial_integration" if radial_integration is None else "radial_integration (argument)"
    width = (check_finite("case file rotor.element_width_m", rotor["element_width_m"], (ne,))
             if "element_width_m" in rotor else None)
    dr = radial_weights(radius, width, rule, where)
    chord = check_finite("case file rotor.chord_m", _get(rotor, "chord_m", "rotor"), (ne,))
    if "section_area_m2" in rotor:
        area = check_finite("case file rotor.section_area_m2", rotor["section_area_m2"], (ne,))
    else:
        area = float(_get(rotor, "section_area_over_chord_squared", "rotor")) * chord ** 2
    axis = _vector(kin, "rotation_axis", "kinematics")
    if "blade_reference_direction" in kin:
        ref = _vector(kin, "blade_reference_direction", "kinematics")
    else:
        ref = _direction(_get(kin, "blade_azimuth_at_t0_rad", "kinematics"), "kinematics.blade_azimuth_at_t0_rad")
    rot = kin.get("rotation_sign", None)
    if rot is None:
        text = str(kin.get("rotation", "right-handed"))
        rot = -1.0 if "left-handed" in text else 1.0
    obs = {}
    for name, o in _get(d, "observers", "case", dict).items():
        obs[name] = Observer(name, _vector(o, "position_m", f"observers.{name}"), bool(o.get("moving", False)))
    cases = _get(d, "cases", "case", list)
    if not cases:
        raise AcousticsError("case file: 'cases' is empty; give at least one case")
    for i, c in enumerate(cases):
        where = f"cases[{i}]"
        _get(c, "id", where)
        _get(c, "omega_rad_s", where)
        if "loads_by_azimuth" not in c:
            for key in ("thrust_per_span_N_m", "torque_force_per_span_N_m"):
                check_finite(f"case file {where}.{key}", _get(c, key, where), (ne,))
    return Case(path, rho0, c0, nb, radius, dr, chord, area, axis / np.linalg.norm(axis), ref,
                float(rot), _vector(kin, "hub_position_at_t0_m", "kinematics"),
                _vector(kin, "hub_velocity_m_s", "kinematics"), obs, cases, rule)


def case_loads_b(case: Case, entry) -> np.ndarray:
    """Force per span on the fluid, [n_az, ne, 3] in (e_r, e_theta, axis) of the turning frame."""
    ne = case.radius.size
    if "loads_by_azimuth" in entry:
        lba = entry["loads_by_azimuth"]
        T = check_finite(f"case {entry['id']} loads_by_azimuth.thrust_per_span_N_m",
                         _get(lba, "thrust_per_span_N_m", "loads_by_azimuth"))
        Q = check_finite(f"case {entry['id']} loads_by_azimuth.torque_force_per_span_N_m",
                         _get(lba, "torque_force_per_span_N_m", "loads_by_azimuth"), T.shape)
        Fr = check_finite(f"case {entry['id']} loads_by_azimuth.radial_force_per_span_N_m",
                          lba.get("radial_force_per_span_N_m", np.zeros(T.shape)), T.shape)
        if T.ndim != 2 or T.shape[1] != ne:
            raise AcousticsError(f"case {entry['id']}: loads_by_azimuth arrays must be [n_azimuth][{ne}], got {T.shape}")
    else:
        T = np.asarray(entry["thrust_per_span_N_m"], float)[None]
        Q = np.asarray(entry["torque_force_per_span_N_m"], float)[None]
        Fr = np.zeros_like(T)
    return np.stack([Fr, Q, -T], axis=-1)


def bpf_period(case: Case, entry) -> float:
    return 2 * math.pi / (abs(float(entry["omega_rad_s"])) * case.n_blades)


def default_times(case: Case, entry, observer: Observer, n=128):
    """One blade-passing period starting one revolution after the first sound from t = 0."""
    T = 2 * math.pi / abs(float(entry["omega_rad_s"]))
    t0 = np.linalg.norm(observer.position_m - case.hub0) / case.c0 + T
    return t0 + np.arange(n) * (bpf_period(case, entry) / n)


def run_case(case: Case, entry, observer: Observer, t_obs, samples_per_rev=720):
    """(p_thickness, p_loading) [time] at ``observer`` for the observer times ``t_obs``."""
    omega = float(entry["omega_rad_s"])
    if not omega > 0:
        raise AcousticsError(f"case {entry['id']}: omega_rad_s must be positive, got {omega}")
    t_obs = np.asarray(t_obs, float)
    u = case.v_hub if observer.moving else np.zeros(3)
    # bound the retarded source times: hub distance at each end, +- tip radius
    r_tip = float(np.max(case.radius + 0.5 * case.dr))
    taus = []
    for t in (t_obs[0], t_obs[-1]):
        tau = t
        for _ in range(60):
            x = observer.position_m + u * t
            tau = t - np.linalg.norm(x - case.hub0 - case.v_hub * tau) / case.c0
        taus.append(tau)
    M_tip = (omega * r_tip + np.linalg.norm(case.v_hub)) / case.c0
    margin = 2 * r_tip / (case.c0 * max(1e-3, 1 - M_tip))
    dtau = 2 * math.pi / (omega * samples_per_rev)
    tau = np.arange(taus[0] - margin - 4 * dtau, taus[1] + margin + 4 * dtau, dtau)
    # the case's rotation sign flips the rotation axis (a left-handed turn about n is right-handed about -n)
    axis = case.axis * case.rotation_sign
    src = rotor_compact_sources(tau, omega=omega, axis=axis, ref_dir=case.ref_dir,
                                n_blades=case.n_blades, radius=case.radius, dr=case.dr,
                                area=case.area, loads_b=case_loads_b(case, entry) * [1, 1, case.rotation_sign],
                                hub0=case.hub0, v_hub=case.v_hub)
    p = advanced_pressure(src, observer.position_m[None], t_obs, case.rho0, case.c0,
                          obs_u=u[None], t_ref=0.0, what=f"case {entry['id']}, observer {observer.name}")
    return p[0, 0], p[0, 1]
