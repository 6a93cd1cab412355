"""Monte Carlo encounters: many seeded random one-TS encounters, with and without the trap fix.

Run:  .venv/bin/python benchmarks/encounters.py [--n N] [--seed S] [--vessel kinematic|mujoco]
                                                [--jobs J] [--json FILE] [--dump DIR]

Every encounter is simulated twice by :func:`cse1.systems.runner.run` (receding-horizon planner, LOS,
the vessel), on the same scenario and TS random stream: once with cse1's planner as it is
(``RegionParams(escape=True)``, "fix") and once with the thesis' behaviour without the trap fix
(``RegionParams(escape=False)``, "thesis"). Both columns of the table are measured in one run.
Runs go to ``--jobs`` worker processes (default 2); a line per finished run goes to stderr.

The encounter distribution
--------------------------
OS as in Table 6.4.1 (the ``head_on`` scenario as template): start (1.5, 40.5) m, psi0 = 0
(North), U = 0.2 m/s, target (40.5, 1.5) m, empty 42 x 42 m workspace with 3 m cells, r_d = 20 m,
safe distance 2 L, acceptance 0.5 m, h = 0.01 s, T_max = 600 s. One TS (disk radius L/2) per run.

The reference for placing the TS is the OS's *route without any TS*: not the straight line to the
target but, with the hybrid A* straight primitives, a dog-leg (1.5, 40.5) -> (28.4, 23.6) ->
(40.5, 1.5) m (courses -32.7 deg, then -62.9 deg; 7 m off the straight line at the corner),
length D = 57.0 m, flown at U. It is frozen here (:data:`ROUTE`, fitted to the kinematic run;
the run at abfb6e5 lies within 0.55 m of it) so the encounters do not change with the planner; every
benchmark run first re-flies it and prints the deviation. Each encounter i draws, from its own
generator ``default_rng(SeedSequence(S, spawn_key=(i,)))`` (so encounter i does not depend on N):

1. motion: ``"random_walk"`` (6.4.3, +-1 deg per step h) with probability 1/2, else
   ``"straight"``; the TS random-walk seed, an integer (the scenario's ``seed``);
2. relative course psi_rel ~ U(-pi, pi) to the route's course chi at the meeting point (pi:
   reciprocal / head-on, about +-pi/2: crossing, from starboard for psi_rel < 0, from port for
   psi_rel > 0, about 0: same course, the OS overtaking);
3. then, redrawn together until the TS starts inside the workspace (at least its radius from the
   edges) and more than 2 L from the OS:

   * f ~ U(0.3, 0.7): the fraction of the route at which the two would meet, M = route(f D),
     reached by the OS at t_m = f D / U;
   * k ~ U(0.3, 1.0): the TS speed k U (so the TS never overtakes the OS);
   * b ~ U(-4, 4) m: the miss distance. The TS is placed so that, were both to keep course and
     speed, the closest point of approach would be at t_m at distance |b| (the TS is at M + b w
     at t_m, w the unit normal to the relative velocity), i.e.
     ``p_ts(0) = M + b w - k U t_m (cos, sin)(chi + psi_rel)``.

   psi_rel is drawn once, before the redraws, so its distribution stays uniform; the rejection
   shifts only (f, k, b) (about 1.6 draws per encounter on average).

So every run is a collision course or a near miss (|b| <= 4 m; 2 L = 2.21 m). The design of
placing the TS on the straight line at a fraction of the way plus a lateral offset, without
timing, leaves about 88 % of the draws with a no-avoidance CPA above 2 L (median 12 m), and
aiming at the straight line rather than the route misses the OS by up to 7 m more and turns
near-reciprocal TS into port-side crossings. The rule the planner actually applies is reported
(the first rule other than "none" in ``log.rules``) with its share, so the mix is visible;
with psi_rel uniform, HO (|psi_rel - pi| < 22.5 deg and the TS within 22.5 deg of the bow) is
at most an eighth of the runs. psi_rel is relative to the leg of the meeting point; the rule is
classified when the TS enters r_d = 20 m, so for meeting points just past the corner the OS is
still on the first leg, 30 deg off, when it classifies (a reciprocal TS of leg 2 is then a
crossing from port, SO).

Reported per configuration: collisions (count, rate with a 95 % Wilson interval), traps
(``outcome.trapped``), runs that did not reach the target, the minimum OS-TS centre distance
(min / 5th percentile / median, and how many runs came closer than 2 L), time in DP, replans
and planner wall time per call, wall time per simulated minute; paired trap counts; a table per
first rule. Runs that raise or exceed ``--timeout`` are listed with their seeds.

Reproducing one encounter (``--index I`` runs just that one and prints ``log.summary()``)::

    from benchmarks.encounters import scenario_for, planner_params    # from the repo root
    from cse1.systems.runner import run
    sc = scenario_for(S, I)
    log = run(sc, vessel="kinematic", seed=sc.seed, planner=planner_params(sc, escape=False))
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import multiprocessing as mp
import os
import platform
import signal
import subprocess
import sys
import time
import traceback

import numpy as np

TEMPLATE = "head_on"
#: The distribution (module docstring).
PSI_REL = (-math.pi, math.pi)
FRACTION = (0.3, 0.7)
SPEED_FACTOR = (0.3, 1.0)
MISS = (-4.0, 4.0)
WALK_SHARE = 0.5
WALK_STEP = math.radians(1.0)
MIN_START_RANGE = 2.0  # [L]
#: The OS's route without any TS (module docstring): start, corner, target [m]. Frozen, so the
#: encounters do not change when the planner does; main() prints how far today's route is off.
ROUTE = ((1.5, 40.5), (28.4, 23.6), (40.5, 1.5))
L = 1.105  # CSEI length [m] (cse1.physics.vessel.LENGTH)
CONFIGS = (("fix", True), ("thesis", False))
DEFAULT_N = 40
DEFAULT_TIMEOUT = {"kinematic": 240.0, "mujoco": 3600.0}
RULE_ORDER = ("HO", "GW", "SO", "OTp", "OTs", "none")


# ------------------------------------------------------------------------------------------------
# the encounters
# ------------------------------------------------------------------------------------------------


def _load_template():
    from cse1.systems.scenarios import load

    return load(TEMPLATE)


def _template_numbers() -> dict:
    t = _load_template()
    return {"start": tuple(t.start), "goal": tuple(t.goal), "U": t.speed, "extent": t.extent}


def _route_point(s: float) -> tuple[np.ndarray, float]:
    """Point at arc length ``s`` [m] along :data:`ROUTE`, and the course of its leg [rad]."""
    pts = np.asarray(ROUTE, float)
    for j in range(len(pts) - 1):
        a, b = pts[j], pts[j + 1]
        seg = float(np.linalg.norm(b - a))
        if s <= seg or j == len(pts) - 2:
            u = (b - a) / seg
            return a + min(s, seg) * u, math.atan2(u[1], u[0])
        s -= seg
    raise AssertionError  # pragma: no cover


def route_length() -> float:
    pts = np.asarray(ROUTE, float)
    return float(np.sum(np.linalg.norm(np.diff(pts, axis=0), axis=1)))


def route_deviation(track: np.ndarray) -> float:
    """Largest distance [m] of the points ``track`` (n, 2) from :data:`ROUTE`."""
    pts = np.asarray(ROUTE, float)
    best = np.full(len(track), np.inf)
    for a, b in itertools.pairwise(pts):
        ab = b - a
        t = np.clip((track - a) @ ab / (ab @ ab), 0.0, 1.0)
        best = np.minimum(best, np.linalg.norm(track - (a + t[:, None] * ab), axis=1))
    return float(best.max())


def draw_encounter(seed: int, index: int, template: dict | None = None) -> dict:
    """The TS of encounter ``index`` under ``--seed seed`` (plain numbers; module docstring)."""
    tp = _template_numbers() if template is None else template
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(index,)))
    S = np.asarray(tp["start"][:2], float)
    U, (LX, LY) = tp["U"], tp["extent"]
    D = route_length()
    walk = bool(rng.random() < WALK_SHARE)
    world_seed = int(rng.integers(0, 2**31 - 1))
    psi_rel = float(rng.uniform(*PSI_REL))
    r_ts = L / 2
    for tries in range(1, 10_001):
        f, k, b = (float(rng.uniform(*r)) for r in (FRACTION, SPEED_FACTOR, MISS))
        t_m = f * D / U
        M, chi = _route_point(f * D)
        psi = chi + psi_rel
        d_ts = np.array([math.cos(psi), math.sin(psi)])
        v_rel = k * U * d_ts - U * np.array([math.cos(chi), math.sin(chi)])
        w = np.array([-v_rel[1], v_rel[0]]) / max(float(np.linalg.norm(v_rel)), 1e-12)
        p0 = M + b * w - k * U * t_m * d_ts
        inside = r_ts <= p0[0] <= LX - r_ts and r_ts <= p0[1] <= LY - r_ts
        if inside and np.linalg.norm(p0 - S) > MIN_START_RANGE * L:
            break
    else:  # pragma: no cover - every psi_rel has valid (f, k, b)
        raise RuntimeError(f"encounter {index} (seed {seed}): no valid draw in 10000 tries")
    return {
        "index": index, "seed": seed, "world_seed": world_seed,
        "motion": "random_walk" if walk else "straight",
        "psi_rel_deg": math.degrees(psi_rel), "fraction": f, "speed_factor": k, "miss": b,
        "tries": tries, "x": float(p0[0]), "y": float(p0[1]), "psi": float(psi), "speed": k * U,
        "t_meet": t_m, "meet_x": float(M[0]), "meet_y": float(M[1]),
    }  # fmt: skip


def scenario_for(seed: int, index: int, params: dict | None = None):
    """The :class:`cse1.systems.scenarios.Scenario` of encounter ``index`` under ``--seed seed``."""
    from cse1.guidance.world import TargetShipSpec
    from cse1.systems.scenarios import load

    p = draw_encounter(seed, index) if params is None else params
    ts = TargetShipSpec(p["x"], p["y"], p["psi"], p["speed"], motion=p["motion"], walk_step=WALK_STEP,
                        name="TS")
    return load(TEMPLATE).replace(
        name=f"mc_s{seed}_i{index}",
        description=(f"benchmarks/encounters.py --seed {seed}, encounter {index}: psi_rel "
                     f"{p['psi_rel_deg']:.1f} deg, TS {p['speed_factor']:.2f} U, {p['motion']}, "
                     f"meeting at {p['fraction']:.2f} of the way, nominal miss {p['miss']:+.2f} m"),
        ships=(ts,), expected=(), seed=p["world_seed"],
    )  # fmt: skip


def check_route(vessel: str = "kinematic") -> float:
    """Largest distance [m] of the OS's track without any TS from :data:`ROUTE` (one run)."""
    from cse1.systems.runner import run

    sc = _load_template().replace(ships=(), expected=())
    return route_deviation(run(sc, vessel=vessel).eta[:, :2])


