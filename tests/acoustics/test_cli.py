"""`cosim noise`: the CSV it writes reproduces the ANOPP2 reference; bad input gets a clear error."""
import argparse
import csv
import json
from pathlib import Path

import numpy as np
import pytest

from components.acoustics.cli import register

REF = Path("/work/shared/references/anopp2_crotor")


def _run(argv):
    parser = argparse.ArgumentParser(prog="cosim")
    register(parser.add_subparsers())
    args = parser.parse_args(argv)
    return args.func(args)


def test_noise_command_writes_csv_matching_anopp2(tmp_path):
    out = tmp_path / "out.csv"
    ref = np.loadtxt(REF / "anopp2_stationary_theta0_rpm1400.csv", delimiter=",", skiprows=1)
    t0, t1 = ref[10, 0], ref[200, 0]
    rc = _run(["noise", str(REF / "case.json"), "--case", "rpm1400", "--observer",
               "stationary_observer_theta_0deg", "--times", f"{t0}:{t1}:64",
               "--radial-integration", "trapezoid", "-o", str(out)])
    assert rc == 0
    rows = list(csv.reader(out.open()))
    assert rows[0] == ["observer", "time_s", "p_thickness_Pa", "p_loading_Pa", "p_total_Pa"]
    data = np.array([[float(x) for x in r[1:]] for r in rows[1:]])
    assert data.shape == (64, 4)
    ref_T = np.interp(data[:, 0], ref[:, 0], ref[:, 1])
    ref_L = np.interp(data[:, 0], ref[:, 0], ref[:, 2])
    assert np.max(np.abs(data[:, 1] - ref_T)) < 0.005 * np.ptp(ref[:, 1])
    assert np.max(np.abs(data[:, 2] - ref_L)) < 0.005 * np.ptp(ref[:, 2])
    assert np.allclose(data[:, 3], data[:, 1] + data[:, 2])


def test_moving_observer_and_loads_by_azimuth_additions(tmp_path):
    """A case with one steady load written as loads_by_azimuth (8 equal azimuths) gives the
    same result as the steady form; a moving observer at the hub velocity hears a periodic signal."""
    d = json.loads((REF / "case.json").read_text())
    c = d["cases"][5]
    steady = {k: c[k] for k in ("thrust_per_span_N_m", "torque_force_per_span_N_m")}
    c2 = {"id": "lba", "omega_rad_s": c["omega_rad_s"],
          "loads_by_azimuth": {k: [v] * 8 for k, v in steady.items()}}
    d["cases"] = [c, c2]
    d["observers"]["riding"] = {"position_m": [10.0, 0.0, -3.0], "moving": True}
    path = tmp_path / "case.json"
    path.write_text(json.dumps(d))
    outs = []
    for cid in (c["id"], "lba"):
        out = tmp_path / f"{cid}.csv"
        assert _run(["noise", str(path), "--case", cid, "--observer", "riding", "-o", str(out)]) == 0
        outs.append(np.loadtxt(out, delimiter=",", skiprows=1, usecols=(1, 2, 3, 4)))
    assert np.allclose(outs[0], outs[1], rtol=0, atol=1e-9 * np.ptp(outs[0][:, 3]))
    # periodic in one blade-passing period for the co-moving observer: ends match the start
    p = outs[0][:, 3]
    assert abs(p[-1] + (p[1] - p[0]) - p[0]) < 2e-2 * np.ptp(p)


@pytest.mark.parametrize("argv,msg", [
    (["--case", "nope"], "no case with id 'nope'"),
    (["--observer", "ghost"], "no observer 'ghost'"),
    (["--times", "1:0:5"], "T1 > T0"),
])
def test_noise_command_bad_arguments_get_clear_errors(tmp_path, capsys, argv, msg):
    rc = _run(["noise", str(REF / "case.json"), *argv, "-o", str(tmp_path / "x.csv")])
    assert rc == 2
    assert msg in capsys.readouterr().err


def test_case_file_missing_field_is_named(tmp_path, capsys):
    d = json.loads((REF / "case.json").read_text())
    del d["rotor"]["chord_m"]
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(d))
    assert _run(["noise", str(path), "-o", str(tmp_path / "x.csv")]) == 2
    assert "rotor.chord_m" in capsys.readouterr().err


def test_radial_integration_from_the_file_equals_the_command_line_choice(tmp_path):
    """rotor.radial_integration = "trapezoid" in the file (element widths then unused and
    optional) gives the same CSV as --radial-integration trapezoid on the original file."""
    d = json.loads((REF / "case.json").read_text())
    d["rotor"]["radial_integration"] = "trapezoid"
    del d["rotor"]["element_width_m"]
    path = tmp_path / "case.json"
    path.write_text(json.dumps(d))
    common = ["--case", "rpm0200", "--observer", "stationary_observer_theta_minus45deg"]
    a, b, c = tmp_path / "a.csv", tmp_path / "b.csv", tmp_path / "c.csv"
    assert _run(["noise", str(path), *common, "-o", str(a)]) == 0
    assert _run(["noise", str(REF / "case.json"), *common, "--radial-integration", "trapezoid", "-o", str(b)]) == 0
    assert _run(["noise", str(REF / "case.json"), *common, "-o", str(c)]) == 0
    pa, pb, pc = (np.loadtxt(f, delimiter=",", skiprows=1, usecols=(3,)) for f in (a, b, c))
    assert np.array_equal(pa, pb)
    assert not np.allclose(pa, pc, rtol=1e-3)


def test_unknown_radial_integration_is_named_with_the_valid_values(tmp_path, capsys):
    d = json.loads((REF / "case.json").read_text())
    d["rotor"]["radial_integration"] = "simpson"
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(d))
    assert _run(["noise", str(path), "-o", str(tmp_path / "x.csv")]) == 2
    err = capsys.readouterr().err
    assert "rotor.radial_integration" in err and "'trapezoid'" in err
