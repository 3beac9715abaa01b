"""Built FMUs are valid FMI 2.0 co-simulation FMUs that a foreign master simulates correctly."""
import math
import zipfile
import xml.etree.ElementTree as ET

import fmpy
import numpy as np
import pytest
from fmpy.validation import validate_fmu

from fmus.build import BuildError, build_fmu

from .fmu_helpers import EXAMPLES


@pytest.mark.parametrize("type_name", sorted(EXAMPLES))
def test_each_example_fmu_passes_fmpy_validation(example_fmus, type_name):
    assert validate_fmu(str(example_fmus[type_name])) == []


def test_array_component_fmu_passes_validation_with_flattened_names_and_units(tmp_path):
    path = build_fmu("tests.fmus.array_component:Rotate", {"n": 2, "angle_deg": 30.0, "weights": [1.0, 0.5]},
                     tmp_path, name="rot")
    assert validate_fmu(str(path)) == []
    md = fmpy.read_model_description(str(path))
    names = [v.name for v in md.modelVariables]
    # row-major, 0-based element names; structural parameters under params.
    assert names[:2] == ["params.n", "params.angle_deg"]
    assert [n for n in names if n.startswith("v_b[")] == [
        f"v_b[{i},{k}]" for i in range(2) for k in range(3)]
    assert "params.weights[1]" in names
    by_name = {v.name: v for v in md.modelVariables}
    assert by_name["v_g[1,2]"].unit == "m/s" and by_name["v_g[1,2]"].causality == "output"
    assert "rotated vectors in G" in by_name["v_g[1,2]"].description
    assert by_name["params.n"].type == "Integer" and by_name["steps"].causality == "local"
    root = ET.fromstring(zipfile.ZipFile(path).read("modelDescription.xml"))
    assert {u.get("name") for u in root.iter("Unit")} == {"m/s", "1"}


def _simulate(path, start_values, t_end=0.5, h=0.01):
    return fmpy.simulate_fmu(str(path), start_time=0.0, stop_time=t_end, step_size=h,
                             output_interval=h, start_values=start_values)


def test_mass_fmu_simulated_by_fmpy_follows_constant_force_parabola(example_fmus):
    p, F = EXAMPLES["mass"], 3.0
    r = _simulate(example_fmus["mass"], {"force": F})
    t = r["time"]
    x = p["x0"] + p["v0"] * t + 0.5 * F / p["mass"] * t ** 2   # exact for a constant force
    np.testing.assert_allclose(r["x"], x, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(r["v"], p["v0"] + F / p["mass"] * t, rtol=1e-12, atol=1e-14)


def test_first_order_fmu_simulated_by_fmpy_follows_exponential(example_fmus):
    p, u = EXAMPLES["first_order"], 0.7
    r = _simulate(example_fmus["first_order"], {"u": u})
    t = r["time"][1:]
    target = p["gain"] * u
    y = target + (p["y0"] - target) * np.exp(-t / p["tau"])
    np.testing.assert_allclose(r["y"][1:], y, rtol=1e-12)


@pytest.mark.parametrize("type_name, inputs, output, expected", [
    ("spring_damper", {"x": 0.2, "v": -0.1}, "force", -40.0 * 0.2 - 0.7 * -0.1),
    ("pd_controller", {"x": 0.2, "v": -0.1}, "force", 12.0 * (0.25 - 0.2) - 1.5 * -0.1),
    ("gain", {"u": 0.4}, "y", -3.0 * 0.4),
])
def test_feedthrough_fmus_simulated_by_fmpy_give_their_algebraic_output(
        example_fmus, type_name, inputs, output, expected):
    r = _simulate(example_fmus[type_name], inputs, t_end=0.05)
    assert r[output][-1] == pytest.approx(expected, rel=1e-14)


def test_unknown_type_and_bad_parameters_are_clear_errors(tmp_path):
    with pytest.raises(BuildError, match="no component type 'masss'.*mass"):
        build_fmu("masss", {}, tmp_path)
    with pytest.raises(BuildError, match="FMU 'm'.*'mass' rejects its parameters"):
        build_fmu("mass", {}, tmp_path, name="m")


def test_fmu_brings_its_own_rotorcosim_code(example_fmus, tmp_path):
    """In a fresh Python that has not imported rotorcosim, the FMU runs on the copy of cosim/ and
    components/ in its resources/ (it needs numpy, not an installed rotorcosim)."""
    import os
    import subprocess
    import sys
    code = ("import sys, fmpy\n"
            f"r = fmpy.simulate_fmu({str(example_fmus['mass'])!r}, stop_time=0.1, step_size=0.1,"
            " start_values={'force': 1.0})\n"
            "print(r['x'][-1]); print(sys.modules['cosim'].__file__)\n")
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=env, check=True,
                         capture_output=True, text=True).stdout.split()
    p = EXAMPLES["mass"]
    assert float(out[0]) == pytest.approx(p["x0"] + p["v0"] * 0.1 + 0.5 / p["mass"] * 0.01, rel=1e-12)
    assert out[1].endswith(os.path.join("resources", "cosim", "__init__.py"))


def test_exit_workaround_finds_pythonfmus_static_state_like_nm(tmp_path):
    import shutil
    import subprocess
    from pathlib import Path
    import pythonfmu
    from fmus.slave.pythonfmu_exit import SYMBOL, symbol_offset
    if shutil.which("nm") is None:
        pytest.skip("no nm (binutils) to compare with")
    binary = Path(pythonfmu.__file__).parent / "resources/binaries/linux64/libpythonfmu-export.so"
    listing = subprocess.run(["nm", str(binary)], capture_output=True, text=True, check=True).stdout
    (line,) = [l for l in listing.splitlines() if l.endswith(" " + SYMBOL.decode())]
    assert symbol_offset(binary.read_bytes(), SYMBOL) == int(line.split()[0], 16)