def planner_params(scenario, escape: bool = True):
    """The runner's default planner for ``scenario`` ("fix"), or the thesis' planner (regions and
    hybrid A* alone, no trap fix: ``escape=False``)."""
    from cse1.guidance.colregs import RegionParams
    from cse1.systems.runner import planner_params as default

    p = default(scenario)
    return p if escape else p.replace(rules_of_the_road=False, regions=RegionParams(escape=False))


# ------------------------------------------------------------------------------------------------
# the worker (top level: picklable; cse1 imported inside)
# ------------------------------------------------------------------------------------------------


class _Timeout(Exception):
    pass


def _alarm(signum, frame):
    raise _Timeout()


def _first_rule(rules: np.ndarray) -> str:
    col = [str(r) for r in rules[:, 0]] if rules.size else []
    return next((r for r in col if r != "none"), "none")


def simulate(task: tuple) -> dict:
    """One run: ``(params, config name, escape, vessel, timeout)`` -> a plain record."""
    params, config, escape, vessel, timeout = task
    from cse1.systems.runner import run

    rec = {"index": params["index"], "config": config, "escape": escape, "vessel": vessel,
           "encounter": params, "error": None}  # fmt: skip
    t0 = time.perf_counter()
    use_alarm = timeout and hasattr(signal, "SIGALRM")
    if use_alarm:
        old = signal.signal(signal.SIGALRM, _alarm)
        signal.setitimer(signal.ITIMER_REAL, timeout)
    try:
        sc = scenario_for(params["seed"], params["index"], params)
        log = run(sc, vessel=vessel, seed=sc.seed, planner=planner_params(sc, escape))
        if use_alarm:
            signal.setitimer(signal.ITIMER_REAL, 0)
        o = log.outcome
        rec["outcome"] = o.as_dict()
        rec["first_rule"] = _first_rule(log.rules)
        rec["rules"] = sorted({str(r) for r in log.rules.ravel()} - {"none"})
        rec["sim_time"] = float(log.t[-1])
    except _Timeout:
        rec["error"] = f"timeout: still running after {timeout:g} s wall"
    except Exception as exc:  # noqa: BLE001 - every failure is reported with its seed
        if use_alarm:
            signal.setitimer(signal.ITIMER_REAL, 0)
        rec["error"] = f"{type(exc).__name__}: {exc}"
        rec["traceback"] = traceback.format_exc()
    finally:
        if use_alarm:
            signal.setitimer(signal.ITIMER_REAL, 0)
            signal.signal(signal.SIGALRM, old)
    rec["wall"] = time.perf_counter() - t0
    return rec


