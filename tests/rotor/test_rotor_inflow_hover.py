"""Blade elements + finite-state inflow (co-simulated through the scenario loader) against an
independent blade-element momentum theory for the same rotor in hover."""
import math
from pathlib import Path

import numpy as np
import pytest

from components.rotor import airfoil as af

from .bemt import bemt_hover

pytest.importorskip("components.inflow.component")
from cosim.api import run_scenario  # noqa: E402
from cosim.scenario import load_scenario  # noqa: E402

RHO, C = 1.225, 340.3
SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"


def _ideal_twist_hover(theta_tip_deg=5.0, inflow=None, n_elements=15, step_deg=3.0):
    """Ideal twist theta = theta_tip / (r/R): uniform loading and uniform inflow in BEMT, the
    "uniform-inflow-like" case (Leishman, Principles of Helicopter Aerodynamics, §3.3.6)."""
    x = np.linspace(0.2, 1.0, 17)
    table = [[float(a), theta_tip_deg / a - theta_tip_deg / 0.75] for a in x]
    over = {"rotors.0.twist_table_deg": table, "rotors.0.theta0_deg": theta_tip_deg / 0.75,
            "rotors.0.root_cutout": 1.25, "rotors.0.tip_mach": 0.6, "rotors.0.airfoil": "naca0012",
            "rotors.0.n_elements": n_elements, "rotors.0.spacing": "equal",
            "run.step_deg": step_deg, "rotors.0.inflow": inflow or {}}
    return load_scenario(SCENARIOS / "isolated_hover.toml", overrides=over)


def test_axisymmetric_hover_thrust_and_power_match_blade_element_momentum_theory():
    sc = _ideal_twist_hover(inflow={"max_harmonic": 0})
    rotor = sc.system.components["rotor"]
    samples = []
    sc_revs, per_rev = 8, 120
    run_scenario(None, scenario=sc, revolutions=sc_revs,
                 on_step=lambda s, i, t: samples.append((float(rotor["thrust"]),
                                                          float(rotor["power"]))))
    thrust, power = np.mean(samples[-per_rev:], axis=0)
    m = rotor.model
    theta = math.radians(5.0 / 0.75) + m.twist
    t_ref, p_ref, _ = bemt_hover(m.r, m.dr, m.chord, theta, m.omega, 3, af.load("naca0012"),
                                 RHO, C)
    assert thrust == pytest.approx(t_ref, rel=0.02)
    assert power == pytest.approx(p_ref, rel=0.02)
    # figure of merit FM = T^1.5 / (sqrt(2 rho A) P) in the range of real rotors
    fm = thrust ** 1.5 / (math.sqrt(2 * RHO * math.pi * m.R ** 2) * power)
    assert 0.5 < fm < 0.85
