"""Path following on MuJoCo, in one run: generator per call, controller + allocation per step, closed loop.

Run:  python benchmarks/pathfollow.py   (--json FILE to save)

On the straight-line hybrid A* WPs of the evaluation map (Fig. 6.5.3 style):

1. path generation: ``BezierPath.from_waypoints`` (the whole path) and ``evaluate(s)`` (eta_d and
   its three s-derivatives, the generator's output the controller needs each step), µs per call;
2. controller + allocation: ``backstepping_law`` then ``Allocator(tau)`` at logged states, µs per
   step;
3. the closed loop (:func:`cse1.systems.pathfollow.follow_path`: path, controller, allocation, MuJoCo
   physics with the hydrodynamic callback, 100 Hz): simulated seconds per wall second, and the
   KPIs of Table 6.5.2.
"""

from __future__ import annotations

import argparse
import json
import platform
import time

import numpy as np

from cse1.control.allocation import Allocator
from cse1.guidance import hybrid_astar
from cse1.guidance.bezier import BezierPath
from cse1.systems import scenarios
from cse1.systems.pathfollow import PathFollowParams, follow_path


def _best(fn, n: int, repeats: int = 5) -> float:
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(n):
            fn()
        best = min(best, (time.perf_counter() - t0) / n)
    return best


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", help="write the figures to this file")
    args = ap.parse_args(argv)
    occ, cell, start, goal = scenarios.evaluation_map()
    res = hybrid_astar.plan(occ, cell, start, goal)
    wps = res.waypoints
    print(f"python {platform.python_version()}, {platform.machine()}; evaluation map, {len(wps)} WPs")

    t_build = _best(lambda: BezierPath.from_waypoints(wps, start[2], occupancy=occ, cell=cell), 3)
    path = BezierPath.from_waypoints(wps, start[2], occupancy=occ, cell=cell)
    rng = np.random.default_rng(0)
    ss = list(rng.uniform(0, path.s_max, 2000))
    it = iter(ss * 10)
    t_eval = _best(lambda: path.evaluate(next(it)), 2000)

    log = follow_path(wps, start[2], occupancy=occ, cell=cell, params=PathFollowParams())
    # controller + allocation at logged states (the controller's own timing inside the loop too)
    from cse1.control.backstepping import BacksteppingGains, backstepping_law
    from cse1.physics.design_model import DesignModel

    model, gains = DesignModel.from_vessel(), BacksteppingGains()
    alloc = Allocator()
    idx = np.linspace(0, len(log.t) - 1, 500).astype(int)
    refs = [path.evaluate(float(log.s[i])) for i in idx]

    def ctl_alloc():
        for i, r in zip(idx, refs):
            out = backstepping_law(log.eta[i], log.nu[i], r.eta, r.eta_s, r.eta_s2, 0.2 / float(np.hypot(*r.eta_s[:2])),
                                   model=model, gains=gains)
            alloc(out.tau)

    t_ctl = _best(ctl_alloc, 1) / len(idx)
    k = log.kpis()
    rate = log.t[-1] / log.wall_time
    rows = {
        "path generation, whole path [ms]": 1e3 * t_build,
        "path generator call, eta_d + 3 derivatives [us]": 1e6 * t_eval,
        "controller + allocation per step [us]": 1e6 * t_ctl,
        "closed loop: simulated s per wall s": rate,
        "closed loop: per-step loop cost in follow_path [us]": 1e6 * log.wall_time / len(log.t),
        "mean deviation (6.5.2a) [mm]": 1e3 * k["mean_deviation"],
        "max deviation (6.5.2b) [mm]": 1e3 * k["max_deviation"],
        "max curvature [1/m]": k["max_curvature"],
        "path length [m]": k["path_length"],
        "steps with tau out of reach [%]": 100 * k["infeasible_fraction"],
    }
    for name, v in rows.items():
        print(f"  {name:52s} {v:10.3f}")
    print(f"  (thesis, Table 6.5.2: 0.065 m mean, 0.21 m max deviation; simulated {log.t[-1]:.0f} s "
          f"in {log.wall_time:.1f} s wall)")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
