"""The streaming Acoustics component against the batch advanced-time evaluation."""
import numpy as np
import pytest

from cosim.component import ComponentError
from cosim.schema import ScenarioError, validate
from components.acoustics.component import Acoustics
from components.acoustics.f1a import advanced_pressure
from components.acoustics.noncompact import rotor_chordwise_loading_sources, rotor_panel_thickness_sources
from components.acoustics.sources import rotor_compact_sources

OMEGA, NB = 200.0, 2
RADIUS = np.linspace(0.4, 1.0, 4)
DR = np.full(4, 0.15)
AREA = np.full(4, 0.004)
LOADS = np.stack([np.zeros(4), 20 + 10 * RADIUS, -300 * RADIUS], -1)   # (e_r, e_theta, n) on the fluid
HUB_B = np.array([0.0, 0.0, 1.0])
V_G = np.array([25.0, 0.0, 0.0])
OBS = [{"name": "mic", "type": "point", "position_m": [12.0, 4.0, -3.0]},
       {"name": "pilot", "type": "point", "frame": "vehicle", "position_m": [2.0, 0.5, -1.0]},
       {"name": "ring", "type": "sphere", "center_m": [0, 0, 1], "radius_m": 6.0,
        "azimuth_deg": [0, 270, 4], "elevation_deg": [-30, 30, 3]}]


def _feed(comp, t):
    """Element state of the rigid rotor at time t, in B (body = G translated at V_G)."""
    psi = OMEGA * t + 2 * np.pi * np.arange(NB) / NB
    er = np.stack([np.cos(psi), np.sin(psi), 0 * psi], -1)[:, None, :]
    et = np.stack([-np.sin(psi), np.cos(psi), 0 * psi], -1)[:, None, :]
    ez = np.array([0, 0, 1.0])
    r = RADIUS[None, :, None]
    comp["rot_x_elem_b"] = HUB_B + r * er
    comp["rot_v_elem_b"] = OMEGA * r * et
    comp["rot_a_elem_b"] = -OMEGA ** 2 * r * er
    comp["rot_f_fluid_b"] = LOADS[None, :, 0:1] * er + LOADS[None, :, 1:2] * et + LOADS[None, :, 2:3] * ez
    comp["rot_area_elem"], comp["rot_dr_elem"] = AREA, DR
    comp["x_g"], comp["v_g"], comp["R_gb"], comp["omega_b"] = V_G * t, V_G, np.eye(3), np.zeros(3)


def _make(**extra):
    params = validate({"rotors": {"rot": [NB, 4]}, "observers": OBS, **extra}, Acoustics.params_schema)
    return Acoustics("noise", **params)


def test_streaming_component_matches_batch_advanced_time_result():
    comp = _make()
    dt = 2 * np.pi / OMEGA / 360
    comp.initialize(0.0)
    n_steps = 1080
    for k in range(n_steps):
        _feed(comp, k * dt + dt)
        comp.step(k * dt, dt)
    t = comp.times()
    assert t.size > 100
    obs = comp.observers()
    x0 = np.where(obs.moving[:, None], obs.positions, obs.positions)
    u = np.where(obs.moving[:, None], V_G, 0.0)
    tau = np.arange(-0.01, n_steps * dt + 0.02, dt / 4)
    src = rotor_compact_sources(tau, omega=OMEGA, axis=[0, 0, 1], ref_dir=[1, 0, 0], n_blades=NB,
                                radius=RADIUS, dr=DR, area=AREA, loads_b=LOADS[None], hub0=HUB_B, v_hub=V_G)
    batch = advanced_pressure(src, x0, t, 1.225, 340.0, obs_u=u)
    # the last revolution of final times: every observer has heard every emitted sample there
    sel = t > t[-1] - 2 * np.pi / OMEGA
    for term, name in ((0, "thickness"), (1, "loading")):
        p = comp.pressure(name)
        ptp = np.ptp(batch[:, term, sel], axis=1)
        err = np.max(np.abs(p[:, sel] - batch[:, term, sel]), axis=1) / ptp
        assert np.max(err) < 3e-4, (name, err)   # central-difference jerk and load rate
    # coherent sum and the delayed outputs agree with the full arrays
    assert np.allclose(comp.pressure("total"), comp.pressure("thickness") + comp.pressure("loading"))
    assert comp["final"] == 1.0
    j = int(round((float(comp["t_out"]) - comp.t0) / comp.gdt))
    assert np.allclose(comp["p_total"], comp.pressure("total", final_only=False)[:, j])


def test_bad_observer_and_rotor_parameters_are_named():
    with pytest.raises(ScenarioError, match="rotors"):
        validate({"rotors": {"rot": [2]}, "observers": OBS}, Acoustics.params_schema)
    with pytest.raises(ComponentError, match=r"observers\[0\].radius_m"):
        _make(observers=[{"type": "sphere", "center_m": [0, 0, 0], "radius_m": -1}])


