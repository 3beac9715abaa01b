"""Parallel efficiency of `cosim sweep`: 8 jobs on 1 and on 2 Dask workers, same run.

    python benchmarks/sweep_scaling.py [--steps N]

Prints wall times and the efficiency T1 / (2 T2) (target >= 0.8 on a 2-core machine).
"""
import argparse
import tempfile
import time

from cosim.sweep import run_sweep



def main():
    p = argparse.ArgumentParser()
    p.add_argument("--steps", type=int, default=150_000, help="steps per job (demo scenario)")
    p.add_argument("--scenario", default="demo")
    args = p.parse_args()
    sets = ["components.spring.stiffness=2,4,6,8", "components.controller.kp=10,20"]
    times = {}
    for workers in (1, 2):
        with tempfile.TemporaryDirectory() as d:
            t0 = time.perf_counter()
            rows = run_sweep(args.scenario, sets, d, workers=workers, steps=args.steps,
                             progress=False)
            times[workers] = time.perf_counter() - t0
            assert all(r["status"] == "ok" for r in rows), rows
            job_s = sum(r["wall_s"] for r in rows)
        print(f"{workers} worker(s): {times[workers]:7.2f} s wall for 8 jobs "
              f"({job_s:.2f} s inside the jobs)")
    eff = times[1] / (2 * times[2])
    print(f"speed-up {times[1] / times[2]:.2f}x, parallel efficiency {eff:.0%} (target >= 80 %)")


if __name__ == "__main__":      # Dask starts worker processes by spawning
    main()
