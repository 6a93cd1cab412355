"""Bezier path generator: cost per generator call and per eta_d evaluation, and the placement KPIs, in one run.

Run:  /tmp/venv0/bin/python benchmarks/bezier.py      (--json out.json to save, --plot out.png for a figure)

1. Generator calls: ``BezierPath.add_waypoint`` (one segment: P0..P3 by (5.2.7), P4..P6 placed,
   curvature checked) on the straight-line hybrid A* WPs of the evaluation map (Fig. 6.5.3
   style, 15 segments), for pragmatic / brute-force / SLSQP placement and both WP headings. Mean
   µs per call over ``--repeats`` builds (best build), the first call excluded as in Table 6.5.2,
   with the KPIs of the resulting path (length, max curvature, feasibility; Table 6.5.2 style).
   ``on_infeasible="relax"`` so that every combination yields a path.
2. eta_d evaluations: ``evaluate(s)`` (eta_d and three s-derivatives) and ``speed(s, U)`` at a
   fresh scalar s each call (the controller's hot path), and the vectorised per-point cost.
3. Brute force vs SLSQP for (5.2.11) on random 14 x 14 maps (hybrid A* WPs): length, curvature
   and time, zeta fixed (Table 6.5.1) and from the occupancy grid.
4. Leg heading (5.2.6) vs bisector heading on zig-zag WP lists: max curvature.
5. The deviation KPIs (6.5.2) of Table 6.5.2: the backstepping controller (cse1.control.backstepping, if
   present) on the control design model (3.2.1), forward Euler, no noise.
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import time

import numpy as np

from cse1.guidance import hybrid_astar
from cse1.guidance.bezier import BezierParams, BezierPath, CurvatureInfeasibleError
from cse1.systems import scenarios


def evaluation_waypoints() -> np.ndarray:
    occ, cell, start, goal = scenarios.evaluation_map()
    return hybrid_astar.plan(occ, cell, start, goal, primitives="straight", record_tree=False).waypoints


def build(W: np.ndarray, params: BezierParams) -> tuple[BezierPath, list[float]]:
    """Incremental build (as the planner forwards WPs); returns the path and per-call times [s]."""
    path = BezierPath(W[0], 0.0, params)
    times = []
    for k in range(1, len(W)):
        nxt = W[k + 1] if k + 1 < len(W) else None
        t0 = time.perf_counter()
        path.add_waypoint(W[k], next_wp=nxt if params.heading == "bisector" else None)
        times.append(time.perf_counter() - t0)
    return path, times


def generator_calls(W: np.ndarray, repeats: int) -> dict:
    out = {}
    for heading in ("bisector", "leg"):
        for method in ("pragmatic", "brute", "slsqp"):
            params = BezierParams(method=method, heading=heading, on_infeasible="relax")
            build(W, params)  # warm-up (caches)
            best = math.inf
            for _ in range(repeats):
                path, times = build(W, params)
                best = min(best, float(np.mean(times[1:])))
            kmax, _ = path.max_curvature()
            out[f"{method}/{heading}"] = {
                "us_per_call": best * 1e6,
                "length_m": path.length(),
                "kappa_max": kmax,
                "all_feasible": all(s.feasible for s in path.segments),
                "corridor_ok": bool(path.corridor_check().all()),
                "relaxed_segments": sum("relaxed" in s.method for s in path.segments),
            }
    return out


def eta_d_calls(W: np.ndarray, n: int = 20000) -> dict:
    path = BezierPath.from_waypoints(W, psi0=0.0)
    s = np.random.default_rng(0).uniform(0.0, path.s_max, n)
    sl = s.tolist()
    for x in sl[:100]:
        path.evaluate(x)
    t0 = time.perf_counter()
    for x in sl:
        path.evaluate(x)
    t_eval = (time.perf_counter() - t0) / n
    t0 = time.perf_counter()
    for x in sl:
        path.speed(x, 0.2)
    t_speed = (time.perf_counter() - t0) / n
    t0 = time.perf_counter()
    for x in sl:  # what a controller step asks for: eta_d, eta_d_s, eta_d_s2 (one evaluation, cached)
        path.eta_d(x), path.eta_d_s(x), path.eta_d_s2(x)
    t_three = (time.perf_counter() - t0) / n
    t0 = time.perf_counter()
    path.evaluate(s)
    t_vec = (time.perf_counter() - t0) / n
    return {"evaluate_us": t_eval * 1e6, "speed_us": t_speed * 1e6, "eta_d+eta_d_s+eta_d_s2_us": t_three * 1e6,
            "vectorised_us_per_point": t_vec * 1e6}


def random_map(seed: int, n: int = 14, density: float = 0.12) -> np.ndarray:
    from scipy import ndimage

    rng = np.random.default_rng(seed)
    while True:
        occ = np.zeros((n, n), dtype=bool)
        while occ.mean() < density:
            h, w = rng.integers(1, 4, size=2)
            i, j = rng.integers(0, n - h + 1), rng.integers(0, n - w + 1)
            occ[i:i + h, j:j + w] = True
        occ[:3, n - 3:] = False
        occ[n - 3:, :3] = False
        lab, _ = ndimage.label(~occ)
        if lab[0, n - 1] == lab[n - 1, 0]:
            return occ
        seed += 1000
        rng = np.random.default_rng(seed)


def brute_vs_slsqp(n_maps: int) -> dict:
    cell = (3.0, 3.0)
    rows = []
    for seed in range(n_maps):
        occ = random_map(seed)
        res = hybrid_astar.plan(occ, cell, (1.5, 40.5, 0.0), (40.5, 1.5), record_tree=False)
        if not res.found:
            continue
        W = res.waypoints
        for method in ("brute", "slsqp"):
            for zeta_mode in ("fixed", "occupancy"):
                kw = {"occupancy": occ, "cell": cell} if zeta_mode == "occupancy" else {}
                t0 = time.perf_counter()
                try:
                    p = BezierPath.from_waypoints(W, psi0=0.0, method=method, **kw)
                except CurvatureInfeasibleError:
                    rows.append((seed, method, zeta_mode, None))
                    continue
                dt = (time.perf_counter() - t0) / p.n_segments
                rows.append((seed, method, zeta_mode, (p.length(), p.max_curvature()[0], dt, p.n_segments)))
    out = {}
    for zeta_mode in ("fixed", "occupancy"):
        b = {r[0]: r[3] for r in rows if r[1] == "brute" and r[2] == zeta_mode}
        s = {r[0]: r[3] for r in rows if r[1] == "slsqp" and r[2] == zeta_mode}
        both = [k for k in b if b[k] is not None and s.get(k) is not None]
        if not both:
            continue
        dl = np.array([s[k][0] - b[k][0] for k in both])
        out[zeta_mode] = {
            "paths": len(both),
            "infeasible_brute": sum(v is None for v in b.values()),
            "infeasible_slsqp": sum(v is None for v in s.values()),
            "length_brute_mean_m": float(np.mean([b[k][0] for k in both])),
            "length_slsqp_minus_brute_mean_m": float(dl.mean()),
            "length_slsqp_minus_brute_min_m": float(dl.min()),
            "kappa_max_brute_mean": float(np.mean([b[k][1] for k in both])),
            "kappa_max_slsqp_mean": float(np.mean([s[k][1] for k in both])),
            "us_per_segment_brute": float(np.mean([b[k][2] for k in both]) * 1e6),
            "us_per_segment_slsqp": float(np.mean([s[k][2] for k in both]) * 1e6),
        }
    return out


def zigzag(n: int, leg: float, angle: float) -> np.ndarray:
    W = [np.zeros(2)]
    for k in range(n):
        a = angle if k % 2 == 0 else -angle
        W.append(W[-1] + leg * np.array([math.cos(a), math.sin(a)]))
    return np.array(W)


def headings_on_zigzags() -> dict:
    out = {}
    for deg in (15, 30, 45):
        W = zigzag(9, 4.24, math.radians(deg))
        row = {}
        for method in ("pragmatic", "brute"):
            for corridor in (False, True):
                for heading in ("leg", "bisector"):
                    p = BezierPath.from_waypoints(W, heading=heading, method=method, corridor=corridor,
                                                  on_infeasible="relax")
                    ok = all(s.feasible for s in p.segments)
                    relaxed = sum("relaxed" in s.method for s in p.segments)
                    row[f"{method}/{'corridor' if corridor else 'free'}/{heading}"] = (
                        round(p.max_curvature()[0], 3), ok, relaxed)
        out[f"turn {2 * deg} deg"] = row
    return out


def closed_loop(W: np.ndarray, u_ref: float = 0.2, dt: float = 0.01) -> dict:
    """Table 6.5.2's deviations (6.5.2): the backstepping controller on the design model (3.2.1).

    Needs cse1.control.backstepping (5.3); forward Euler at dt, no noise, no bias, U_ref = 0.2 m/s, from
    the path's start pose, until s reaches the end. Skipped if the controller is not available.
    """
    try:
        from cse1.control.backstepping import ManeuveringController
        from cse1.physics.design_model import DesignModel
    except ImportError:  # pragma: no cover - the controller is another block
        return {}
    model = DesignModel.from_vessel()
    out = {}
    for method, heading in (("pragmatic", "bisector"), ("brute", "bisector"), ("brute", "leg")):
        path = BezierPath.from_waypoints(W, psi0=0.0, method=method, heading=heading)
        ctl = ManeuveringController(path, path.speed_profile(u_ref), model=model, s_max=path.s_max)
        eta = path.eta_d(0.0).copy()
        nu = np.zeros(3)
        track, svals = [], []
        t0 = time.perf_counter()
        t = 0.0
        for _ in range(int(3 * path.length() / u_ref / dt)):
            tau = ctl.update(eta, nu, t, dt)
            c, s_ = math.cos(eta[2]), math.sin(eta[2])
            eta = eta + dt * np.array([c * nu[0] - s_ * nu[1], s_ * nu[0] + c * nu[1], nu[2]])
            nu = nu + dt * model.nu_dot(nu, tau, psi=eta[2])
            t += dt
            track.append(eta[:2].copy())
            svals.append(ctl.s)
            if ctl.s >= path.s_max - 1e-9:
                break
        wall = time.perf_counter() - t0
        track = np.array(track)
        dev = path.deviation(track)
        lit = path.deviation(track, s=np.array(svals))
        out[f"{method}/{heading}"] = {"sim_time_s": t, "steps": len(track), "wall_s": wall,
                                      "avg_dev_m": dev.mean, "max_dev_m": dev.max,
                                      "avg_dev_6_5_2_literal_m": lit.mean, "max_dev_6_5_2_literal_m": lit.max}
    return out


def plot(W: np.ndarray, filename: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Rectangle

    occ, cell, _, _ = scenarios.evaluation_map()
    fig, (ax, ax2, ax3) = plt.subplots(1, 3, figsize=(17, 5.5), layout="constrained")
    for i, j in np.argwhere(occ):
        ax.add_patch(Rectangle((j * cell[1], i * cell[0]), cell[1], cell[0], color="0.6"))
    ax.plot(W[:, 1], W[:, 0], "k.--", lw=0.8, label="WPs (straight-line hybrid A*)")
    cases = [("pragmatic", "bisector", "C0"), ("brute", "bisector", "C1"), ("slsqp", "bisector", "C2"),
             ("brute", "leg", "C3")]
    for method, heading, color in cases:
        p = BezierPath.from_waypoints(W, psi0=0.0, method=method, heading=heading)
        smp = p.sample(3000)
        k, _ = p.max_curvature()
        lab = f"{method}, {heading}: L = {p.length():.2f} m, max kappa = {k:.2f} 1/m"
        ax.plot(smp.eta[:, 1], smp.eta[:, 0], color=color, lw=1.2, label=lab)
        ax2.plot(smp.s, smp.kappa, color=color, lw=1.0, label=f"{method}, {heading}")
    ax.set_xlim(0, 42)
    ax.set_ylim(0, 42)
    ax.set_aspect("equal")
    ax.set_xlabel("East y [m]")
    ax.set_ylabel("North x [m]")
    ax.legend(fontsize=7, loc="lower left")
    ax.set_title("Bezier paths on the evaluation map (zeta = 1.5 m, kappa_max = 3 1/m)", fontsize=9)
    ax2.axhline(3.0, color="r", lw=0.8, ls=":")
    ax2.axhline(-3.0, color="r", lw=0.8, ls=":")
    ax2.set_xlabel("path parameter s (segment l = floor(s) + 1)")
    ax2.set_ylabel("signed curvature kappa [1/m] (> 0: starboard)")
    ax2.legend(fontsize=7)
    ax2.set_title("Curvature along the paths", fontsize=9)
    Z = zigzag(9, 4.24, math.radians(30))
    ax3.plot(Z[:, 1], Z[:, 0], "k.--", lw=0.8, label="WPs (60 deg turns)")
    for heading, corridor, color in (("leg", False, "C3"), ("bisector", False, "C0"), ("bisector", True, "C2")):
        p = BezierPath.from_waypoints(Z, heading=heading, corridor=corridor)
        smp = p.sample(2000)
        ax3.plot(smp.eta[:, 1], smp.eta[:, 0], color=color, lw=1.2,
                 label=f"pragmatic, {heading}, corridor {'on' if corridor else 'off'}: "
                       f"max kappa = {p.max_curvature()[0]:.2f} 1/m")
    ax3.set_xlim(-1.0, 8.0)
    ax3.set_xlabel("East y [m] (axes not to scale)")
    ax3.set_ylabel("North x [m]")
    ax3.legend(fontsize=7, loc="lower right")
    ax3.set_title("Zig-zag: heading at the WP along the leg (5.2.6) or the bisector", fontsize=9)
    fig.savefig(filename, dpi=120)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--maps", type=int, default=20, help="random maps for brute force vs SLSQP")
    ap.add_argument("--json", help="write the numbers to this file")
    ap.add_argument("--plot", help="write a figure (paths and curvature) to this file")
    ap.add_argument("--no-closed-loop", action="store_true", help="skip the closed-loop deviation KPIs")
    args = ap.parse_args()

    W = evaluation_waypoints()
    res = {"platform": platform.platform(), "python": platform.python_version(), "segments": len(W) - 1}
    print(f"evaluation map: {len(W) - 1} segments, straight-line hybrid A* WPs")

    res["generator"] = generator_calls(W, args.repeats)
    print("\n1. path-generator call (add_waypoint), mean over the segments, first excluded")
    print(f"{'method/heading':22s} {'us/call':>9s} {'length m':>9s} {'max kappa':>10s}  feasible corridor relaxed")
    for k, v in res["generator"].items():
        print(f"{k:22s} {v['us_per_call']:9.0f} {v['length_m']:9.3f} {v['kappa_max']:10.3f}  "
              f"{v['all_feasible']!s:8s} {v['corridor_ok']!s:8s} {v['relaxed_segments']}")

    res["eta_d"] = eta_d_calls(W)
    print("\n2. eta_d evaluation (scalar s, fresh each call)")
    for k, v in res["eta_d"].items():
        print(f"  {k:32s} {v:8.2f} us")

    res["brute_vs_slsqp"] = brute_vs_slsqp(args.maps)
    print(f"\n3. (5.2.11) brute force (N_ss = 40) vs SLSQP on {args.maps} random maps")
    for k, v in res["brute_vs_slsqp"].items():
        print(f"  zeta {k}: " + ", ".join(f"{a} = {b:.4g}" if isinstance(b, float) else f"{a} = {b}" for a, b in v.items()))

    res["headings"] = headings_on_zigzags()
    print("\n4. max curvature [1/m] on zig-zags (9 legs of 4.24 m): (value, kappa_max met, segments relaxed)")
    for k, v in res["headings"].items():
        print(f"  {k}: " + "; ".join(f"{a} {b}" for a, b in v.items()))

    if not args.no_closed_loop:
        res["closed_loop"] = closed_loop(W)
        print("\n5. closed loop: backstepping (5.3) on the design model (3.2.1), U_ref = 0.2 m/s, dt = 0.01 s")
        for k, v in res["closed_loop"].items():
            print(f"  {k:20s} " + ", ".join(f"{a} = {b:.4g}" for a, b in v.items()))

    if args.plot:
        plot(W, args.plot)
        print(f"\nfigure written to {args.plot}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(res, f, indent=2)


if __name__ == "__main__":
    main()