def _revision() -> str:
    """``git describe --always --dirty`` of the checkout (the code the figures are for), or "?"."""
    try:
        out = subprocess.run(["git", "describe", "--always", "--dirty"], check=False, capture_output=True,
                             text=True, timeout=10, cwd=os.path.dirname(os.path.abspath(__file__)))
        return out.stdout.strip() or "?"
    except (OSError, subprocess.SubprocessError):
        return "?"


def _worker_init() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is handled by the parent


# ------------------------------------------------------------------------------------------------
# statistics
# ------------------------------------------------------------------------------------------------


def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """95 % Wilson score interval of a binomial rate k / n."""
    if n == 0:
        return (math.nan, math.nan)
    p = k / n
    den = 1 + z * z / n
    mid = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return (max(0.0, mid - half), min(1.0, mid + half))


def summarise(recs: list[dict], safe: float) -> dict:
    ok = [r for r in recs if r["error"] is None]
    o = [r["outcome"] for r in ok]
    n = len(ok)
    coll = [r for r in ok if r["outcome"]["collisions"]]
    trap = [r for r in ok if r["outcome"]["trapped"]]
    miss = [r for r in ok if not r["outcome"]["reached"]]
    dmin = np.array([min(x["min_distance"]) for x in o]) if o else np.zeros(0)
    dp = np.array([x["dp_time"] for x in o])
    replans = np.array([x["replans"] for x in o])
    plan_total = sum(x["plan_time_mean"] * x["replans"] for x in o)
    sim = sum(r["sim_time"] for r in ok)
    wall = sum(r["outcome"]["wall_time"] for r in ok)
    arrive = [x["time"] for x in o if x["reached"]]
    pct = (lambda a, q: float(np.percentile(a, q)) if len(a) else math.nan)
    return {
        "runs": len(recs), "completed": n, "errors": len(recs) - n,
        "collisions": len(coll), "collision_rate": len(coll) / n if n else math.nan,
        "collision_ci": wilson(len(coll), n),
        "trapped": len(trap), "trap_rate": len(trap) / n if n else math.nan, "trap_ci": wilson(len(trap), n),
        "not_reached": len(miss), "not_reached_rate": len(miss) / n if n else math.nan,
        "not_reached_ci": wilson(len(miss), n),
        "min_distance_min": float(dmin.min()) if n else math.nan,
        "min_distance_p5": pct(dmin, 5), "min_distance_median": pct(dmin, 50),
        "below_safe": int(np.sum(dmin < safe)),
        "dp_time_mean": float(dp.mean()) if n else math.nan, "dp_runs": int(np.sum(dp > 0)),
        "dp_time_max": float(dp.max()) if n else math.nan,
        "evade_time_mean": float(np.mean([x["evade_time"] for x in o])) if n else math.nan,
        "replans_mean": float(replans.mean()) if n else math.nan,
        "replans_max": int(replans.max()) if n else 0,
        "plan_time_per_call": plan_total / replans.sum() if n and replans.sum() else math.nan,
        "plan_time_max": max((x["plan_time_max"] for x in o), default=math.nan),
        "arrival_median": pct(np.array(arrive), 50),
        "sim_time": sim, "wall_time": wall,
        "wall_per_sim_minute": 60 * wall / sim if sim else math.nan,
        "collision_runs": [r["index"] for r in coll], "trapped_runs": [r["index"] for r in trap],
        "not_reached_runs": [r["index"] for r in miss],
    }  # fmt: skip