def test_nan_loads_stop_the_component_with_the_input_named():
    comp = _make()
    comp.initialize(0.0)
    _feed(comp, 0.0)
    comp["rot_f_fluid_b"] = np.nan
    with pytest.raises(ComponentError, match="rot_f_fluid_b"):
        comp.step(0.0, 1e-4)


def _rz(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def test_rotation_carried_by_the_vehicle_frame_equals_rotation_of_the_blades():
    """Blades fixed in B on a body spinning at Omega about z (R_gb, omega_b) must sound like the
    same blades rotating in a fixed body; two identical rotors sum coherently to twice one."""
    params = validate({"rotors": {"r1": [NB, 4], "r2": [NB, 4]}, "observers": OBS[:1]},
                      Acoustics.params_schema)
    spin, still = Acoustics("spin", **params), Acoustics("still", **params)
    dt = 2 * np.pi / OMEGA / 360
    for comp in (spin, still):
        comp.initialize(0.0)
    for k in range(900):
        t = (k + 1) * dt
        _feed_rotor(still, "r1", t, rotating=True)
        _feed_rotor(still, "r2", t, rotating=True)
        _feed_rotor(spin, "r1", t, rotating=False)
        _feed_rotor(spin, "r2", t, rotating=False)
        spin["x_g"], spin["v_g"], spin["R_gb"], spin["omega_b"] = 0.0, 0.0, _rz(OMEGA * t), [0, 0, OMEGA]
        still["x_g"], still["v_g"], still["R_gb"], still["omega_b"] = 0.0, 0.0, np.eye(3), 0.0
        spin.step(k * dt, dt)
        still.step(k * dt, dt)
    a, b = spin.pressure("total"), still.pressure("total")
    n = min(a.shape[1], b.shape[1])
    sel = slice(n // 2, n)
    assert np.max(np.abs(a[:, sel] - b[:, sel])) < 1e-9 * np.ptp(b[:, sel])
    assert np.allclose(still.pressure("total", rotor="r1") * 2, b)


def _feed_rotor(comp, r, t, rotating):
    psi = (OMEGA * t if rotating else 0.0) + 2 * np.pi * np.arange(NB) / NB
    er = np.stack([np.cos(psi), np.sin(psi), 0 * psi], -1)[:, None, :]
    et = np.stack([-np.sin(psi), np.cos(psi), 0 * psi], -1)[:, None, :]
    rr = RADIUS[None, :, None]
    w = OMEGA if rotating else 0.0
    comp[f"{r}_x_elem_b"] = HUB_B + rr * er
    comp[f"{r}_v_elem_b"] = w * rr * et
    comp[f"{r}_a_elem_b"] = -w ** 2 * rr * er
    comp[f"{r}_f_fluid_b"] = LOADS[None, :, 0:1] * er + LOADS[None, :, 1:2] * et + LOADS[None, :, 2:3] * np.array([0, 0, 1.0])
    comp[f"{r}_area_elem"], comp[f"{r}_dr_elem"] = AREA, DR


def test_streaming_noncompact_sources_match_batch_rigid_rotor():
    """Chordwise loading and NACA panel thickness built from the element inputs (span from the
    element line, chord from the motion and theta_elem, point kinematics by differences) agree
    with the batch rigid-rotor sources built from the analytic rotation."""
    chord, theta, n_chord = 0.12, np.radians([12.0, 10.0, 8.0, 6.0]), 6
    comp = _make(loading="chordwise", thickness="panels", n_chord=n_chord, thickness_ratio=0.12,
                 observers=OBS[:2])
    dt = 2 * np.pi / OMEGA / 360
    comp.initialize(0.0)
    for k in range(1080):
        _feed(comp, k * dt + dt)
        comp["rot_chord_elem"], comp["rot_theta_elem"] = chord, theta
        comp.step(k * dt, dt)
    t = comp.times()
    obs = comp.observers()
    u = np.where(obs.moving[:, None], V_G, 0.0)
    tau = np.arange(-0.01, 1080 * dt + 0.02, dt / 4)
    kw = dict(omega=OMEGA, axis=[0, 0, 1], ref_dir=[1, 0, 0], n_blades=NB, radius=RADIUS, dr=DR,
              chord=np.full(4, chord), theta=theta, n_chord=n_chord, hub0=HUB_B, v_hub=V_G)
    pL = advanced_pressure(rotor_chordwise_loading_sources(tau, loads_b=LOADS[None], **kw),
                           obs.positions, t, 1.225, 340.0, obs_u=u)[:, 1]
    pT = advanced_pressure(rotor_panel_thickness_sources(tau, thickness_ratio=0.12, **kw),
                           obs.positions, t, 1.225, 340.0, obs_u=u)[:, 0]
    sel = t > t[-1] - 2 * np.pi / OMEGA
    for name, ref in (("loading", pL), ("thickness", pT)):
        p = comp.pressure(name)
        err = np.max(np.abs(p[:, sel] - ref[:, sel]), axis=1) / np.ptp(ref[:, sel], axis=1)
        assert np.max(err) < 5e-4, (name, err)   # central differences of the point positions


def test_state_rollback_reproduces_the_run():
    """get_state/set_state (the master's fixed-point iteration) restores the accumulated field."""
    dt = 2 * np.pi / OMEGA / 360
    a, b = _make(observers=OBS[:1]), _make(observers=OBS[:1])
    a.initialize(0.0)
    b.initialize(0.0)
    for k in range(400):
        for comp in (a, b):
            _feed(comp, k * dt + dt)
        if k == 200:
            saved = b.get_state()
            b["rot_f_fluid_b"] = 2 * b["rot_f_fluid_b"]    # a trial iterate with other loads ...
            b.step(k * dt, dt)
            b.set_state(saved)                             # ... rolled back
            _feed(b, k * dt + dt)
        a.step(k * dt, dt)
        b.step(k * dt, dt)
    assert np.array_equal(a.pressure(), b.pressure())


def test_wind_tunnel_equals_flight_through_still_air():
    """Galilean check: a rotor flying at V through still air with observers riding along equals
    the rotor fixed in a tunnel with the air blowing at -V past fixed microphones (medium =
    'from_flight'), observers at the same places relative to the rotor."""
    rel = [{"name": "a", "type": "point", "frame": "vehicle", "position_m": [6.0, 2.0, -2.0]},
           {"name": "b", "type": "point", "frame": "vehicle", "position_m": [-3.0, 5.0, 1.0]}]
    fixed = [{"name": "a", "position_m": [6.0, 2.0, -2.0]}, {"name": "b", "position_m": [-3.0, 5.0, 1.0]}]
    flying = _make(observers=rel)
    tunnel = _make(observers=fixed, medium="from_flight")
    dt = 2 * np.pi / OMEGA / 360
    for comp in (flying, tunnel):
        comp.initialize(0.0)
    for k in range(900):
        t = k * dt + dt
        _feed(flying, t)
        _feed(tunnel, t)
        tunnel["x_g"], tunnel["v_g"], tunnel["v_air_b"] = 0.0, 0.0, -V_G
        flying.step(k * dt, dt)
        tunnel.step(k * dt, dt)
    a, b = flying.pressure("total"), tunnel.pressure("total")
    n = min(a.shape[1], b.shape[1])
    sel = slice(n // 2, n)
    assert np.ptp(b[:, sel]) > 0
    assert np.max(np.abs(a[:, sel] - b[:, sel])) < 1e-9 * np.ptp(b[:, sel])
    # and the tunnel with still air (the default) is a different, hovering-like field
    still = _make(observers=fixed)
    still.initialize(0.0)
    for k in range(900):
        _feed(still, k * dt + dt)
        still["x_g"], still["v_g"] = 0.0, 0.0
        still.step(k * dt, dt)
    c = still.pressure("total")
    assert np.max(np.abs(c[:, sel] - b[:, sel])) > 0.05 * np.ptp(b[:, sel])


def test_periodic_loads_fourier_table_matches_streamed_time_varying_loads():
    """Loads varying once per revolution, streamed step by step (load rate by differences) vs
    the batch rotor with the same loads tabulated at 8 azimuths (Fourier interpolation, exact
    derivative)."""
    comp = _make(observers=OBS[:1])
    dt = 2 * np.pi / OMEGA / 360
    comp.initialize(0.0)
    for k in range(1080):
        t = k * dt + dt
        _feed(comp, t)
        psi = OMEGA * t + 2 * np.pi * np.arange(NB) / NB
        comp["rot_f_fluid_b"] = comp["rot_f_fluid_b"] * (1 + 0.3 * np.cos(psi))[:, None, None]
        comp.step(k * dt, dt)
    t = comp.times()
    table = LOADS[None] * (1 + 0.3 * np.cos(2 * np.pi * np.arange(8) / 8))[:, None, None]
    tau = np.arange(-0.01, 1080 * dt + 0.02, dt / 4)
    src = rotor_compact_sources(tau, omega=OMEGA, axis=[0, 0, 1], ref_dir=[1, 0, 0], n_blades=NB,
                                radius=RADIUS, dr=DR, area=AREA, loads_b=table, hub0=HUB_B, v_hub=V_G)
    ref = advanced_pressure(src, comp.observers().positions, t, 1.225, 340.0)[:, 1]
    sel = t > t[-1] - 2 * np.pi / OMEGA
    p = comp.pressure("loading")
    assert np.max(np.abs(p[:, sel] - ref[:, sel])) < 3e-4 * np.ptp(ref[:, sel])
