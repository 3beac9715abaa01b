"""The shipped actuator-disk scenarios and `cosim field`."""
import math
from pathlib import Path

import numpy as np
import pytest

from cosim.scenario import load_scenario
from components.inflow.cli import FieldError, averaged_field, main_args_for_test, read_points

ROOT = Path(__file__).resolve().parents[2]
SCEN = ROOT / "scenarios"
W0 = math.sqrt(100.0 / (2 * 1.225 * math.pi))


@pytest.mark.parametrize("name,chi", [("actuator_uniform_hover", 0.0), ("actuator_elliptic_hover", 0.0),
                                      ("actuator_elliptic_skew45", 45.0)])
def test_shipped_actuator_scenarios_load_and_reach_their_flow_state(name, chi):
    sc = load_scenario(str(SCEN / f"{name}.toml"))
    disk = sc.system.components["disk"]
    disk.initialize(0.0)
    assert disk["ct"] == pytest.approx(100.0 / (1.225 * math.pi * 200.0 ** 2), rel=1e-12)
    assert math.degrees(float(disk["chi"])) == pytest.approx(chi, abs=0.01)


def test_the_skew45_free_stream_gives_45_degrees_by_momentum_theory_alone():
    from components.inflow.model import glauert_lambda_m
    ct = 100.0 / (1.225 * math.pi * 200.0 ** 2)
    mu = 3.031 / 200.0
    lam = glauert_lambda_m(ct, mu, 0.0)
    assert math.degrees(math.atan2(mu, lam)) == pytest.approx(45.0, abs=0.01)


def test_cosim_field_writes_the_averaged_field_of_the_disk(tmp_path):
    pts = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, -1.0], [0.4, 0.2, -0.5]])
    v = averaged_field(str(SCEN / "actuator_uniform_hover.toml"), "disk", pts, steps=10)
    assert v[0, 2] == pytest.approx(-W0, rel=0.02)
    assert v[1, 2] == pytest.approx(-W0 * (1 - 1 / math.sqrt(2)), rel=0.02)
    assert v[2, 2] == pytest.approx(-W0 * (1 + 1 / math.sqrt(2)), rel=0.02)
    vt = averaged_field(str(SCEN / "actuator_uniform_hover.toml"), "disk", pts, total=True, steps=10)
    np.testing.assert_allclose(vt, v, rtol=1e-12, atol=1e-12)     # one rotor: total = own
    src = tmp_path / "p.csv"
    src.write_text("x_m,y_m,z_m\n0,0,1\n0.4,0.2,-0.5\n")
    out = tmp_path / "o.csv"
    assert main_args_for_test(["field", str(SCEN / "actuator_uniform_hover.toml"), "--rotor", "disk",
                               "--points", str(src), "-o", str(out), "--steps", "5"]) == 0
    lines = out.read_text().splitlines()
    assert lines[0] == "x_m,y_m,z_m,vx_m_s,vy_m_s,vz_m_s" and len(lines) == 3
    assert float(lines[1].split(",")[5]) == pytest.approx(v[1, 2], rel=1e-9)


def test_cosim_field_rejects_a_bad_points_file_and_an_unknown_rotor(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("x,y,z\n0,0,1\n")
    with pytest.raises(FieldError, match="header x_m,y_m,z_m"):
        read_points(bad)
    bad.write_text("x_m,y_m,z_m\n0,nan,1\n")
    with pytest.raises(FieldError, match="finite"):
        read_points(bad)
    with pytest.raises(FieldError, match="has: disk"):
        averaged_field(str(SCEN / "actuator_uniform_hover.toml"), "upper", np.zeros((1, 3)), steps=2)
