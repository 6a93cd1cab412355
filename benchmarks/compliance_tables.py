"""The evaluator's verdicts on the thesis encounters and the Imazu suite, as Markdown tables.

Run:  .venv/bin/python benchmarks/compliance_tables.py [--write] [--workers W]

Every scenario of the ``thesis`` suite on the kinematic vessel, on MuJoCo with LOS and through the
full GNC loop, and every Imazu case on the kinematic vessel and on MuJoCo, judged by
``cse1.systems.compliance.evaluate_run``: one row per encounter (TS, type at the onset, closest approach,
pass / FAIL / - per rule, excused verdicts marked), plus whether the target was reached. Prints
the tables; ``--write`` also puts them into ``docs/compliance.md`` after the ``<!-- TABLES -->``
marker (replacing what follows it).
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout without installing

from cse1.systems.compliance import RULES  # noqa: E402

DOC = Path(__file__).resolve().parents[1] / "docs" / "compliance.md"
MARK = "<!-- TABLES -->"


def _judge(task: tuple[str, str]) -> tuple[str, str, dict]:
    name, vessel = task
    from cse1.systems.compliance import evaluate_run
    from cse1.systems.gnc import run_gnc
    from cse1.systems.runner import run

    t0 = time.perf_counter()
    log = run_gnc(name).run if vessel == "gnc" else run(name, vessel=vessel)
    ev = evaluate_run(log)
    rows = []
    for e in ev.encounters:
        cells = {}
        for r in RULES:
            v = ev.safety[e.ship] if r == "safety" else e.verdicts.get(r)
            cells[r] = "-" if v is None else ("FAIL" if not v.passed else ("excused" if v.excused else "pass"))
        rows.append({"ts": e.ship, "type": e.type, "t": e.t_start, "cpa": e.min_distance, "cells": cells})
    return name, vessel, {"reached": log.outcome.reached, "time": log.outcome.time, "rows": rows,
                          "compliant": ev.compliant, "wall": time.perf_counter() - t0}


def _table(results: list[tuple[str, str, dict]], vessels: tuple[str, ...]) -> str:
    head = "| scenario | vessel | reached [s] | TS | type | onset [s] | closest [m] | " + " | ".join(
        "safety" if r == "safety" else f"R{r}" for r in RULES) + " |"
    lines = [head, "|" + "---|" * (7 + len(RULES))]
    for name, vessel, res in sorted(results, key=lambda x: (x[0], vessels.index(x[1]))):
        reached = f"{res['time']:.0f}" if res["reached"] else f"NOT ({res['time']:.0f})"
        if not res["rows"]:
            lines.append(f"| {name} | {vessel} | {reached} | - | no risk | - | - | " + " | ".join("-" for _ in RULES) + " |")
        for r in res["rows"]:
            lines.append(f"| {name} | {vessel} | {reached} | {r['ts']} | {r['type']} | {r['t']:.0f} | {r['cpa']:.2f} | "
                         + " | ".join(r["cells"][k] for k in RULES) + " |")
    return "\n".join(lines)


def _summary(results) -> str:
    n = len(results)
    ok = sum(r["compliant"] and r["reached"] for _, _, r in results)
    return f"{ok} of {n} runs reached the target with every rule passed."


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write", action="store_true", help=f"write the tables into {DOC}")
    ap.add_argument("--workers", type=int, default=None, help="processes (default: all cores)")
    args = ap.parse_args(argv)
    from cse1.systems.suites import SUITES

    thesis_v, imazu_v = ("kinematic", "mujoco", "gnc"), ("kinematic", "mujoco")
    tasks = [(n, v) for n in SUITES["thesis"] for v in thesis_v] + [(n, v) for n in SUITES["imazu"] for v in imazu_v]
    t0 = time.perf_counter()
    with mp.get_context("spawn").Pool(args.workers) as pool:
        results = pool.map(_judge, tasks, chunksize=1)
    wall = time.perf_counter() - t0
    thesis = [r for r in results if r[0] in SUITES["thesis"]]
    imazu = [r for r in results if r[0] in SUITES["imazu"]]
    text = (f"### The thesis encounters (suite `thesis`)\n\n{_summary(thesis)}\n\n{_table(thesis, thesis_v)}\n\n"
            f"### The Imazu suite (`docs/suites.md`)\n\n{_summary(imazu)}\n\n{_table(imazu, imazu_v)}\n\n"
            f"(`python benchmarks/compliance_tables.py --write`; {len(tasks)} runs in {wall:.0f} s on "
            f"{args.workers or mp.cpu_count()} processes. *excused*: failed, but every action honouring the "
            f"rule would have run into another TS, Rule 2(b).)\n")
    print(text)
    if args.write:
        doc = DOC.read_text(encoding="utf-8")
        if MARK not in doc:
            print(f"{DOC} has no {MARK} marker", file=sys.stderr)
            return 2
        DOC.write_text(doc.split(MARK)[0] + MARK + "\n\n" + text, encoding="utf-8")
        print(f"wrote {DOC}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
