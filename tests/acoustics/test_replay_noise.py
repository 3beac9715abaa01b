"""Noise for new observers from a recorded run: only the acoustics re-runs, the rotors are played
back, and the observers of the original run hear exactly what they heard then."""
import numpy as np

from cosim.api import run_scenario
from cosim.log import read_log
from cosim.replay import replay

from .test_split import SCENARIO

OBSERVERS = """observers = [
  { name = "ground", type = "plane", origin_m = [-40.0, -40.0, -20.0], edge1_m = [80.0, 0.0, 0.0], edge2_m = [0.0, 80.0, 0.0], n1 = 40, n2 = 25 },
]"""
ORIGINAL = SCENARIO.replace(OBSERVERS, """observers = [
  { name = "side", type = "point", position_m = [30.0, 0.0, -5.0] },
  { name = "below", type = "point", position_m = [0.0, 10.0, -30.0] },
]
output_delay_s = 0.11""")


def test_replaying_only_the_acoustics_with_new_observers_keeps_the_old_ones_bit_identical(tmp_path):
    assert ORIGINAL != SCENARIO
    original = tmp_path / "run.mcap"
    run_scenario(ORIGINAL, log_path=original)
    patch = tmp_path / "more_observers.toml"
    patch.write_text("""[components.acoustics]
observers = [
  { name = "side", type = "point", position_m = [30.0, 0.0, -5.0] },
  { name = "below", type = "point", position_m = [0.0, 10.0, -30.0] },
  { name = "ring", type = "line", start_m = [-60.0, 0.0, -10.0], end_m = [60.0, 0.0, -10.0], n = 5 },
]
""")
    new = tmp_path / "replayed.mcap"
    replay(original, live=["acoustics"], patch_path=patch, out_path=new)
    a = read_log(original).channel("/acoustics/pressure")
    b = read_log(new).channel("/acoustics/pressure")
    assert b["p_total"].shape[1] == 7 and a["p_total"].shape[1] == 2
    assert np.array_equal(b["p_total"][:, :2], a["p_total"])
    assert np.max(np.abs(a["p_total"])) > 0.01                       # a real signal
    # the rotors were played back: their channels are the recorded ones, to the bit
    ra, rb = read_log(original).channel("/rotor/loads"), read_log(new).channel("/rotor/loads")
    for f in ra.fields:
        assert np.array_equal(ra[f], rb[f])


def test_replay_from_a_later_step_gives_the_same_late_pressures(tmp_path):
    # the acoustics restarted at step 20 hears, once every source it can hear was emitted after
    # the restart, what the full run heard: the noise of the last revolutions needs only them
    original = tmp_path / "run.mcap"
    run_scenario(ORIGINAL.replace("revolutions = 1.5", "revolutions = 3"), log_path=original)
    new = tmp_path / "late.mcap"
    _, n = replay(original, live=["acoustics"], out_path=new, start_step=20)
    a = read_log(original).channel("/acoustics/pressure")
    b = read_log(new).channel("/acoustics/pressure")
    assert n == len(a.t) - 1 - 20 and len(b.t) == n + 1
    assert np.allclose(b.t, a.t[20:], rtol=0, atol=1e-12)
    late = b.t >= 0.28            # t_out - r/c after the restart plus the 3-step start-up
    assert late.sum() > 40
    pa, pb = a["p_total"][20:][late], b["p_total"][late]
    scale = np.max(np.abs(pa))
    assert scale > 0.01
    assert np.max(np.abs(pa - pb)) < 1e-9 * scale
    assert np.max(np.abs(a["p_total"][20:][~late] - b["p_total"][~late])) > 1e-3 * scale  # start-up
