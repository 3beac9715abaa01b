"""Section tables: thin-airfoil lift slope with Prandtl-Glauert, symmetry, C81 round trip."""
import math

import numpy as np
import pytest

from components.rotor import airfoil as af


@pytest.mark.parametrize("name", ["naca0012", "naca0015"])
@pytest.mark.parametrize("mach", [0.0, 0.3, 0.5, 0.7])
def test_small_angle_lift_slope_follows_thin_airfoil_theory_with_prandtl_glauert(name, mach):
    foil = af.load(name)
    a = math.radians(1.0)
    cl, _ = foil.coefficients([-a, a], [mach, mach])
    slope = (cl[1] - cl[0]) / (2 * a)
    thin = 2 * math.pi / math.sqrt(1 - mach ** 2)
    # real sections have 0.93-0.96 of the thin-airfoil slope (Abbott & von Doenhoff)
    assert 0.92 < slope / thin < 0.98
    # and the compressibility scaling itself is exactly Prandtl-Glauert
    cl0, _ = foil.coefficients([-a, a], [0.0, 0.0])
    slope0 = (cl0[1] - cl0[0]) / (2 * a)
    assert slope * math.sqrt(1 - mach ** 2) == pytest.approx(slope0, rel=1e-5)


@pytest.mark.parametrize("name", ["naca0012", "naca0015"])
def test_symmetric_section_lift_is_odd_and_drag_even_over_the_whole_circle(name):
    foil = af.load(name)
    alpha = np.radians(np.linspace(-180, 180, 1441))
    for mach in (0.1, 0.45, 0.8):
        cl_p, cd_p = foil.coefficients(alpha, mach)
        cl_m, cd_m = foil.coefficients(-alpha, mach)
        np.testing.assert_allclose(cl_m, -cl_p, atol=1e-9)
        np.testing.assert_allclose(cd_m, cd_p, atol=1e-9)
        assert np.all(np.isfinite(cl_p)) and np.all(cd_p > 0)


def test_stall_caps_lift_and_flat_plate_drag_peaks_at_ninety_degrees():
    foil = af.load("naca0012")
    alpha = np.radians(np.arange(0, 181, 1.0))
    cl, cd = foil.coefficients(alpha, 0.2)
    assert 1.2 < cl.max() < 1.9
    assert math.degrees(alpha[np.argmax(cl)]) == pytest.approx(15.0, abs=2.0)
    assert math.degrees(alpha[np.argmax(cd)]) == pytest.approx(90.0, abs=2.0)
    assert cd.max() == pytest.approx(2.0, rel=0.02)
    # drag rise above the critical Mach number
    _, cd_lo = foil.coefficients(0.0, 0.5)
    _, cd_hi = foil.coefficients(0.0, 0.85)
    assert cd_hi > cd_lo + 1e-3


def test_c81_round_trip_reproduces_the_tables(tmp_path):
    mach = np.array([0.0, 0.3, 0.5, 0.6, 0.7, 0.75, 0.8, 0.85, 0.9, 1.0])   # 10: two lines
    alpha_deg = np.concatenate([[-180.0], np.arange(-30.0, 31.0, 2.0), [180.0]])
    s = af.NACA["naca0012"]
    aa, mm = np.meshgrid(np.radians(alpha_deg), mach, indexing="ij")
    cl, cd = af.analytic_coefficients(aa, mm, s)
    cm = np.zeros_like(cl)
    tables = [(mach, alpha_deg, np.round(cl, 4)), (mach, alpha_deg, np.round(cd, 4)),
              (mach[:1], alpha_deg, cm[:, :1])]
    path = tmp_path / "foil.c81"
    af.write_c81(path, "TEST 0012", tables)
    name, back = af.read_c81(path)
    assert name == "TEST 0012"
    for (m0, a0, t0), (m1, a1, t1) in zip(tables, back):
        np.testing.assert_allclose(m1, m0)
        np.testing.assert_allclose(a1, a0)
        np.testing.assert_allclose(t1, t0, atol=5e-5)
    foil = af.load(str(path))
    got, _ = foil.coefficients(np.radians(4.0), 0.3)
    assert got == pytest.approx(np.round(cl, 4)[np.where(alpha_deg == 4.0)[0][0], 1], abs=1e-3)


def test_unknown_airfoil_names_the_valid_ones():
    with pytest.raises(ValueError, match="naca0012"):
        af.load("naca2412")
