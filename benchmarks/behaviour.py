"""Behaviour fingerprint: what a refactor must leave bit for bit the same (issue 14's check).

Run:  .venv/bin/python benchmarks/behaviour.py --out before.txt   (then, after the change)
      .venv/bin/python benchmarks/behaviour.py --compare before.txt

Prints, one line each (wall-clock figures left out, so two runs of the same code are equal):
the thesis' GNC transit ``gnc_crossing`` (its deviation KPIs and a hash of the trajectory),
the six thesis encounters on the kinematic and the MuJoCo vessel (outcome and trajectory hash),
the simulator against the scipy reference over 60 s, and hybrid A* on the evaluation map
(four strategies, two collision checks) and on 30 seeded random maps. About a minute.
"""

from __future__ import annotations

import argparse
import hashlib
import sys
from pathlib import Path

import numpy as np

import cse1
from cse1.guidance.binn import BINN
from cse1.guidance.hybrid_astar import plan
from cse1.physics import reference
from cse1.systems.gnc import compare_generators
from cse1.systems.runner import run
from cse1.systems.scenarios import evaluation_map

ENCOUNTERS = ("head_on", "give_way", "stand_on", "overtaking_port", "overtaking_starboard", "crossing_and_head_on")


def _h(*arrays) -> str:
    return hashlib.sha1(b"".join(np.ascontiguousarray(a, dtype=float).tobytes() for a in arrays)).hexdigest()[:16]


def fingerprint():
    """Yield the lines of the fingerprint."""
    k = compare_generators("gnc_crossing", ("optimal",))["optimal"]
    kp = k.kpis()
    yield f"gnc_crossing reached={kp['reached']} mean={kp['mean_deviation']!r} max={kp['max_deviation']!r} {_h(k.eta)}"
    for name in ENCOUNTERS:
        for vessel in ("kinematic", "mujoco"):
            log = run(name, vessel=vessel)
            o = log.outcome
            yield f"{name} {vessel} reached={o.reached} t={o.time!r} replans={o.replans} {_h(log.eta)}"
    with cse1.Simulator() as sim:
        sim.reset(nu=(0.1, 0.0, 0.0))
        res = sim.run(lambda t, e, n: (0.5, 0.2, 0.1), T=60.0)
    ref = reference.simulate(60.0, nu0=(0.1, 0.0, 0.0), tau=(0.5, 0.2, 0.1))
    yield f"simulator vs reference over 60 s: {float(np.max(np.abs(res.eta - ref.eta))):.3e} m {_h(res.eta)}"
    occ, cell, start, goal = evaluation_map()
    z = BINN(occ.shape, cell=cell).steady_state(occ, (int(goal[0] // cell[0]), int(goal[1] // cell[1])))
    cases = [(occ, cell, start, goal, p, hh, kw) for p in ("straight", "kinematic") for hh in ("euclidean", "neural")
             for kw in ({}, {"collision": "thesis"})]
    rng = np.random.default_rng(1)
    for _ in range(30):
        o = rng.random((20, 20)) < 0.2
        o[:2, :2] = o[18:, 18:] = False
        for p in ("straight", "kinematic"):
            cases.append((o, (2.0, 2.0), (1.0, 1.0, float(rng.uniform(-3, 3))), (39.0, 39.0), p, "euclidean", {}))
    for o, c, s, g, p, hh, kw in cases:
        r = plan(o, c, s, g, p, hh, activity=z if hh == "neural" else None, **kw)
        yield (f"plan {p}/{hh}{'/thesis' if kw else ''} {r.reason} expanded={r.expanded} cost={r.cost!r} "
               f"{_h(r.waypoints, r.search_tree)}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, help="write the fingerprint here")
    ap.add_argument("--compare", type=Path, help="compare with a fingerprint written before")
    args = ap.parse_args(argv)
    lines = []
    for line in fingerprint():
        print(line, flush=True)
        lines.append(line)
    if args.out:
        args.out.write_text("\n".join(lines) + "\n", encoding="utf-8")
    if args.compare:
        old = args.compare.read_text(encoding="utf-8").splitlines()
        diff = [(a, b) for a, b in zip(old, lines) if a != b] + ([("(length)", "")] if len(old) != len(lines) else [])
        print(f"{len(lines) - len(diff)} of {len(lines)} lines identical")
        for a, b in diff:
            print(f"  before: {a}\n  after:  {b}")
        return 1 if diff else 0
    return 0


if __name__ == "__main__":
    sys.exit(main())
