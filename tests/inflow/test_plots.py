"""Plots run on a component and show what the numbers say."""
import math

import numpy as np

from cosim.schema import validate
from components.inflow.actuator import ActuatorDisk
from components.inflow.plots import axis_profile, plot_axis_profile, plot_disk_inflow


def test_plots_of_the_uniform_hover_disk_are_written_and_the_axis_profile_doubles(tmp_path):
    d = ActuatorDisk("disk", **validate(dict(radius=1.0, thrust=100.0, n_order=9), ActuatorDisk.params_schema))
    d.initialize(0.0)
    plot_disk_inflow(d, tmp_path / "disk.png", n_r=8, n_psi=13)
    plot_axis_profile(d, tmp_path / "axis.png")
    assert (tmp_path / "disk.png").stat().st_size > 5000 and (tmp_path / "axis.png").stat().st_size > 5000
    z, vz = axis_profile(d, (-20.0, 20.0), n=41)
    w0 = math.sqrt(100.0 / (2 * 1.225 * math.pi))
    assert -vz[0] / w0 > 1.95 and -vz[-1] / w0 < 0.01 and np.all(np.diff(-vz) <= 1e-9)
