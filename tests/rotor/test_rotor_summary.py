"""Last-revolution rotor/trim summary of a recorded run (issue 4 `cosim summary --json` keys)."""
import math
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("components.inflow.component")
from components.rotor.summary import rotor_summary  # noqa: E402
from cosim.api import run_scenario  # noqa: E402
from cosim.log import read_log  # noqa: E402

SCEN = Path(__file__).resolve().parents[2] / "scenarios"


def test_summary_averages_the_last_revolution_and_forms_coefficients(tmp_path):
    log_path = tmp_path / "coax.mcap"
    over = {"run.step_deg": 6.0, "rotors.0.n_elements": 12, "rotors.1.n_elements": 12}
    seen = []
    system = run_scenario(str(SCEN / "coaxial_hover_noninteracting.toml"), revolutions=2.5,
                          log_path=log_path, overrides=over,
                          on_step=lambda s, i, t: seen.append(float(s.components["upper"]
                                                                    ["thrust"])))
    s = rotor_summary(read_log(log_path))
    up = s["rotors"]["upper"]
    assert up["thrust_N"] == pytest.approx(np.mean(seen[-60:]), rel=1e-12)
    rotor = system.components["upper"].model
    rho, area, vtip = 1.225, math.pi * rotor.R ** 2, rotor.omega * rotor.R
    assert up["CT"] == pytest.approx(up["thrust_N"] / (rho * area * vtip ** 2), rel=1e-12)
    assert up["figure_of_merit"] == pytest.approx(up["CT"] ** 1.5 / (math.sqrt(2) * up["CP"]))
    assert 0.0 < up["induced_power_W"] < up["power_W"]
    assert up["controls_deg"]["collective"] == pytest.approx(8.0)
    assert set(s["trim"]) >= {"converged", "iterations", "residuals"}
    assert set(s["trim"]["residuals"]) == {"total_thrust", "yaw_balance"}
