"""Path-planning speed: BINN steady state, hybrid A* and a plain grid A* baseline, in one run.

Run:  .venv/bin/python benchmarks/planning.py            (add --json out.json to save numbers)

Maps of 14^2, 64^2, 128^2 and 256^2 cells of 3 m (the thesis' evaluation map is 14^2), seeded
random rectangular islands (about 12 % of the cells), the start in the South-East corner heading
North and the target in the North-West corner, as in Table 6.4.1. For each map:

* BINN   - ``cse1.guidance.binn.BINN(shape, cell).steady_state(obstacles, target)`` with its default
           parameters (skipped if cse1.guidance.binn is not importable); its landscape also feeds the
           neural heuristic;
* hybrid - ``cse1.guidance.hybrid_astar.plan`` for straight/kinematic primitives x Euclidean/neural
           heuristics (elapsed time, nodes expanded, path length, turns);
* grid   - ``cse1.guidance.grid_astar.grid_astar`` on the same occupancy (8-connected, corner rule).

Times are the best of ``--repeats`` runs (hybrid searches on the two large maps run once).
The ratios hybrid / grid (time and nodes) say what the continuous-state search costs.
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import time

import numpy as np
from scipy import ndimage

from cse1.guidance.grid_astar import grid_astar
from cse1.guidance.hybrid_astar import plan
from cse1.systems.evaluation import COMBINATIONS

CELL = (3.0, 3.0)


def make_map(n: int, seed: int = 0, density: float = 0.12) -> np.ndarray:
    """Random rectangular islands (1-4 cells a side), corners kept free, start and goal connected."""
    rng = np.random.default_rng(seed + n)
    while True:
        occ = np.zeros((n, n), dtype=bool)
        while occ.mean() < density:
            h, w = rng.integers(1, 5, size=2)
            i, j = rng.integers(0, n - h + 1), rng.integers(0, n - w + 1)
            occ[i:i + h, j:j + w] = True
        occ[:3, n - 3:] = False  # room to turn at the start (South-East corner)
        occ[n - 3:, :3] = False  # and at the target (North-West corner)
        lab, _ = ndimage.label(~occ)
        if lab[0, n - 1] == lab[n - 1, 0]:
            return occ
        seed += 1000


def best_of(fn, repeats: int):
    best, out = math.inf, None
    for _ in range(repeats):
        t0 = time.perf_counter()
        res = fn()
        dt = time.perf_counter() - t0
        if dt < best:
            best, out = dt, res
    return best, out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[14, 64, 128, 256])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--max-expansions", type=int, default=300_000)
    ap.add_argument("--json", default=None, help="write the numbers to this file")
    args = ap.parse_args()
    try:
        from cse1.guidance.binn import BINN
    except ImportError:
        BINN = None
    print(f"python {platform.python_version()}, numpy {np.__version__}, {platform.machine()}")
    print(f"cells 3 m; hybrid A* max_expansions = {args.max_expansions}; times: best of {args.repeats}\n")
    rows = []
    for n in args.sizes:
        occ = make_map(n)
        L = n * CELL[0]
        start, goal = (1.5, L - 1.5, 0.0), (L - 1.5, 1.5)
        target = (n - 1, 0)
        row = {"n": n, "obstructed": float(occ.mean())}
        z = None
        if BINN is not None:
            net = BINN(occ.shape, cell=CELL)
            t, z = best_of(lambda net=net, occ=occ, target=target: net.steady_state(occ, target), args.repeats)
            row["binn_time"] = t
        t, g = best_of(lambda occ=occ, start=start, goal=goal: grid_astar(occ, CELL, start[:2], goal), args.repeats)
        row["grid"] = {"time": t, "expanded": g.expanded, "length": g.path_length, "found": g.found}
        reps = args.repeats if n <= 64 else 1
        for prim, heur in COMBINATIONS:
            if heur == "neural" and z is None:
                continue
            act = z if heur == "neural" else None

            def run(occ=occ, start=start, goal=goal, prim=prim, heur=heur, act=act):
                return plan(occ, CELL, start, goal, prim, heur, activity=act, record_tree=False,
                            max_expansions=args.max_expansions)

            t, r = best_of(run, reps)
            row[f"{prim}/{heur}"] = {"time": t, "expanded": r.expanded, "length": r.path_length,
                                     "turns": r.accumulated_turns, "found": r.found, "reason": r.reason}
        rows.append(row)
        print_row(row)
    print_ratios(rows)
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=1)


def print_row(row: dict) -> None:
    n = row["n"]
    print(f"--- {n} x {n} cells ({n * 3} m), {100 * row['obstructed']:.0f} % obstructed")
    if "binn_time" in row:
        print(f"  BINN steady state      {1e3 * row['binn_time']:9.2f} ms")
    g = row["grid"]
    print(f"  grid A* (8-conn.)      {1e3 * g['time']:9.2f} ms  {g['expanded']:7d} nodes  {g['length']:8.1f} m")
    for prim, heur in COMBINATIONS:
        k = f"{prim}/{heur}"
        if k not in row:
            continue
        r = row[k]
        what = f"{r['length']:8.1f} m  {r['turns']:6.2f} rad" if r["found"] else f"not found: {r['reason']}"
        print(f"  hybrid {k:<17}{1e3 * r['time']:9.2f} ms  {r['expanded']:7d} nodes  {what}")


def print_ratios(rows: list[dict]) -> None:
    print("\nratios measured in this run (hybrid A* / grid A*: time, nodes expanded)")
    keys = [f"{p}/{h}" for p, h in COMBINATIONS if any(f"{p}/{h}" in r for r in rows)]
    print("  map      " + "".join(f"{k:>26}" for k in keys) + ("   BINN / grid time" if any("binn_time" in r for r in rows) else ""))
    for r in rows:
        g = r["grid"]
        cells = ""
        for k in keys:
            if k in r:
                mark = " " if r[k]["found"] else "*"
                cells += f"{r[k]['time'] / g['time']:>13.1f}x{mark} {r[k]['expanded'] / max(g['expanded'], 1):>8.1f}x{mark}"
            else:
                cells += f"{'-':>26}"
        extra = f"{r['binn_time'] / g['time']:>14.2f}x" if "binn_time" in r else ""
        print(f"  {r['n']:>3}^2    {cells}{extra}")
    if any(not r[k]["found"] for r in rows for k in keys if k in r):
        print("  * not found (stopped at max_expansions): a lower bound of the real ratio")


if __name__ == "__main__":
    main()
