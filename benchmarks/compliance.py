"""COLREGs compliance at scale: Monte Carlo sweeps of random encounters and the Imazu suite.

Run:  .venv/bin/python benchmarks/compliance.py [--scale F] [--n1 N] [--n2 N] [--n3 N] [--subset N]
                                                [--only a,b,c,d,e] [--seed S] [--workers W]
                                                [--dask ADDRESS] [--T-max S] [--timeout S] [--out DIR]

The sweeps (``cse1.systems.sweep``; the encounter distribution and the report are in ``docs/sweeps.md``):

a. ``one_ts``: N1 = 1000 random one-TS encounters, kinematic vessel;
b. ``two_ts`` and ``three_ts``: N2 = 200 random multi-TS encounters, half with two TS and
   half with three, kinematic;
c. ``imazu``: the 22 Imazu cases (``cse1.systems.suites``), kinematic;
d. ``gnc``: N3 = 100 random one-TS encounters through the full GNC loop on MuJoCo
   (observer, Bézier paths, backstepping, allocation);
e. ``subset_pool`` / ``subset_dask``: the first ``--subset`` (20) one-TS encounters on the local
   pool with 2 workers and on a 2-worker ``distributed.LocalCluster``: the wall-time comparison
   (the two must give identical records).

Each sweep writes its report under ``--out`` (default ``out/bench_compliance/<sweep>/``) and is
resumable: an interrupted benchmark re-run with the same options only runs what is missing
(except e, which always starts afresh, since it measures wall time). Per sweep it prints the
runs, collisions, traps, not reached, the compliance per rule with 95 % Wilson intervals, the
wall time and the encounters per minute; at the end one line per sweep, also written to
``summary.json``.

Full size this takes about 45 min on 2 cores (the GNC sweep 18 min of it); ``--scale 0.01`` or
small ``--n1/--n2/--n3/--subset`` and ``--T-max`` give a smoke test in a minute or two.
"""

from __future__ import annotations

import argparse
import json
import logging
import math
import os
import shutil
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout without installing

from cse1.errors import Cse1Error
from cse1.systems.sweep import SweepSpec, report, sweep

SWEEPS = "abcde"


