"""A hand-written C FMU (first-order actuator lag) in the loop, and FMUs that are broken."""
import math
import zipfile

import numpy as np
import pytest
from fmpy.validation import validate_fmu

from components.examples.oscillator import Mass, SpringDamper
from cosim.fmu import FmuComponent, FmuError
from cosim.master import Master, MasterOptions, StepError
from cosim.system import ConnectionError_, System

from .fmu_helpers import C_FMU_DIR, compile_c_fmu

F, MASS, TAU, H = 3.0, 2.0, 0.2, 0.01


def test_c_lag_fmu_passes_fmpy_validation(lag_fmu):
    assert validate_fmu(str(lag_fmu)) == []


def velocity_after(n_steps, lag_fmu=None):
    """Mass pushed by a constant force F, through the actuator lag if ``lag_fmu`` is given."""
    mass = Mass("m", mass=MASS)
    if lag_fmu is None:
        mass.values["force"][...] = F
        system = System([mass])
    else:
        lag = FmuComponent("lag", fmu=str(lag_fmu), parameters={"tau": TAU})
        lag.values["u"][...] = F
        system = System([lag, mass], [("lag.y", "m.force")])
    master = Master(system, MasterOptions(dt=H))
    master.initialize(0.0)
    master.run(n_steps)
    master.terminate()
    return float(mass.values["v"])


def test_actuator_lag_delays_the_response_by_its_time_constant(lag_fmu):
    n = 300
    t = n * H
    v_direct = velocity_after(n)
    v_lagged = velocity_after(n, lag_fmu)
    assert v_direct == pytest.approx(F / MASS * t, rel=1e-12)
    # Gauss-Seidel, lag first: the mass feels y_k = F (1 - q^k), q = exp(-h/tau), over step k,
    # so v_n = F/m (t_n - h q (1 - q^n) / (1 - q)) exactly.
    q = math.exp(-H / TAU)
    delay = H * q * (1 - q ** n) / (1 - q)
    assert v_lagged == pytest.approx(F / MASS * (t - delay), rel=1e-12)
    # the velocity ramp is the unlagged one shifted by the time constant (to within a step)
    measured = t - v_lagged * MASS / F
    assert abs(measured - TAU) < H


def test_c_fmu_state_is_kept_in_memory_when_it_cannot_be_serialized(lag_fmu):
    lag = FmuComponent("lag", fmu=str(lag_fmu), parameters={"tau": TAU})
    lag.values["u"][...] = 1.0
    lag.initialize(0.0)
    lag.step(0.0, H)
    saved = lag.get_state()
    outputs = []
    for k in range(1, 4):
        lag.step(k * H, H)
        outputs.append(float(lag.values["y"]))
    lag.set_state(saved)
    again = []
    for k in range(1, 4):
        lag.step(k * H, H)
        again.append(float(lag.values["y"]))
    assert again == outputs
    other = FmuComponent("lag2", fmu=str(lag_fmu))
    other.initialize(0.0)
    with pytest.raises(FmuError, match="belongs to another instance.*canSerializeFMUstate is false"):
        other.set_state(saved)
    lag.terminate()
    other.terminate()


def test_failing_do_step_stops_the_run_naming_fmu_time_and_status(lag_fmu):
    lag = FmuComponent("lag", fmu=str(lag_fmu), parameters={"fail_at": 0.05})
    mass = Mass("m", mass=MASS)
    master = Master(System([lag, mass], [("lag.y", "m.force")]), MasterOptions(dt=H))
    master.initialize(0.0)
    with pytest.raises(StepError) as info:
        master.run(10)
    text = str(info.value)
    assert "FMU 'lag' (lag.fmu" in text and "fmi2Error" in text
    assert "fmi2DoStep(t = 0.05 s" in text and "actuator failure at t = 0.05 s" in text
    assert info.value.step == 6
    master.terminate()


def _variant(tmp_path, name, old, new):
    xml = (C_FMU_DIR / "modelDescription.xml").read_text()
    assert old in xml
    return compile_c_fmu(tmp_path, xml.replace(old, new), name=name)


