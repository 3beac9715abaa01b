"""Sweeps: Dask jobs give the serial answers; a failing job is reported, the others finish."""
import csv

import pytest

from cosim.sweep import SweepError, make_jobs, parse_set, run_sweep

SETS = ["components.spring.stiffness=5,9", "components.controller.kp=10,20"]


def test_set_values_parse_as_toml_literals():
    assert parse_set("a.b=1,2.5,true,x") == ("a.b", [1, 2.5, True, "x"])
    assert parse_set('run.order=["a","b"],["b","a"]')[1] == [["a", "b"], ["b", "a"]]
    with pytest.raises(SweepError, match="expected KEY=V1,V2"):
        parse_set("nokey")
    assert [j.overrides for j in make_jobs(SETS, "/tmp")][1] == {
        "components.spring.stiffness": 5, "components.controller.kp": 20}


def test_two_by_two_sweep_on_two_workers_matches_serial_runs(tmp_path):
    par = run_sweep("demo", SETS, tmp_path / "par", workers=2, steps=3000, progress=False)
    ser = run_sweep("demo", SETS, tmp_path / "ser", scheduler="serial", steps=3000,
                    progress=False)
    assert [r["status"] for r in par] == ["ok"] * 4
    for a, b in zip(par, ser):
        for k, v in a.items():
            if k.endswith((".last", ".mean")):
                assert v == b[k], k                    # bit-identical per job
    # and the physics: the static deflection kp x_ref / (k + kp) is approached in every job
    for r in ser:
        k, kp = r["set:components.spring.stiffness"], r["set:components.controller.kp"]
        assert abs(r["mass.x.last"] - kp / (k + kp)) < 0.05
    rows = list(csv.DictReader(open(tmp_path / "par" / "summary.csv")))
    assert len(rows) == 4 and rows[3]["set:components.controller.kp"] == "20"


def test_a_failing_job_is_reported_while_the_others_finish(tmp_path):
    rows = run_sweep("demo", ["components.spring.stiffness=5,-1"], tmp_path, workers=2,
                     steps=500, progress=False)
    assert [r["status"] for r in rows] == ["ok", "failed"]
    assert "components.spring.stiffness" in rows[1]["error"] and "must be >= 0" in rows[1]["error"]
    assert rows[0]["mass.x.last"] > 0


def test_keys_that_vary_together_are_zipped_not_crossed():
    jobs = make_jobs(["a.b,c.d=[1,2],[3,4]", "e=5,6"], "/tmp")
    assert [j.overrides for j in jobs] == [
        {"a.b": 1, "c.d": 2, "e": 5}, {"a.b": 1, "c.d": 2, "e": 6},
        {"a.b": 3, "c.d": 4, "e": 5}, {"a.b": 3, "c.d": 4, "e": 6}]
    with pytest.raises(SweepError, match="each value must be an array of 2 entries"):
        make_jobs(["a.b,c.d=[1,2],3"], "/tmp")
