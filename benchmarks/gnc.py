"""The full GNC loop on MuJoCo, in one run: simulated seconds per wall second, time per block per step.

Run:  python benchmarks/gnc.py   (--all for every encounter scenario too; --json FILE to save)

Scenario ``gnc_crossing`` (thesis 6.5: static obstacles and the give-way TS), with the
pragmatic and the optimal generator: observer (5.1.1) on 100 Hz noisy GNSS/compass
measurements with the 6.5.1 bias, receding-horizon planner (BINN + regions + hybrid A*) at
2 Hz, Bézier generator on every replan, backstepping + allocation + MuJoCo physics at 100 Hz.

Printed per run: the speed (simulated s / wall s of the loop, and of the whole call with the
log), the mean wall time per step of each block (the planner's and generator's share spread
over all steps; per call in brackets), and the KPIs of Table 6.5.2. With ``--all`` also every
encounter of 6.4 through the full loop (reached, CPA vs safe distance, deviation, speed).
"""

from __future__ import annotations

import argparse
import json
import platform
import time

from cse1.systems.gnc import BLOCKS, GNCParams, run_gnc

ENCOUNTERS = ("head_on", "give_way", "overtaking_port", "overtaking_starboard", "stand_on",
              "random_head_on", "random_give_way", "crossing_and_head_on", "evaluation")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--all", action="store_true", help="also every encounter scenario through the full loop")
    ap.add_argument("--json", help="write the figures to this file")
    args = ap.parse_args(argv)
    print(f"python {platform.python_version()}, {platform.machine()}; full GNC loop on MuJoCo, h = 0.01 s")
    figures: dict = {}
    for gen in ("pragmatic", "optimal"):
        t0 = time.perf_counter()
        log = run_gnc("gnc_crossing", params=GNCParams(generator=gen))
        wall = time.perf_counter() - t0
        k = log.kpis()
        n = len(log.t)
        loop = sum(log.block_time.values())
        n_plan = len(log.run.plans)
        n_gen = len(log.paths)
        print(f"\ngnc_crossing, {gen} generator: {k['time']:.1f} s simulated, {n} steps")
        print(f"  speed: {k['time'] / (loop * n):6.1f} x real time (loop), {k['time'] / wall:6.1f} x (whole call)")
        for b in BLOCKS:
            per = log.block_time[b]
            extra = ""
            if b == "planner":
                extra = f"  ({1e3 * per * n / n_plan:.2f} ms per update, {n_plan} updates)"
            elif b == "generator":
                extra = f"  ({1e3 * k['path_build_time']:.1f} ms per new path, {n_gen} paths)"
            print(f"  {b:11s} {1e6 * per:7.1f} us/step  ({100 * per / loop:4.1f} %){extra}")
        print(f"  Table 6.5.2: path {k['path_length']:.1f} m, generator call {1e6 * k['generator_time']:.0f} us, "
              f"max curvature {k['max_curvature']:.2f} 1/m, deviation {1e3 * k['mean_deviation']:.0f} / "
              f"{1e3 * k['max_deviation']:.0f} mm")
        figures[f"gnc_crossing/{gen}"] = {"speed_loop": k["time"] / (loop * n), "speed_call": k["time"] / wall,
                                          "block_time_per_step": log.block_time, "kpis": k}
    if args.all:
        print("\nevery encounter through the full loop (pragmatic):")
        print(f"  {'scenario':22s} {'reached':>8s} {'time s':>7s} {'CPA m':>7s} {'safe m':>7s} "
              f"{'dev mm':>7s} {'max mm':>7s} {'x real':>7s}")
        for name in ENCOUNTERS:
            log = run_gnc(name)
            k = log.kpis()
            cpa = min(k["min_distance"]) if k["min_distance"] else float("nan")
            print(f"  {name:22s} {str(k['reached']):>8s} {k['time']:7.1f} {cpa:7.2f} {k['safe_distance']:7.2f} "
                  f"{1e3 * k['mean_deviation']:7.0f} {1e3 * k['max_deviation']:7.0f} {k['realtime_factor']:7.1f}")
            figures[name] = k
    if args.json:
        with open(args.json, "w") as f:
            json.dump(figures, f, indent=2, default=str)
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