def test_guid_mismatch_is_reported_with_the_fmus_own_message(tmp_path):
    path = _variant(tmp_path, "guid.fmu", "{8c4e810f-3df3-4a00-8276-176fa3c9f003}",
                    "{00000000-0000-0000-0000-000000000000}")
    lag = FmuComponent("lag", fmu=str(path))
    with pytest.raises(FmuError, match=r"guid\.fmu.*fmi2Instantiate.*GUID mismatch"):
        lag.initialize(0.0)


def test_model_exchange_only_fmu_is_refused(tmp_path):
    path = _variant(tmp_path, "me.fmu", "<CoSimulation", "<ModelExchange")
    with pytest.raises(FmuError, match=r"me\.fmu.*model exchange only.*co-simulation FMU"):
        FmuComponent("lag", fmu=str(path))


def test_missing_corrupt_and_foreign_platform_fmus_are_refused(tmp_path, lag_fmu):
    with pytest.raises(FmuError, match=r"nope\.fmu.*no such file"):
        FmuComponent("a", fmu=str(tmp_path / "nope.fmu"))
    junk = tmp_path / "junk.fmu"
    junk.write_bytes(b"this is not a zip archive")
    with pytest.raises(FmuError, match=r"junk\.fmu.*not a zip archive"):
        FmuComponent("a", fmu=str(junk))
    empty = tmp_path / "empty.fmu"
    with zipfile.ZipFile(empty, "w") as z:
        z.writestr("readme.txt", "no model description")
    with pytest.raises(FmuError, match=r"empty\.fmu.*cannot read modelDescription\.xml"):
        FmuComponent("a", fmu=str(empty))
    windows = tmp_path / "windows.fmu"
    with zipfile.ZipFile(lag_fmu) as src, zipfile.ZipFile(windows, "w") as dst:
        dst.writestr("modelDescription.xml", src.read("modelDescription.xml"))
        dst.writestr("binaries/win64/lag.dll", b"MZ")
    with pytest.raises(FmuError, match=r"windows\.fmu.*no binary for this platform.*win64"):
        FmuComponent("a", fmu=str(windows))


def test_connections_are_checked_against_the_model_description(lag_fmu):
    lag = FmuComponent("lag", fmu=str(lag_fmu))
    system = System([lag, Mass("m", mass=MASS), SpringDamper("s", stiffness=1.0)])
    with pytest.raises(ConnectionError_, match="no variable 'yy'.*outputs are: y"):
        system.connect("lag.yy", "m.force")
    with pytest.raises(ConnectionError_, match="unit mismatch.*'lag.y' is in 'N'.*'m'"):
        system.connect("lag.y", "s.x")
    with pytest.raises(ConnectionError_, match="'lag.u' is an input, not an output"):
        system.connect("lag.u", "m.force")
    with pytest.raises(FmuError, match=r"lag\.fmu.*no variable 'yy'.*did you mean: y"):
        lag.variable("yy")


def test_unreadable_unit_needs_an_explicit_unit(tmp_path):
    path = _variant(tmp_path, "degc.fmu", 'description="commanded force">\n      <Real start="0" unit="N"/>',
                    'description="commanded force">\n      <Real start="0" unit="degC"/>')
    with pytest.raises(FmuError, match=r"'u' has unit 'degC'.*units = \{'u' = \"...\"\}"):
        FmuComponent("lag", fmu=str(path))
    lag = FmuComponent("lag", fmu=str(path), units={"u": "N"})
    assert lag.variable("u").unit == "N"


def test_each_fmus_log_messages_reach_its_own_component(lag_fmu):
    failing = FmuComponent("failing", fmu=str(lag_fmu), parameters={"fail_at": 0.0})
    failing.initialize(0.0)
    healthy = FmuComponent("healthy", fmu=str(lag_fmu))   # instantiated after the failing one
    healthy.initialize(0.0)
    with pytest.raises(FmuError, match=r"FMU 'failing'.*the FMU logged: .*actuator failure"):
        failing.step(0.0, H)
    healthy.step(0.0, H)
    assert not healthy._messages
    failing.terminate()
    healthy.terminate()