def _args(argv=None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scale", type=float, default=1.0, help="multiply N1, N2, N3 and the subset (default 1)")
    ap.add_argument("--n1", type=int, default=1000, help="random one-TS encounters, kinematic (a)")
    ap.add_argument("--n2", type=int, default=200, help="random 2-3-TS encounters, kinematic (b)")
    ap.add_argument("--n3", type=int, default=100, help="random encounters through the full GNC loop (d)")
    ap.add_argument("--subset", type=int, default=20, help="encounters of the pool / Dask comparison (e)")
    ap.add_argument("--only", default=SWEEPS, help="which sweeps, e.g. 'a,c' (default all: a,b,c,d,e)")
    ap.add_argument("--seed", type=int, default=0, help="root seed of the random encounters")
    ap.add_argument("--workers", type=int, default=None, help="local pool size (default: all cores)")
    ap.add_argument("--dask", default=None, metavar="ADDRESS", help="run a-d on this Dask scheduler")
    ap.add_argument("--T-max", dest="T_max", type=float, default=None,
                    help="simulated seconds per run (for smoke tests)")
    ap.add_argument("--timeout", type=float, default=None, help="wall seconds per run (default 300 / 1800 s)")
    ap.add_argument("--out", default="out/bench_compliance", help="output directory")
    ap.add_argument("--no-progress", action="store_true", help="no progress bars")
    args = ap.parse_args(argv)
    args.only = set(args.only.replace(",", "").strip()) or set(SWEEPS)
    if not args.only <= set(SWEEPS):
        ap.error(f"--only takes letters out of {','.join(SWEEPS)}, got {''.join(sorted(args.only))!r}")
    if not args.scale > 0:
        ap.error(f"--scale must be > 0, got {args.scale:g}")
    return args


def _n(n: int, scale: float) -> int:
    return max(1, round(n * scale)) if n > 0 else 0


def _specs(args) -> list[tuple[str, SweepSpec]]:
    """(letter, spec) of the sweeps a-d to run."""
    common = {"seed": args.seed, "T_max": args.T_max, "wall_timeout": args.timeout}
    n1, n2, n3 = (_n(n, args.scale) for n in (args.n1, args.n2, args.n3))
    out = []
    if "a" in args.only and n1:
        out.append(("a", SweepSpec(name="one_ts", n=n1, ships=1, **common)))
    if "b" in args.only and n2:
        out += [("b", SweepSpec(name="two_ts", n=max(1, n2 // 2), ships=2, **common))]
        if n2 - n2 // 2:
            out += [("b", SweepSpec(name="three_ts", n=n2 - n2 // 2, ships=3, **common))]
    if "c" in args.only:
        out.append(("c", SweepSpec(name="imazu", source="suite", suite="imazu", T_max=args.T_max,
                                   wall_timeout=args.timeout)))
    if "d" in args.only and n3:
        out.append(("d", SweepSpec(name="gnc", n=n3, ships=1, vessel="gnc", **common)))
    return out


def _run(letter: str, spec: SweepSpec, out: Path, args, name: str | None = None, **kw) -> dict:
    """Run one sweep into ``out/<name>`` (default: the spec's name) and print its summary."""
    name = name or spec.name
    print(f"\n== ({letter}) {name}: {spec.n or 'all'} {spec.source} encounters on {spec.vessel} ==", flush=True)
    t0 = time.perf_counter()
    res = sweep(spec, out / name, progress=not args.no_progress, **kw)
    wall = time.perf_counter() - t0
    print(res.report.summary())
    print(f"  ({res.ran} run now in {wall:.1f} s, {res.skipped} resumed; report {out / name / 'report.md'})")
    return _line(name, res.report)


def _line(name: str, rep) -> dict:
    """The summary line of a sweep (wall time over all its sessions, if it was resumed)."""
    o = rep.outcomes
    return {"sweep": name, "runs": rep.runs, "ok": rep.status.get("ok", 0),
            "collisions": o["collisions"].k, "traps": o["traps"].k, "not_reached": o["not_reached"].k,
            "compliance": {r: [p.k, p.n] for r, p in rep.rules.items()}, "wall_time": rep.wall["elapsed"],
            "encounters_per_minute": rep.wall["runs_per_minute"]}  # fmt: skip


def _comparison(args, out: Path) -> list[dict]:
    """(e): the same subset on the local pool (2 workers) and on a 2-worker LocalCluster."""
    import distributed

    n = _n(args.subset, args.scale)
    spec = SweepSpec(name="subset", n=n, ships=1, seed=args.seed, T_max=args.T_max, wall_timeout=args.timeout)
    for d in ("subset_pool", "subset_dask"):
        shutil.rmtree(out / d, ignore_errors=True)
    lines = [_run("e", spec, out, args, name="subset_pool", workers=2)]
    with distributed.LocalCluster(n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None,
                                  silence_logs=logging.ERROR) as cluster, distributed.Client(cluster) as client:
        lines.append(_run("e", spec, out, args, name="subset_dask", dask=client))
    recs = [_records(out / d) for d in ("subset_pool", "subset_dask")]
    same = recs[0] == recs[1]
    print(f"\n(e) local pool {lines[0]['wall_time']:.1f} s vs LocalCluster {lines[1]['wall_time']:.1f} s for {n} "
          f"encounters; identical records: {'yes' if same else 'NO'}")
    return lines


def _records(path: Path) -> dict:
    rows = [json.loads(x) for x in (path / "records.jsonl").read_text().splitlines()]
    return {r["key"]: {k: v for k, v in r.items() if k != "wall_time"} for r in rows}


def _combined_b(lines: list[dict], out: Path) -> None:
    """(b) as one population: the two- and three-TS sweeps' records in one report."""
    recs = [json.loads(x) for d in ("two_ts", "three_ts") if (out / d / "records.jsonl").exists()
            for x in (out / d / "records.jsonl").read_text().splitlines()]
    if recs and {"two_ts", "three_ts"} <= {ln["sweep"] for ln in lines}:
        elapsed = sum(ln["wall_time"] for ln in lines if ln["sweep"] in ("two_ts", "three_ts"))
        print("\n== (b) two_ts + three_ts together ==")
        print(report(recs, name="multi_ts", elapsed=elapsed).summary())


def _table(lines: list[dict]) -> str:
    """One row per sweep: counts, compliance per rule [%], wall time, encounters per minute."""
    rules = ["safe" if r == "safety" else "R" + r for r in lines[0]["compliance"]]
    cols = ["runs", "ok", "coll", "traps", "!reach", *rules, "wall [s]", "enc/min"]
    rows = [f"{'sweep':<12s} " + " ".join(f"{c:>8s}" for c in cols)]
    for ln in lines:
        # one decimal, rounded down: 225/226 is 99.5 %, not "100%"
        comp = [f"{math.floor(1000 * k / n) / 10:.1f}%" if n else "-" for k, n in ln["compliance"].values()]
        cells = [ln["runs"], ln["ok"], ln["collisions"], ln["traps"], ln["not_reached"], *comp,
                 f"{ln['wall_time']:.1f}", f"{ln['encounters_per_minute']:.2f}"]
        rows.append(f"{ln['sweep']:<12s} " + " ".join(f"{c!s:>8s}" for c in cells))
    return "\n".join(rows)


def main(argv=None) -> int:
    args = _args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    print(f"benchmarks/compliance.py: sweeps {','.join(sorted(args.only))}, seed {args.seed}, "
          f"{args.workers or os.cpu_count()} local workers" + (f", Dask {args.dask}" if args.dask else ""))
    kw = {"dask": args.dask} if args.dask else {"workers": args.workers}
    lines = []
    try:
        for letter, spec in _specs(args):
            lines.append(_run(letter, spec, out, args, **kw))
        _combined_b(lines, out)
        if "e" in args.only:
            lines += _comparison(args, out)
    except Cse1Error as e:
        print(f"benchmarks/compliance.py: error: {e}", file=sys.stderr)
        return 2
    if lines:
        print("\ncompliance = passed / applicable runs per rule\n" + _table(lines))
        (out / "summary.json").write_text(json.dumps(lines, indent=2) + "\n")
        print(f"wrote {out / 'summary.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
