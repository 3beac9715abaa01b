"""Plots draw the data they are given."""
import numpy as np

from components.acoustics import plots


def test_sphere_and_plane_maps_draw_the_given_levels(tmp_path):
    az, el = np.arange(0, 360, 30.0), np.arange(-60, 61, 20.0)
    spl = 80 + np.add.outer(np.cos(np.radians(el)), np.sin(np.radians(az)))
    fig = plots.spl_map_sphere(az, el, spl, "s", tmp_path / "s.png")
    mesh = fig.axes[0].collections[0]
    assert np.allclose(np.asarray(mesh.get_array()).reshape(spl.shape), spl)
    assert (tmp_path / "s.png").stat().st_size > 1000
    X, Y = np.meshgrid(np.linspace(-5, 5, 6), np.linspace(-4, 4, 5), indexing="ij")
    pts = np.stack([X, Y, np.zeros((6, 5))], -1)
    fig = plots.spl_map_plane(pts, spl[:6, :5], "p", tmp_path / "p.png")
    assert np.allclose(np.asarray(fig.axes[0].collections[0].get_array()).reshape(6, 5), spl[:6, :5])


def test_pressure_history_total_is_the_sum_of_terms(tmp_path):
    t = np.linspace(0, 1, 50)
    fig = plots.pressure_history(t, np.sin(t), np.cos(t), "h", tmp_path / "h.png")
    lines = fig.axes[0].get_lines()
    assert np.allclose(lines[2].get_ydata(), np.sin(t) + np.cos(t))
