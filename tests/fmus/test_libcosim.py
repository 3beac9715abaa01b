"""Another FMI engine, the Open Simulation Platform's libcosim (a Jacobi fixed-step master),
runs our FMUs and a hand-written one, and agrees with our own Jacobi master."""
import numpy as np
import pytest

from components.examples.oscillator import Mass, SpringDamper
from cosim.fmu import FmuComponent, as_fmu_components, scalar_names
from cosim.master import Master, MasterOptions
from cosim.system import System

from .array_component import Rotate, Source
from .fmu_helpers import libcosim_run, quiet_libcosim

libcosimpy = pytest.importorskip("libcosimpy")
from libcosimpy import CosimConstants  # noqa: E402
from libcosimpy.CosimExecution import CosimExecution  # noqa: E402
from libcosimpy.CosimSlave import CosimLocalSlave  # noqa: E402

DT, N_STEPS = 0.01, 80


def system(lag_fmu):
    """Mass on a spring whose force acts through the C actuator lag; rotated time-varying
    vectors (arrays, and a component with two sub-steps per communication step)."""
    comps = [Mass("m", mass=2.0, x0=0.1), SpringDamper("s", stiffness=40.0, damping=0.7),
             FmuComponent("lag", fmu=str(lag_fmu), parameters={"tau": 0.05}),
             Source("src", n=2, omega=5.0),
             Rotate("rot", substeps=2, n=2, angle_deg=40.0, weights=[1.0, -0.5])]
    conns = [("m.x", "s.x"), ("m.v", "s.v"), ("s.force", "lag.u"), ("lag.y", "m.force"),
             ("src.v", "rot.v_b")]
    return comps, conns


def our_jacobi_run(comps, conns):
    sysm = System(comps, conns)
    master = Master(sysm, MasterOptions(dt=DT, method="jacobi"))
    master.initialize(0.0)
    series = {}
    for _ in range(N_STEPS):
        master.step()
        for c in comps:
            for v in c.variables:
                if v.causality in ("output", "local"):
                    for name, x in zip(scalar_names(v.name, v.shape), c.values[v.name].ravel()):
                        series.setdefault((c.name, name), []).append(float(x))
    master.terminate()
    return series


def assert_same(series, reference, rtol):
    assert set(series) == set(reference)
    worst = 0.0
    for key, ref in reference.items():
        a, b = np.array(series[key]), np.array(ref)
        scale = max(np.abs(b).max(), 1e-300)
        err = np.abs(a - b).max() / scale
        if err > rtol:
            print(key, err, a[:4], b[:4])
        worst = max(worst, err)
    assert worst <= rtol, worst


def test_libcosim_runs_our_fmus_like_our_jacobi_master(tmp_path, lag_fmu):
    quiet_libcosim()
    comps, conns = system(lag_fmu)
    reference = our_jacobi_run(comps, conns)
    comps, conns = system(lag_fmu)
    fmus = {name: c.fmu_path for name, c in as_fmu_components(comps, tmp_path).items()}
    execution = CosimExecution.from_step_size(int(round(DT * 1e9)))
    index = {name: execution.add_local_slave(CosimLocalSlave(fmu_path=str(p), instance_name=name))
             for name, p in fmus.items()}
    twins = as_fmu_components(comps, tmp_path / "again")   # for the FMI names of each variable
    for src, dst in conns:
        (a, av), (b, bv) = src.split("."), dst.split(".")
        for x, y in zip(twins[a]._declared[av].scalars, twins[b]._declared[bv].scalars):
            status = execution.connect_real_variables(index[a], x.valueReference,
                                                      index[b], y.valueReference)
            assert status == CosimConstants.success, (src, dst)
    for name, twin in twins.items():   # parameter values given to an FmuComponent (lag's tau)
        for group in twin._declared.values():
            if group.causality == "parameter":
                for sv, value in zip(group.scalars, twin.values[group.name].ravel()):
                    execution.real_initial_value(index[name], sv.valueReference, float(value))
    series = libcosim_run(execution, fmus, N_STEPS)
    assert np.abs(np.array(reference[("m", "x")])).max() > 0.05
    assert_same(series, reference, rtol=1e-9)
