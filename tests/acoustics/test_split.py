"""A 1 000-observer grid cut into parts on Dask workers gives exactly the serial noise."""
import numpy as np
import pytest

from cosim.api import run_scenario
from components.acoustics.split import serial_noise, split_noise

SCENARIO = """
[run]
step_deg = 6.0
revolutions = 1.5
[components.flight]
type = "flight"
mode = "wind_tunnel"
speed = 0.0
[[rotors]]
name = "rotor"
n_blades = 3
radius = 5.0
root_cutout = 0.5
chord = 0.4
airfoil = "naca0015"
tip_mach = 0.6
theta0_deg = 6.0
n_elements = 8
rotation = 1
flap = "none"
hub_b = [0.0, 0.0, 0.0]
shaft_b = [0.0, 0.0, 1.0]
[components.acoustics]
type = "acoustics"
rotors = { rotor = [3, 8] }
observers = [
  { name = "ground", type = "plane", origin_m = [-40.0, -40.0, -20.0], edge1_m = [80.0, 0.0, 0.0], edge2_m = [0.0, 80.0, 0.0], n1 = 40, n2 = 25 },
]
"""


@pytest.fixture(scope="module")
def grid_log(tmp_path_factory):
    path = tmp_path_factory.mktemp("grid") / "grid.mcap"
    run_scenario(SCENARIO, log_path=path)
    return path


def test_observer_grid_split_across_two_workers_equals_the_serial_result(grid_log):
    serial = serial_noise(grid_log, "acoustics")
    split = split_noise(grid_log, "acoustics", parts=2, workers=2)
    assert serial.total().shape[0] == 1000 and serial.times.size > 10
    assert np.array_equal(split.times, serial.times)
    for term in ("thickness", "loading"):
        assert np.array_equal(split.pressure["rotor"][term], serial.pressure["rotor"][term]), term
    assert np.max(np.abs(serial.total())) > 0.1          # a real signal, not zeros compared


def test_more_parts_in_this_process_give_the_same_bits(grid_log):
    serial = serial_noise(grid_log, "acoustics")
    split = split_noise(grid_log, "acoustics", parts=7, scheduler="serial")
    assert np.array_equal(split.total(), serial.total())
