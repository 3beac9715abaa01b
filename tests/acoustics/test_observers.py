"""Observer sets: geometry of lines, planes, spheres, hemispheres; frames; clear errors."""
import numpy as np
import pytest

from components.acoustics.f1a import AcousticsError
from components.acoustics.observers import build_observers


def test_observer_grids_have_the_requested_geometry():
    obs = build_observers([
        {"name": "p", "position_m": [1, 2, 3]},
        {"name": "l", "type": "line", "start_m": [0, 0, 0], "end_m": [10, 0, 0], "n": 11},
        {"name": "pl", "type": "plane", "origin_m": [-5, -5, -2], "edge1_m": [10, 0, 0],
         "edge2_m": [0, 10, 0], "n1": 3, "n2": 5, "frame": "vehicle"},
        {"name": "s", "type": "sphere", "center_m": [0, 0, 1], "radius_m": 7.0,
         "azimuth_deg": [0, 315, 8], "elevation_deg": [-90, 90, 7]},
        {"name": "h", "type": "hemisphere", "center_m": [0, 0, 0], "radius_m": 3.0},
    ])
    assert len(obs.positions) == 1 + 11 + 15 + 56 + 360
    l = obs.group("l")
    assert np.allclose(obs.positions[l.start:l.start + l.size, 0], np.arange(11.0))
    pl = obs.group("pl")
    assert pl.shape == (3, 5) and np.all(obs.moving[pl.start:pl.start + pl.size])
    assert not np.any(obs.moving[:pl.start])
    assert np.allclose(obs.positions[pl.start + 1], [-5, -2.5, -2])     # row-major [n1, n2]
    s = obs.group("s")
    sp = obs.positions[s.start:s.start + s.size]
    assert np.allclose(np.linalg.norm(sp - [0, 0, 1], axis=1), 7.0)
    assert np.allclose(sp.reshape(7, 8, 3)[3, 2], [0, 7, 1])             # elevation 0, azimuth 90
    h = obs.group("h")
    hp = obs.positions[h.start:h.start + h.size]
    assert np.all(hp[:, 2] <= 1e-12) and np.isclose(hp[:, 2].min(), -3.0)  # lower side by default
    assert len(obs.names()) == len(obs.positions)


@pytest.mark.parametrize("spec,msg", [
    ({"type": "cube"}, "type 'cube' is not one of"),
    ({"type": "line", "start_m": [0, 0], "end_m": [1, 0, 0], "n": 3}, "start_m must be three"),
    ({"type": "sphere", "center_m": [0, 0, 0], "radius_m": 1, "azimuth_deg": [0, 90]}, "azimuth_deg must be"),
    ({"type": "point", "position_m": [0, 0, 0], "frame": "rotor"}, "frame must be"),
])
def test_bad_observer_tables_name_the_key(spec, msg):
    with pytest.raises(AcousticsError, match=msg):
        build_observers([spec])
