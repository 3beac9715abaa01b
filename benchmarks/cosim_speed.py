"""Co-simulation speed: coaxial forward flight with interaction, 2 x 3 blades x 40 elements,
default inflow states, 1 deg steps, 10 revolutions (issue 4).

    python benchmarks/cosim_speed.py [--revs N] [--elements N]

(Issue 4 names it benchmarks/cosim.py; a script of that name would shadow the cosim package for
every script in this folder.)

Prints the wall time, the simulated time and their ratio (target: >= 20x faster than real time
in-process), with the time per component from the master's own stepping, and as baselines in
the same run: the same system with the interaction switched off, and the orchestration floor,
the same system and master with every component's step replaced by a no-op after it has
initialised (what stepping six components through the FMI-style interface costs by itself:
input gathering, the finiteness checks of every output, the Python calls).
"""
import argparse
import time
from collections import defaultdict

from cosim.api import find_scenario
from cosim.master import Master
from cosim.scenario import load_scenario

p = argparse.ArgumentParser()
p.add_argument("--revs", type=float, default=10.0)
p.add_argument("--elements", type=int, default=40)
p.add_argument("--scenario", default="coaxial_forward")
args = p.parse_args()


def timed_run(interacting: bool, no_op: bool = False):
    overrides = {"rotors.0.n_elements": args.elements, "rotors.1.n_elements": args.elements,
                 "interactions.enabled": interacting}
    sc = load_scenario(find_scenario(args.scenario), overrides=overrides)
    per = defaultdict(float)
    for comp in sc.system.components.values():      # time each component's step
        step = (lambda t, dt: None) if no_op else comp.step

        def wrapped(t, dt, _step=step, _name=comp.name):
            t0 = time.perf_counter()
            _step(t, dt)
            per[_name] += time.perf_counter() - t0
        comp.step = wrapped
    n = sc.steps_for(revolutions=args.revs)
    master = Master(sc.system, sc.options)
    master.initialize(0.0)              # set-up (the rotors' load sensitivities) not timed
    t0 = time.perf_counter()
    master.run(n)
    wall = time.perf_counter() - t0
    master.terminate()
    return wall, master.t, per, n


for label, interacting, no_op in (("orchestration floor", True, True),
                                  ("non-interacting", False, False), ("interacting", True, False)):
    wall, sim, per, steps = timed_run(interacting, no_op)
    print(f"{label:19s}: {args.revs:g} revs, {sim:.3f} s simulated in {wall:.2f} s wall: "
          f"{sim / wall:.3g}x real time, i.e. {wall / sim:.3g} s of wall per simulated s, "
          f"{wall / steps * 1e6:.0f} us per step (target: >= 20x faster than real time, "
          f"{sim / steps / 20 * 1e6:.1f} us per step)")
    print("    " + ", ".join(f"{k} {v:.2f} s" for k, v in sorted(per.items(), key=lambda x: -x[1])))