def _rate(k: int, rate: float, ci) -> str:
    if math.isnan(rate):
        return "-"
    return f"{k} ({100 * rate:.1f} %, {100 * ci[0]:.0f}-{100 * ci[1]:.0f})"


def print_report(summ: dict, by_rule: dict, paired: dict, n_enc: int, safe: float) -> None:
    a, b = summ["fix"], summ["thesis"]
    rows = [
        ("runs completed (errors)", *(f"{s['completed']} ({s['errors']})" for s in (a, b))),
        ("collisions (rate, 95 % CI)", *(_rate(s["collisions"], s["collision_rate"], s["collision_ci"]) for s in (a, b))),
        ("trapped", *(_rate(s["trapped"], s["trap_rate"], s["trap_ci"]) for s in (a, b))),
        ("target not reached", *(_rate(s["not_reached"], s["not_reached_rate"], s["not_reached_ci"]) for s in (a, b))),
        ("min distance to TS: min [m]", *(f"{s['min_distance_min']:.2f}" for s in (a, b))),
        ("  5th percentile [m]", *(f"{s['min_distance_p5']:.2f}" for s in (a, b))),
        ("  median [m]", *(f"{s['min_distance_median']:.2f}" for s in (a, b))),
        (f"  runs closer than 2 L = {safe:.2f} m", *(str(s["below_safe"]) for s in (a, b))),
        ("time in DP: mean per run [s]", *(f"{s['dp_time_mean']:.1f}" for s in (a, b))),
        ("  runs with DP (max [s])", *(f"{s['dp_runs']} ({s['dp_time_max']:.1f})" for s in (a, b))),
        ("time evading: mean per run [s]", *(f"{s['evade_time_mean']:.1f}" for s in (a, b))),
        ("replans per run: mean (max)", *(f"{s['replans_mean']:.1f} ({s['replans_max']})" for s in (a, b))),
        ("planner time per call: mean [ms]", *(f"{1e3 * s['plan_time_per_call']:.1f}" for s in (a, b))),
        ("  max [ms]", *(f"{1e3 * s['plan_time_max']:.1f}" for s in (a, b))),
        ("arrival time, median of reached [s]", *(f"{s['arrival_median']:.1f}" for s in (a, b))),
        ("simulated time [min]", *(f"{s['sim_time'] / 60:.1f}" for s in (a, b))),
        ("wall time per simulated minute [s]", *(f"{s['wall_per_sim_minute']:.2f}" for s in (a, b))),
    ]  # fmt: skip
    w0 = max(len(r[0]) for r in rows) + 2
    w1 = max(24, *(len(r[1]) + 2 for r in rows))
    print(f"\n{n_enc} encounters x 2 configurations; fix = RegionParams(escape=True) (cse1's planner), "
          f"thesis = escape=False (no trap fix)")
    print(f"{'':<{w0}}{'fix':>{w1}}{'thesis':>{w1}}")
    for r in rows:
        print(f"{r[0]:<{w0}}{r[1]:>{w1}}{r[2]:>{w1}}")
    print(f"\ntraps, paired by encounter: thesis only {paired['thesis_only']}, fix only {paired['fix_only']}, "
          f"both {paired['both']}, neither {paired['neither']}")
    print("\nby the first rule the planner applied (log.rules), fix / thesis:")
    head = f"  {'rule':<6}{'runs':>12}{'collisions':>13}{'trapped':>11}{'not reached':>14}{'median min d [m]':>20}"
    print(head)
    for rule, d in by_rule.items():
        f_, t_ = d["fix"], d["thesis"]
        share = f"{d['n']} ({100 * d['n'] / max(n_enc, 1):.0f} %)"
        md = f"{f_['median_d']:.2f} / {t_['median_d']:.2f}"
        print(f"  {rule:<6}{share:>12}{f_['collisions']:>7d} / {t_['collisions']:<3d}{f_['trapped']:>5d} / {t_['trapped']:<3d}"
              f"{f_['not_reached']:>8d} / {t_['not_reached']:<3d}{md:>19}")


