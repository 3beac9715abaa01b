"""The command line end to end on the demo scenario, checked against its closed form."""
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np

from cosim.cli import main
from cosim.log import read_log

REPO = Path(__file__).resolve().parents[2]


def test_run_demo_then_inspect_export_summary(tmp_path, capsys):
    log = tmp_path / "demo.mcap"
    assert main(["run", "demo", "-o", str(log), "--quiet"]) == 0
    data = read_log(log)
    ch = data.channel("/mass/state")
    # m x'' + 3 x' + 25 x = 20: x settles at 0.8 m; check the run against the closed form
    t = ch.t
    wn, zeta = 5.0, 0.3
    wd = wn * math.sqrt(1 - zeta ** 2)
    exact = 0.8 * (1 - np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta / math.sqrt(1 - zeta ** 2)
                                                  * np.sin(wd * t)))
    assert np.max(np.abs(ch["x"] - exact)) < 5e-3
    capsys.readouterr()
    assert main(["summary", str(log), "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert abs(s["mass"]["x"]["last"] - 0.8) < 1e-5 and s["mass"]["x"]["unit"] == "m"
    assert main(["inspect", str(log)]) == 0
    out = capsys.readouterr().out
    assert "/mass/state" in out and "10001" in out
    csv = tmp_path / "m.csv"
    assert main(["export", str(log), "--channel", "/mass/state", "-o", str(csv)]) == 0
    table = np.loadtxt(csv, delimiter=",", skiprows=1)
    assert np.array_equal(table[:, 2], ch["x"])           # %.17g: exact round trip
    npz = tmp_path / "m.npz"
    assert main(["export", str(log), "--channel", "/mass/state", "--format", "npz",
                 "-o", str(npz)]) == 0
    assert np.array_equal(np.load(npz)["v"], ch["v"])


def test_steps_option_and_unknown_channel_error(tmp_path, capsys):
    log = tmp_path / "short.mcap"
    assert main(["run", "demo", "-o", str(log), "--quiet", "--steps", "20"]) == 0
    assert len(read_log(log).channel("/mass/state").t) == 21
    assert main(["export", str(log), "--channel", "/nope"]) == 2
    assert "no channel '/nope'" in capsys.readouterr().err
