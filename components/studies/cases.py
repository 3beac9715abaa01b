"""The cases of seed 000 §4 (d32a6ac7233e7d24): three configurations, each with and without
aerodynamic interaction, as scenario files in ``scenarios/seed000/``, and the reduced ("quick")
resolution the tests use, as scenario overrides."""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

SCENARIO_DIR = Path(__file__).resolve().parents[2] / "scenarios" / "seed000"


@dataclass(frozen=True)
class Config:
    """One configuration of seed 000 §4 and what its figures show."""
    name: str
    title: str
    rotors: tuple            # rotor names, in the order of the paper's "rotor 1, rotor 2"
    radiating: tuple         # rotors whose noise the paper maps (acoustics rotors)
    observer_prefix: str     # radial observer lines named <prefix>_aNNN
    points: tuple = ()       # single observers (Fig. 14)
    paper_db: dict = field(default_factory=dict)   # seed 000's SPL change by rotor, dB (low, high)


CONFIGS = {
    "coaxial_hover": Config(
        "coaxial_hover", "Coaxial rotor in hover (seed 000 §4.2, Figs. 5a, 6, 8, 9)",
        ("upper", "lower"), ("upper", "lower"), "lower_plane",
        paper_db={"upper": (2.0, 3.0), "lower": (2.0, 3.0)}),        # seed 000 §4.2
    "coaxial_forward": Config(
        "coaxial_forward", "Coaxial rotor, mu = 0.04, skew 5 deg (seed 000 §4.2, Figs. 5b, 7, 10, 11)",
        ("upper", "lower"), ("upper", "lower"), "lower_plane",
        paper_db={}),        # seed 000 §4.2: "only a small change" (upper), "considerable" (lower)
    "main_tail": Config(
        "main_tail", "Main rotor and tail rotor, 10 m/s (seed 000 §4.3, Figs. 12-14)",
        ("main", "tail"), ("tail",), "tail_disk", points=("fig14_upstream", "fig14_downstream"),
        paper_db={"tail": (2.0, 2.0)}),                               # seed 000 §4.3
}


@dataclass(frozen=True)
class Case:
    config: str
    interacting: bool

    @property
    def name(self) -> str:
        return f"{self.config}_{'interacting' if self.interacting else 'isolated'}"

    @property
    def path(self) -> Path:
        return SCENARIO_DIR / f"{self.name}.toml"


CASES = tuple(Case(c, i) for c in CONFIGS for i in (True, False))


def config_of_scenario(raw: dict) -> Config | None:
    """The configuration a scenario (TOML dict) belongs to, from its rotors and observers."""
    names = tuple(r.get("name") for r in raw.get("rotors", []))
    obs = [o.get("name", "") for o in raw.get("components", {}).get("acoustics", {})
           .get("observers", [])]
    moving = any(float(t.get("speed", 0.0)) > 0 for t in raw.get("components", {}).values()
                 if isinstance(t, dict) and t.get("type") == "flight")
    for c in CONFIGS.values():
        if c.name == "coaxial_hover" and moving or c.name == "coaxial_forward" and not moving:
            continue
        if names == c.rotors and any(o.startswith(c.observer_prefix + "_a") for o in obs):
            return c
    return None


# ----- reduced resolution ("--quick", the tests) --------------------------------------------
QUICK = {"step_deg": 3.0, "revolutions": 8.0, "n_elements": {"coaxial": 10, "main": 10, "tail": 8},
         "n_az": 12, "n_r": 4}


def polar_lines(prefix, centre, e_ref, e_perp, r0, r1, n_r, n_az, frame="vehicle"):
    """Observer tables: n_az radial lines of n_r points from r0 to r1 (m) about ``centre`` in
    the plane of the unit vectors e_ref (azimuth 0) and e_perp (azimuth 90 deg)."""
    out = []
    for k in range(n_az):
        a = 2 * math.pi * k / n_az
        d = [math.cos(a) * e_ref[i] + math.sin(a) * e_perp[i] for i in range(3)]
        out.append({"name": f"{prefix}_a{round(math.degrees(a)):03d}", "type": "line",
                    "frame": frame, "n": n_r,
                    "start_m": [centre[i] + r0 * d[i] for i in range(3)],
                    "end_m": [centre[i] + r1 * d[i] for i in range(3)]})
    return out


def quick_overrides(case: Case, raw: dict) -> dict:
    """Scenario overrides for the reduced resolution: coarser step, fewer elements, fewer
    revolutions and observers; geometry, flight, trim targets unchanged."""
    q = QUICK
    ov = {"run.step_deg": q["step_deg"], "run.revolutions": q["revolutions"],
          "components.trim.settle_revs": 3.0}
    shapes = {}
    for i, r in enumerate(raw["rotors"]):
        n = q["n_elements"]["tail" if r["name"] == "tail" else
                            "main" if r["name"] == "main" else "coaxial"]
        ov[f"rotors.{i}.n_elements"] = n
        shapes[r["name"]] = [r["n_blades"], n]
    ac = raw["components"]["acoustics"]
    ov["components.acoustics.rotors"] = {k: shapes[k] for k in ac["rotors"]}
    cfg = CONFIGS[case.config]
    lines = [o for o in ac["observers"] if o["name"].startswith(cfg.observer_prefix + "_a")]
    first = lines[0]
    centre, r0, r1 = _line_geometry(lines)
    e_ref = _unit([first["start_m"][i] - centre[i] for i in range(3)])
    e90 = next(o for o in lines if o["name"].endswith("_a090"))
    e_perp = _unit([e90["start_m"][i] - centre[i] for i in range(3)])
    obs = polar_lines(cfg.observer_prefix, centre, e_ref, e_perp, r0, r1, q["n_r"], q["n_az"])
    obs += [o for o in ac["observers"] if o["name"] in cfg.points]
    ov["components.acoustics.observers"] = obs
    return ov


def _unit(v):
    n = math.sqrt(sum(x * x for x in v))
    return [x / n for x in v]


def _line_geometry(lines):
    """Centre and radii of radial lines (the centre is where opposite lines meet)."""
    a, b = lines[0], lines[len(lines) // 2]          # azimuth 0 and 180 deg
    centre = [(a["start_m"][i] + b["start_m"][i]) / 2 for i in range(3)]
    r0 = math.dist(a["start_m"], centre)
    r1 = math.dist(a["end_m"], centre)
    return centre, r0, r1
