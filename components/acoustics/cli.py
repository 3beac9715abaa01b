"""``cosim noise CASE.json [--case ID] [--observer NAME ...] [--times T0:T1:N]
[--radial-integration elements|trapezoid] -o OUT.csv``:
standalone F1A noise of a rigid rotor with given blade loads (format: README.md beside this file).
"""
from __future__ import annotations

import csv
import sys

import numpy as np

from .case import RADIAL_INTEGRATION, default_times, load_case, run_case
from .f1a import AcousticsError


def _parse_times(text):
    parts = str(text).split(":")
    try:
        if len(parts) != 3:
            raise ValueError
        t0, t1, n = float(parts[0]), float(parts[1]), int(parts[2])
    except ValueError:
        raise AcousticsError(f"--times {text!r}: write T0:T1:N (seconds, seconds, count), e.g. 0.1:0.25:128") from None
    if n < 1 or not np.isfinite(t0) or not np.isfinite(t1) or (n > 1 and not t1 > t0):
        raise AcousticsError(f"--times {text!r}: need T1 > T0 and N >= 1")
    return np.linspace(t0, t1, n)


def noise_rows(case_path, case_id=None, observers=None, times=None, samples_per_rev=720,
               radial_integration=None):
    """Rows (observer, time_s, p_thickness_Pa, p_loading_Pa, p_total_Pa) for the case."""
    case = load_case(case_path, radial_integration)
    entry = case.entry(case_id)
    names = list(case.observers) if not observers else list(observers)
    rows = []
    for name in names:
        if name not in case.observers:
            raise AcousticsError(f"case file {case_path}: no observer {name!r}; valid: {', '.join(case.observers)}")
        obs = case.observers[name]
        t = default_times(case, entry, obs) if times is None else np.asarray(times, float)
        pT, pL = run_case(case, entry, obs, t, samples_per_rev=samples_per_rev)
        rows += [(name, ti, a, b, a + b) for ti, a, b in zip(t, pT, pL)]
    return rows


def _cmd_noise(args) -> int:
    try:
        times = _parse_times(args.times) if args.times else None
        rows = noise_rows(args.case_file, args.case, args.observer, times, args.samples_per_rev,
                          args.radial_integration)
    except AcousticsError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    with open(args.output, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["observer", "time_s", "p_thickness_Pa", "p_loading_Pa", "p_total_Pa"])
        for name, t, a, b, c in rows:
            w.writerow([name, f"{t:.12e}", f"{a:.10e}", f"{b:.10e}", f"{c:.10e}"])
    return 0


def register(subparsers):
    p = subparsers.add_parser("noise", help="F1A noise of a rigid rotor with given loads (case.json)",
                              description=__doc__)
    p.add_argument("case_file", metavar="CASE.json", help="case file (components/acoustics/README.md)")
    p.add_argument("--case", default=None, metavar="ID", help="id of one entry of 'cases' (default: the first)")
    p.add_argument("--observer", nargs="+", action="extend", default=None, metavar="NAME",
                   help="observer names (default: all)")
    p.add_argument("--times", default=None, metavar="T0:T1:N",
                   help="N observer times from T0 to T1 s (default: one blade-passing period, 128 points, "
                        "one revolution after the first sound from t = 0)")
    p.add_argument("--samples-per-rev", type=int, default=720, help="source-time samples per revolution")
    p.add_argument("--radial-integration", choices=RADIAL_INTEGRATION, default=None,
                   help="lifting-line quadrature, overriding the file's rotor.radial_integration: "
                        "'elements' (element_width_m, the default) or 'trapezoid' (stations as the "
                        "nodes of a data line, as ANOPP2)")
    p.add_argument("-o", "--output", required=True, metavar="OUT.csv", help="output CSV file")
    p.set_defaults(func=_cmd_noise)
    return p


def _cmd_noise_grid(args) -> int:
    from cosim.replay import ReplayError
    from .metrics import spl_max
    from .split import split_noise
    try:
        res = split_noise(args.log, args.component, parts=args.parts, scheduler=args.scheduler,
                          workers=args.workers)
    except (ReplayError, AcousticsError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    total = res.total()
    arrays = {"times_s": res.times, "positions_m": res.positions, "p_total_Pa": total,
              "p_thickness_Pa": res.total("thickness"), "p_loading_Pa": res.total("loading")}
    if res.times.size:
        arrays["spl_max_dB"] = spl_max(total)
    np.savez(args.output, **arrays)
    peak = f", max SPL {arrays['spl_max_dB'].max():.1f} dB" if res.times.size else ""
    print(f"{len(res.positions)} observers x {res.times.size} times in {args.parts} parts"
          f"{peak} -> {args.output}")
    return 0


def register_grid(subparsers):
    p = subparsers.add_parser(
        "noise-grid", help="recompute a recorded run's noise on its observer grid, split "
        "across Dask workers (the rotors are played back from the log)")
    p.add_argument("log", metavar="LOG.mcap")
    p.add_argument("--component", default="acoustics", help="acoustics component name")
    p.add_argument("--parts", type=int, default=2, help="number of observer blocks (jobs)")
    p.add_argument("--scheduler", help="Dask scheduler address, or 'serial'; default LocalCluster")
    p.add_argument("--workers", type=int, help="LocalCluster workers (default: min(parts, 2))")
    p.add_argument("-o", "--output", required=True, metavar="OUT.npz")
    p.set_defaults(func=_cmd_noise_grid)
    return p
