"""Fixtures: FMUs of the example components, and the hand-written C FMU compiled with gcc."""
import pytest

from fmus.build import build_fmu

from .fmu_helpers import EXAMPLES, compile_c_fmu


@pytest.fixture(scope="session")
def example_fmus(tmp_path_factory):
    out = tmp_path_factory.mktemp("example_fmus")
    return {t: build_fmu(t, p, out) for t, p in EXAMPLES.items()}


@pytest.fixture(scope="session")
def lag_fmu(tmp_path_factory):
    return compile_c_fmu(tmp_path_factory.mktemp("c_fmu"))