def by_first_rule(recs: list[dict]) -> dict:
    enc_rule = {}
    for r in recs:  # the rule of the fix run, else of the thesis run (they agree until a rule acts)
        if r["error"] is None and (r["config"] == "fix" or r["index"] not in enc_rule):
            enc_rule[r["index"]] = r["first_rule"]
    out = {}
    for rule in RULE_ORDER:
        idx = {i for i, v in enc_rule.items() if v == rule}
        if not idx:
            continue
        d = {"n": len(idx)}
        for cfg, _ in CONFIGS:
            rs = [r for r in recs if r["config"] == cfg and r["index"] in idx and r["error"] is None]
            o = [r["outcome"] for r in rs]
            d[cfg] = {
                "collisions": sum(bool(x["collisions"]) for x in o),
                "trapped": sum(bool(x["trapped"]) for x in o),
                "not_reached": sum(not x["reached"] for x in o),
                "median_d": float(np.median([min(x["min_distance"]) for x in o])) if o else math.nan,
            }
        out[rule] = d
    return out


def paired_traps(recs: list[dict]) -> dict:
    t = {(r["index"], r["config"]): bool(r["outcome"]["trapped"]) for r in recs if r["error"] is None}
    idx = sorted({i for i, _ in t})
    both = [i for i in idx if t.get((i, "fix")) and t.get((i, "thesis"))]
    th = [i for i in idx if t.get((i, "thesis")) and not t.get((i, "fix"))]
    fx = [i for i in idx if t.get((i, "fix")) and not t.get((i, "thesis"))]
    return {"both": len(both), "thesis_only": len(th), "fix_only": len(fx),
            "neither": len(idx) - len(both) - len(th) - len(fx),
            "both_runs": both, "thesis_only_runs": th, "fix_only_runs": fx}  # fmt: skip


