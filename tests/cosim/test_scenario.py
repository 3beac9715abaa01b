"""Every kind of bad scenario gives one error naming the file, line, key path and what is valid."""
import subprocess
import sys
from pathlib import Path

import pytest

from cosim.schema import ScenarioError
from cosim.scenario import load_scenario

REPO = Path(__file__).resolve().parents[2]
DEMO = (REPO / "scenarios" / "demo.toml").read_text()


def _error(tmp_path, text) -> ScenarioError:
    p = tmp_path / "bad.toml"
    p.write_text(text)
    with pytest.raises(ScenarioError) as e:
        load_scenario(p)
    assert str(p) in str(e.value)
    return e.value


def test_demo_scenario_loads_with_expected_timing():
    sc = load_scenario(REPO / "scenarios" / "demo.toml")
    assert sc.options.dt == 0.001 and sc.n_steps == 10000
    assert list(sc.system.components) == ["mass", "spring", "controller"]


def test_unknown_key_names_key_path_line_and_valid_keys(tmp_path):
    e = _error(tmp_path, DEMO.replace("stiffness = 5.0", "stifness = 5.0"))
    assert e.key == "components.spring.stifness"
    assert "valid keys here: damping, stiffness" in str(e)
    assert e.line == DEMO.splitlines().index("stiffness = 5.0     # N/m") + 1


def test_missing_key_says_what_is_needed(tmp_path):
    e = _error(tmp_path, DEMO.replace("mass = 1.0          # kg\n", ""))
    assert e.key == "components.mass" and "missing key 'mass'" in str(e) and "in kg" in str(e)


def test_wrong_type_names_the_expected_type(tmp_path):
    e = _error(tmp_path, DEMO.replace("kp = 20.0", 'kp = "twenty"'))
    assert e.key == "components.controller.kp" and "not a number with a unit" in str(e)
    e = _error(tmp_path, DEMO.replace('master = "gauss-seidel"', "master = 3"))
    assert e.key == "run.master" and "expected a string" in str(e)


def test_bad_unit_and_incompatible_unit(tmp_path):
    e = _error(tmp_path, DEMO.replace("mass = 1.0          # kg", 'mass = "1.0 stone"'))
    assert "unknown unit 'stone'" in str(e)
    e = _error(tmp_path, DEMO.replace("mass = 1.0          # kg", 'mass = "1.0 m"'))
    assert "unit 'm' (m) cannot be used here: this key is in kg" in str(e)


def test_quantity_with_unit_is_converted_on_load(tmp_path):
    p = tmp_path / "ok.toml"
    p.write_text(DEMO.replace("mass = 1.0          # kg", 'mass = "500 g"'))
    assert load_scenario(p).system.components["mass"].params["mass"] == pytest.approx(0.5)


def test_negative_value_is_refused(tmp_path):
    e = _error(tmp_path, DEMO.replace("mass = 1.0          # kg", "mass = -1.0"))
    assert e.key == "components.mass.mass" and "must be positive" in str(e)


def test_unknown_component_type_lists_known_types(tmp_path):
    e = _error(tmp_path, DEMO.replace('type = "mass"', 'type = "masss"'))
    assert e.key == "components.mass.type" and "unknown component type 'masss'" in str(e)
    assert "spring_damper" in str(e)


def test_unknown_signal_in_connection_lists_the_outputs(tmp_path):
    e = _error(tmp_path, DEMO.replace('from = "spring.force"', 'from = "spring.forse"'))
    assert e.key.startswith("connections[") and "no variable 'forse'" in str(e)
    assert "its outputs are: force" in str(e)


def test_unit_mismatch_in_connection(tmp_path):
    e = _error(tmp_path, DEMO.replace('from = "mass.v"\nto = "spring.v"',
                                      'from = "mass.v"\nto = "spring.x"'))
    assert "unit mismatch" in str(e)


def test_unknown_section_and_bad_toml(tmp_path):
    e = _error(tmp_path, DEMO + "\n[wind]\nspeed = 3\n")
    assert "unknown section 'wind'" in str(e) and "run" in str(e)
    e = _error(tmp_path, DEMO.replace("[run]", "[run"))
    assert "not valid TOML" in str(e) and e.line is not None


def test_cycles_error_option_reports_the_cycle(tmp_path):
    e = _error(tmp_path, DEMO.replace('master = "gauss-seidel"',
                                      'master = "gauss-seidel"\ncycles = "error"'))
    assert "cycle mass -> spring -> mass" in str(e)


def test_bad_scenario_on_the_command_line_prints_one_line_and_no_traceback(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text(DEMO.replace("stiffness = 5.0", "stiffness = -5.0"))
    r = subprocess.run([sys.executable, "-m", "cosim.cli", "run", str(p), "--quiet"],
                       capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 2
    assert "Traceback" not in r.stderr
    assert "[components.spring.stiffness]: must be >= 0.0" in r.stderr


@pytest.mark.parametrize("path", sorted((REPO / "scenarios").rglob("*.toml")),
                         ids=lambda p: p.relative_to(REPO / "scenarios").as_posix())
def test_toml_writer_round_trips_every_shipped_scenario(path):
    import tomllib
    from cosim.tomlwrite import dump_toml
    raw = tomllib.loads(path.read_text())
    assert tomllib.loads(dump_toml(raw)) == raw


def test_overrides_are_in_the_scenario_text_the_log_stores(tmp_path):
    import tomllib
    sc = load_scenario(REPO / "scenarios" / "demo.toml",
                       overrides={"components.spring.stiffness": 9.0})
    assert tomllib.loads(sc.text)["components"]["spring"]["stiffness"] == 9.0
    assert load_scenario(sc.text).system.components["spring"].params["stiffness"] == 9.0
