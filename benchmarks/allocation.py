"""Thrust allocation speed: microseconds per call of cse1.control.allocation, all cases in one run.

Run:  .venv/bin/python benchmarks/allocation.py   [--n 2000] [--repeats 5] [--seed 0] [--json FILE]

Cases (each on its own set of n demands tau, drawn with the seed):

* generalized_inverse      - ``generalized_inverse(tau)``, (C.1) with the default B_e (its matrix
                             is computed once and cached), input checks included;
* generalized_inverse B, W - ``generalized_inverse(tau, B_e, W)``: the matrix rebuilt per call;
* T @ tau                  - a bare numpy product with the precomputed 5 x 3 matrix, for scale;
* allocate: inside limits  - tau whose generalised inverse is inside the thrust limits (the
                             fast path: the answer is (C.1) itself);
* allocate: feasible, sat. - tau the thrusters can give, but (C.1) exceeds a limit: exact
                             least-norm answer on the limits (Newton iterations);
* allocate: infeasible     - tau beyond the limits (priority N > Y > X), cold start: "near"
                             has every |tau_j| within what that axis can give alone (T_j),
                             "far" has at least one beyond (those rows start on their bounds);
* Allocator 100 Hz (warm)  - an ``Allocator`` fed a 100 Hz demand that sweeps in and out of
                             saturation (the warm start from the previous call).

Each demand is timed ``repeats`` times and its fastest time kept (that removes the scheduler's
interruptions, not the algorithm's spread); the table gives the median, 90th and 99th
percentiles and the maximum over the demands, and the mean Newton iterations. For the warm
case the sequence is replayed ``repeats`` times with a fresh Allocator each time.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time

import numpy as np

import cse1
from cse1.control.allocation import (
    Allocator,
    allocate,
    generalized_inverse,
    generalized_inverse_matrix,
    thrust_configuration,
)

VSP_MAX, BT_MAX = cse1.ThrusterLimits().vsp_max, cse1.ThrusterLimits().bt_max


def _inside(u) -> bool:
    return np.hypot(u[0], u[1]) <= VSP_MAX and np.hypot(u[2], u[3]) <= VSP_MAX and abs(u[4]) <= BT_MAX


def _demands(rng: np.random.Generator, n: int) -> dict[str, np.ndarray]:
    """n demands of each kind (rejection sampling on the allocation result)."""
    B = thrust_configuration()
    T = np.array([2 * VSP_MAX, 2 * VSP_MAX + BT_MAX, 1.968])  # the largest |X|, |Y|, |N|
    sets: dict[str, list] = {"inside": [], "sat": [], "near": [], "far": []}
    while len(sets["inside"]) < n:
        tau = rng.normal(size=3) * [0.6, 0.8, 0.3]
        if _inside(generalized_inverse(tau)):
            sets["inside"].append(tau)
    while len(sets["sat"]) < n:  # tau = B u with u inside the limits, where (C.1) is not
        a = rng.uniform(-np.pi, np.pi, 2)
        m = rng.uniform(0.2, 1.0, 2) * VSP_MAX
        u = np.array(
            [
                m[0] * np.cos(a[0]),
                m[0] * np.sin(a[0]),
                m[1] * np.cos(a[1]),
                m[1] * np.sin(a[1]),
                rng.uniform(-1, 1) * BT_MAX,
            ]
        )
        tau = B @ u
        if not _inside(generalized_inverse(tau)) and allocate(tau).feasible:
            sets["sat"].append(tau)
    while len(sets["near"]) < n or len(sets["far"]) < n:
        tau = rng.uniform(-1.5, 1.5, size=3) * T
        if allocate(tau).feasible:
            continue
        key = "far" if np.any(np.abs(tau) > T) else "near"
        if len(sets[key]) < n:
            sets[key].append(tau)
    return {k: np.array(v) for k, v in sets.items()}


def _per_call(fn, taus: np.ndarray, repeats: int) -> np.ndarray:
    """Fastest of ``repeats`` timings of fn(tau) for each tau [us]."""
    best = np.full(len(taus), np.inf)
    clock = time.perf_counter_ns
    items = [tuple(t) for t in taus]
    for _ in range(repeats):
        for k, tau in enumerate(items):
            t0 = clock()
            fn(tau)
            dt = clock() - t0
            best[k] = min(best[k], dt)
    return best / 1e3


def _stats(us: np.ndarray, iterations: float | None = None) -> dict:
    return {
        "median_us": float(np.median(us)),
        "p90_us": float(np.percentile(us, 90)),
        "p99_us": float(np.percentile(us, 99)),
        "max_us": float(np.max(us)),
        "mean_iterations": iterations,
    }


def _sweep(n: int) -> np.ndarray:
    """A 100 Hz demand that sweeps in and out of saturation (n samples)."""
    t = np.arange(n) * 0.01
    return np.stack([2.2 * np.sin(0.31 * t), 5.0 * np.sin(0.23 * t + 1.0), 1.6 * np.cos(0.17 * t)], axis=1)


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=2000, help="demands per case (default 2000)")
    ap.add_argument("--repeats", type=int, default=5, help="timings per demand, fastest kept (default 5)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", help="write the results to this file")
    args = ap.parse_args(argv)
    rng = np.random.default_rng(args.seed)
    sets = _demands(rng, args.n)
    B = thrust_configuration()
    W = np.ones(5)
    T = generalized_inverse_matrix()
    allocate((0.1, 0.2, 0.3))  # build the cached problem outside the timing

    rows = {}
    rows["generalized_inverse"] = _stats(_per_call(generalized_inverse, sets["inside"], args.repeats))
    rows["generalized_inverse B, W"] = _stats(
        _per_call(lambda t: generalized_inverse(t, B, W), sets["inside"], args.repeats)
    )
    rows["T @ tau (numpy)"] = _stats(_per_call(lambda t: T @ t, np.asarray(sets["inside"]), args.repeats))
    for key, label in (
        ("inside", "allocate: inside limits"),
        ("sat", "allocate: feasible, sat."),
        ("near", "allocate: infeasible, near"),
        ("far", "allocate: infeasible, far"),
    ):
        its = float(np.mean([allocate(t).iterations for t in sets[key]]))
        rows[label] = _stats(_per_call(allocate, sets[key], args.repeats), its)
        rows[label]["share_feasible"] = float(np.mean([allocate(t).feasible for t in sets[key]]))
    # warm start along a trajectory: time each call of a fresh Allocator per replay
    seq = [tuple(t) for t in _sweep(args.n)]
    best = np.full(len(seq), np.inf)
    iters = []
    clock = time.perf_counter_ns
    for _ in range(args.repeats):
        alloc = Allocator()
        iters = []
        for k, tau in enumerate(seq):
            t0 = clock()
            a = alloc(tau)
            dt = clock() - t0
            best[k] = min(best[k], dt)
            iters.append(a.iterations)
    rows["Allocator 100 Hz (warm)"] = _stats(best / 1e3, float(np.mean(iters)))
    rows["Allocator 100 Hz (warm)"]["share_feasible"] = float(np.mean([allocate(t).feasible for t in seq]))
    cold_iters = float(np.mean([allocate(t).iterations for t in seq]))
    rows["allocate on the same sweep (cold)"] = _stats(
        _per_call(allocate, np.array(seq), args.repeats), cold_iters
    )

    info = {
        "python": platform.python_version(),
        "numpy": np.__version__,
        "machine": platform.machine(),
        "cpus": os.cpu_count(),
        "loadavg": os.getloadavg() if hasattr(os, "getloadavg") else None,
        "n": args.n,
        "repeats": args.repeats,
        "seed": args.seed,
    }
    print(
        f"cse1.control.allocation  (python {info['python']}, numpy {info['numpy']}, {info['cpus']} cpus, "
        f"load {', '.join(f'{x:.2f}' for x in info['loadavg'] or ())}; n = {args.n}, best of {args.repeats})"
    )
    print(f"{'case':34s} {'median':>8s} {'p90':>8s} {'p99':>8s} {'max':>8s}  {'iters':>6s}  feasible")
    for name, r in rows.items():
        its = "" if r["mean_iterations"] is None else f"{r['mean_iterations']:.2f}"
        feas = "" if "share_feasible" not in r else f"{100 * r['share_feasible']:.0f} %"
        print(
            f"{name:34s} {r['median_us']:8.1f} {r['p90_us']:8.1f} {r['p99_us']:8.1f} {r['max_us']:8.1f}  {its:>6s}  {feas}"
        )
    print("(microseconds per call; 100 Hz control leaves 10000 us per step)")
    out = {"info": info, "cases": rows}
    if args.json:
        with open(args.json, "w") as f:
            json.dump(out, f, indent=2)
    return out


if __name__ == "__main__":
    main()