def _progress(done: int, total: int, r: dict) -> str:
    p = r["encounter"]
    head = f"[{done:{len(str(total))}d}/{total}] #{r['index']:<4d}{r['config']:<7s}"
    if r["error"]:
        return f"{head} ERROR {r['error']}  (seed {p['seed']}, index {r['index']})"
    o = r["outcome"]
    flags = "".join((" COLLISION" if o["collisions"] else "", " TRAPPED" if o["trapped"] else ""))
    state = f"reached {o['time']:5.0f} s" if o["reached"] else f"NOT reached ({o['time']:.0f} s)"
    return (f"{head} {r['first_rule']:<5s}{state:<20s} min d {min(o['min_distance']):5.2f} m  "
            f"DP {o['dp_time']:5.1f} s  replans {o['replans']:3d}  wall {r['wall']:5.1f} s{flags}")


# ------------------------------------------------------------------------------------------------


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=DEFAULT_N, help=f"encounters (default {DEFAULT_N}; x 2 runs)")
    ap.add_argument("--seed", type=int, default=0, help="root seed of the whole table (default 0)")
    ap.add_argument("--vessel", choices=("kinematic", "mujoco"), default="kinematic")
    ap.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")
    ap.add_argument("--timeout", type=float, default=None,
                    help="wall seconds per run before it counts as a hang (default 240 kinematic, 3600 mujoco)")
    ap.add_argument("--index", type=int, default=None, help="run only this encounter (both configurations), verbosely")
    ap.add_argument("--json", default=None, help="write the summary and every run to this file")
    ap.add_argument("--dump", default=None, help="write scenario files (TOML) of failing encounters to this directory")
    args = ap.parse_args()
    if args.n < 1 or args.jobs < 1:
        ap.error("--n and --jobs must be >= 1")
    timeout = DEFAULT_TIMEOUT[args.vessel] if args.timeout is None else args.timeout
    os.environ.setdefault("OMP_NUM_THREADS", "1")  # one core per worker

    tp = _template_numbers()
    safe = 2 * L
    if args.index is not None:
        from cse1.systems.runner import run

        sc = scenario_for(args.seed, args.index)
        print(sc.description)
        for cfg, esc in CONFIGS:
            log = run(sc, vessel=args.vessel, seed=sc.seed, planner=planner_params(sc, esc), progress=True)
            print(f"[{cfg}] {log.summary()}\n  first rule {_first_rule(log.rules)}")
        return

    encs = [draw_encounter(args.seed, i, tp) for i in range(args.n)]
    revision = _revision()
    route_dev = check_route(args.vessel)
    tasks = [(p, cfg, esc, args.vessel, timeout) for p in encs for cfg, esc in CONFIGS]
    print(f"python {platform.python_version()}, numpy {np.__version__}, {platform.machine()}, "
          f"{os.cpu_count()} CPUs; {args.n} encounters x 2 configurations on the {args.vessel} vessel, "
          f"--seed {args.seed}, {args.jobs} jobs; code {revision}")
    print(f"OS route without a TS on the {args.vessel} vessel: {route_dev:.2f} m at most from the frozen "
          f"ROUTE {ROUTE}" + ("" if route_dev < 1.5 else "  (!) the planner's route has changed: the "
                              "nominal CPAs no longer hold"))
    t0 = time.perf_counter()
    recs: list[dict] = []
    if args.jobs == 1:
        results = map(simulate, tasks)
        pool = None
    else:
        pool = mp.get_context("spawn").Pool(args.jobs, initializer=_worker_init)
        results = pool.imap_unordered(simulate, tasks, chunksize=1)
    try:
        for r in results:
            recs.append(r)
            print(_progress(len(recs), len(tasks), r), file=sys.stderr, flush=True)
    finally:
        if pool is not None:
            pool.terminate()
            pool.join()
    elapsed = time.perf_counter() - t0
    recs.sort(key=lambda r: (r["index"], r["config"] != "fix"))

    summ = {cfg: summarise([r for r in recs if r["config"] == cfg], safe) for cfg, _ in CONFIGS}
    rules = by_first_rule(recs)
    paired = paired_traps(recs)
    print_report(summ, rules, paired, args.n, safe)
    sim_total = sum(s["sim_time"] for s in summ.values())
    print(f"\nbenchmark wall time {elapsed:.1f} s for {sim_total / 60:.1f} simulated minutes "
          f"({60 * elapsed / sim_total:.2f} s per simulated minute with {args.jobs} jobs)" if sim_total else "")

    bad = [r for r in recs if r["error"] or (r["outcome"]["collisions"] if "outcome" in r else False)]
    for cfg, _ in CONFIGS:
        s = summ[cfg]
        for what in ("collision_runs", "trapped_runs", "not_reached_runs"):
            if s[what]:
                print(f"  {cfg}: {what.replace('_', ' ')}: encounters {s[what]}")
    if bad:
        print("\nfailures (reproduce: scenario_for(seed, index), run(sc, vessel=..., seed=sc.seed, "
              "planner=planner_params(sc, escape)); or --seed S --index I):")
        for r in bad:
            p = r["encounter"]
            what = r["error"] or f"collision, min distance {min(r['outcome']['min_distance']):.2f} m"
            print(f"  --seed {p['seed']} --index {r['index']} [{r['config']}, escape={r['escape']}], "
                  f"TS seed {p['world_seed']}: {what}")
            if r.get("traceback"):
                print("    " + r["traceback"].strip().replace("\n", "\n    "))
    if args.dump:
        from cse1.systems.scenarios import dump

        os.makedirs(args.dump, exist_ok=True)
        flagged = sorted({r["index"] for r in recs if r["error"] or r["outcome"]["collisions"]
                          or r["outcome"]["trapped"] or not r["outcome"]["reached"]})
        for i in flagged:
            dump(scenario_for(args.seed, i, encs[i]), os.path.join(args.dump, f"mc_s{args.seed}_i{i}.toml"))
        print(f"\n{len(flagged)} scenario files of flagged encounters in {args.dump}/")
    if args.json:
        meta = {"n": args.n, "seed": args.seed, "vessel": args.vessel, "jobs": args.jobs, "timeout": timeout,
                "elapsed": elapsed, "python": platform.python_version(), "numpy": np.__version__,
                "machine": platform.machine(), "cpus": os.cpu_count(), "argv": sys.argv,
                "route_deviation": route_dev, "revision": revision}
        dist = {"template": TEMPLATE, "psi_rel": PSI_REL, "fraction": FRACTION, "speed_factor": SPEED_FACTOR,
                "miss": MISS, "walk_share": WALK_SHARE, "walk_step": WALK_STEP, "min_start_range_L": MIN_START_RANGE}
        with open(args.json, "w") as f:
            json.dump({"meta": meta, "distribution": dist, "summary": summ, "by_first_rule": rules,
                       "paired_traps": paired, "runs": recs}, f, indent=1, default=str)


if __name__ == "__main__":
    main()
