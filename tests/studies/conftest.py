"""One reduced-resolution ("--quick") run of the whole seed 000 study, shared by the tests."""
import pytest


@pytest.fixture(scope="session")
def quick_study(tmp_path_factory):
    from components.studies.seed000 import run_study
    out = tmp_path_factory.mktemp("seed000")
    runs, spl = run_study(out, quick=True, workers=2, echo=None)
    failed = [r for r in runs if r["status"] != "ok"]
    assert not failed, f"cases failed: {failed}"
    return {"dir": out, "runs": runs, "spl": spl,
            "logs": {r["case"]: r["log"] for r in runs}}


@pytest.fixture(scope="session")
def quick_runs(quick_study):
    from components.studies.analysis import load_run
    return {name: load_run(path) for name, path in quick_study["logs"].items()}
