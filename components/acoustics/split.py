"""Large observer grids split across Dask workers (DESIGN.md §8, issue 9).

The noise at one observer depends only on the sources, never on the other observers, so a grid
can be cut into parts, each part's noise recomputed from a recorded run (``cosim.replay`` with
only the acoustics component live, the rotors played back), and the parts put back together.
The observer-time grid (``t0 + k observer_dt_s``) is the same for every part, and each part is
cut to the times that are final at *every* observer of the whole grid, as the serial run is, so
the merged result equals the serial one.
"""
from __future__ import annotations

import tomllib
from dataclasses import dataclass

import numpy as np

from cosim.log import read_log
from cosim.replay import ReplayError, replay

from .observers import build_observers

TERMS = ("thickness", "loading")


@dataclass
class GridNoise:
    """Pressures p[rotor][term] -> [observer, time] (Pa) on ``times`` (s)."""
    times: np.ndarray
    pressure: dict
    positions: np.ndarray          # [observer, 3] as built (G, or B for vehicle observers)
    moving: np.ndarray             # [observer] True: in the vehicle frame

    def total(self, term="total") -> np.ndarray:
        out = np.zeros((len(self.positions), len(self.times)))
        for per_term in self.pressure.values():
            for t in TERMS:
                if term in ("total", t):
                    out += per_term[t]
        return out


def _acoustics_params(log_path, component: str) -> dict:
    log = read_log(log_path)
    raw = tomllib.loads(log.scenario_text or "")
    try:
        return raw["components"][component]
    except KeyError:
        names = ", ".join(raw.get("components", {}))
        raise ReplayError(f"the scenario in {log_path} has no [components.{component}]; "
                          f"its components tables: {names or '(none)'}") from None


def point_tables(positions: np.ndarray, moving: np.ndarray, start: int = 0) -> list[dict]:
    """Observer tables, one point each, named by their index in the whole grid."""
    return [{"name": f"o{start + i}", "type": "point", "position_m": [float(v) for v in p],
             "frame": "vehicle" if m else "ground"} for i, (p, m) in enumerate(zip(positions, moving))]


def noise_part(log_path, component: str, positions, moving, start: int) -> dict:
    """Replay one part of the grid; returns raw per-observer results (no cut to final times)."""
    patch = {"components": {component: {"observers": point_tables(positions, moving, start)}}}
    system, _ = replay(log_path, live=[component], patch=patch, out_path=None)
    comp = system.components[component]
    rotors = list(comp.rotor_shapes)
    n = max(a.shape[2] for a in comp.acc.values())
    return {"t_final": comp.t_final_obs.copy(), "t0": comp.t0, "dt": comp.gdt,
            "acc": {r: comp.acc[r][:, :, :n].copy() for r in rotors}}


def split_noise(log_path, component: str = "acoustics", parts: int = 2, scheduler=None,
                workers=None) -> GridNoise:
    """The noise on the component's observer grid, computed in ``parts`` pieces on Dask
    (``scheduler``: an address, "serial" for this process, or None for a LocalCluster)."""
    params = _acoustics_params(log_path, component)
    obs = build_observers(params["observers"], f"components.{component}.observers")
    no = len(obs.positions)
    parts = max(1, min(int(parts), no))
    bounds = np.linspace(0, no, parts + 1).astype(int)
    jobs = [(int(a), int(b)) for a, b in zip(bounds[:-1], bounds[1:]) if b > a]
    args = [(str(log_path), component, obs.positions[a:b], obs.moving[a:b], a) for a, b in jobs]
    if scheduler == "serial":
        results = [noise_part(*a) for a in args]
    else:
        from dask.distributed import Client, LocalCluster
        cluster = None
        if scheduler:
            client = Client(scheduler)
        else:
            cluster = LocalCluster(n_workers=workers or min(len(args), 2), threads_per_worker=1,
                                   processes=True, dashboard_address=None)
            client = Client(cluster)
        try:
            results = client.gather([client.submit(noise_part, *a, pure=False) for a in args])
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
    return merge_parts(results, obs.positions, obs.moving)


def merge_parts(results: list[dict], positions, moving) -> GridNoise:
    """Concatenate the parts along the observer axis, cut to the times final everywhere."""
    t_final = np.concatenate([r["t_final"] for r in results])
    t0, dt = results[0]["t0"], results[0]["dt"]
    n_all = min(next(iter(r["acc"].values())).shape[2] for r in results)
    times = t0 + dt * np.arange(n_all)
    times = times[times < t_final.min()] if np.all(np.isfinite(t_final)) else times[:0]
    nt = times.size
    pressure = {}
    for rotor in results[0]["acc"]:
        stacked = np.concatenate([r["acc"][rotor][:, :, :nt] for r in results], axis=0)
        pressure[rotor] = {"thickness": stacked[:, 0], "loading": stacked[:, 1]}
    return GridNoise(times, pressure, np.asarray(positions), np.asarray(moving))


def serial_noise(log_path, component: str = "acoustics") -> GridNoise:
    """The whole grid in one replay, exactly as the serial run computes it."""
    _acoustics_params(log_path, component)          # a clear error if there is none
    system, _ = replay(log_path, live=[component], out_path=None)
    comp = system.components[component]
    times = comp.times()
    pressure = {r: {t: comp.pressure(t, r) for t in TERMS} for r in comp.rotor_shapes}
    return GridNoise(times, pressure, comp.obs.positions, comp.obs.moving)
