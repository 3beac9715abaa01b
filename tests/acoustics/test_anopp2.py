"""Compact F1A against NASA ANOPP2 (CROTOR propeller, 11 speeds, 2 observers)."""
from pathlib import Path

import numpy as np
import pytest

from components.acoustics.case import bpf_period, load_case, run_case, trapezoid_weights

REF = Path("/work/shared/references/anopp2_crotor")
# ANOPP2's compact acoustic data line has its nodes at the stations and integrates between them
# by the trapezoidal rule (nothing between the hub and the first station, or the last station and
# the tip). The file's element_width_m (reaching the hub and the tip) are AcousticAnalogies.jl's
# get_dradii, which that suite integrates with: most likely why it needs 4.5 % at 200 rpm off the
# plane (the same widths give us 4.7 %).
CASE = load_case(REF / "case.json", radial_integration="trapezoid")
# achieved: thickness <= 0.39 %, loading <= 0.23 % of peak-to-peak (both at 2200 rpm in the plane;
# 200 rpm at -45 deg: 0.011 %)
TOL_THICKNESS, TOL_LOADING = 0.005, 0.003


@pytest.mark.parametrize("entry", CASE.cases, ids=[c["id"] for c in CASE.cases])
@pytest.mark.parametrize("obs", sorted(CASE.observers))
def test_compact_f1a_matches_anopp2_within_half_a_percent_of_peak_to_peak(entry, obs):
    """max |p - p_ref| over one blade-passing period (128 points) within 0.5 % (thickness) and
    0.3 % (loading) of the reference peak-to-peak, in every case (the source suite's bound is
    1 %, and 4.5 % for the 200 rpm loading off the rotor plane)."""
    ref = np.loadtxt(REF / entry["reference_files"][obs], delimiter=",", skiprows=1)
    t0 = ref[0, 0]
    t = t0 + np.arange(128) * bpf_period(CASE, entry) / 128
    pT_ref = np.interp(t, ref[:, 0], ref[:, 1])
    pL_ref = np.interp(t, ref[:, 0], ref[:, 2])
    pT, pL = run_case(CASE, entry, CASE.observers[obs], t)
    err_T = np.max(np.abs(pT - pT_ref)) / np.ptp(pT_ref)
    err_L = np.max(np.abs(pL - pL_ref)) / np.ptp(pL_ref)
    assert err_T <= TOL_THICKNESS, err_T
    assert err_L <= TOL_LOADING, err_L


def test_element_integration_of_the_same_file_differs_from_anopp2_at_200_rpm_off_the_plane():
    """The near-field mean at 200 rpm, -45 deg, is -12 x the peak-to-peak: the 8.5 mm of root
    span (largest chord, negative loads) that the element widths add to the data line moves it
    by 0.3 %, i.e. 4.7 % of peak-to-peak. Guards the diagnosis, not a requirement."""
    elements = load_case(REF / "case.json")
    assert elements.radial_integration == "elements"
    entry = elements.entry("rpm0200")
    obs = elements.observers["stationary_observer_theta_minus45deg"]
    ref = np.loadtxt(REF / entry["reference_files"][obs.name], delimiter=",", skiprows=1)
    t = ref[0, 0] + np.arange(128) * bpf_period(elements, entry) / 128
    pL_ref = np.interp(t, ref[:, 0], ref[:, 2])
    errs = [np.max(np.abs(run_case(c, entry, obs, t)[1] - pL_ref)) / np.ptp(pL_ref)
            for c in (elements, CASE)]
    assert errs[0] > 0.04 and errs[1] < 0.001, errs


def test_trapezoid_weights_integrate_a_linear_load_exactly():
    r = np.array([0.1, 0.25, 0.3, 0.7, 1.0])
    w = trapezoid_weights(r)
    assert np.isclose(w.sum(), 0.9)
    assert np.isclose(np.sum(w * (2 + 3 * r)), 2 * 0.9 + 1.5 * (1.0 - 0.01))
