"""Shared builders for the orchestrator tests: a mass on a spring-damper, split in two."""
import math

from cosim.master import Master, MasterOptions
from cosim.system import System
from components.examples.oscillator import Mass, SpringDamper


def oscillator_system(k=4.0, c=0.4, m=1.0, x0=1.0, mass_substeps=1):
    return System([Mass("mass", mass=m, x0=x0, substeps=mass_substeps),
                   SpringDamper("spring", stiffness=k, damping=c)],
                  [("mass.x", "spring.x"), ("mass.v", "spring.v"),
                   ("spring.force", "mass.force")])


def exact_position(t, k=4.0, c=0.4, m=1.0, x0=1.0):
    """Underdamped m x'' + c x' + k x = 0, x(0) = x0, x'(0) = 0."""
    z = c / (2 * m)
    wd = math.sqrt(k / m - z * z)
    return x0 * math.exp(-z * t) * (math.cos(wd * t) + z / wd * math.sin(wd * t))


def run_positions(dt, t_end, method="gauss-seidel", iterations=1, recorder=None, **kw):
    system = oscillator_system(**kw)
    master = Master(system, MasterOptions(dt=dt, method=method, iterations=iterations,
                                          tolerance=1e-12), recorder=recorder)
    master.initialize(0.0)
    xs = [float(system.components["mass"]["x"])]
    for _ in range(round(t_end / dt)):
        master.step()
        xs.append(float(system.components["mass"]["x"]))
    return xs, master
