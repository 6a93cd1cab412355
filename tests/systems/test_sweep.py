"""Monte Carlo sweeps (cse1.systems.sweep): the encounter distribution, specs, the local pool and Dask,
resuming, faults, the report, replaying a failure, and ``cse1 sweep``.

Simulated runs are kinematic and few (each takes a couple of seconds); the whole file runs in
well under two minutes on two cores.
"""

from __future__ import annotations

import json
import logging
import math

import numpy as np
import pytest

from cse1 import cli
from cse1.errors import ParameterError, ScenarioError
from cse1.physics.vessel import LENGTH
from cse1.systems.compliance import TYPES, evaluate_run
from cse1.systems.runner import run
from cse1.systems.scenarios import load
from cse1.systems.sweep import (
    FAULT_ENV,
    ROUTE_COURSE,
    ROUTE_LENGTH,
    START,
    TYPE_DRAWS,
    SweepSpec,
    draw_encounter,
    encounter_scenario,
    load_spec,
    make_tasks,
    report,
    run_task,
    sweep,
    wilson_interval,
)

pytestmark = pytest.mark.xdist_group("test_sweep")  # the module fixtures' sweeps run once

SAFE = 2 * LENGTH
#: four one-TS encounters cut at 150 s (about a second each on the kinematic vessel): none reaches the
#: target (276 s away), so every run fails whatever the planner does, and r00000 meets its TS at 110 s
SMALL = SweepSpec(name="small", n=4, seed=0, ships=1, T_max=150.0)


def _strip(records):
    """Records by key without the wall-clock fields."""
    return {r["key"]: {k: v for k, v in r.items() if k != "wall_time"} for r in records}


# ------------------------------------------------------------------------------------------------
# the distribution (draws only)
# ------------------------------------------------------------------------------------------------


def test_draws_are_deterministic_and_independent_of_n():
    a = SweepSpec(n=3, seed=7, ships="1-3")
    b = a.replace(n=500)
    for i in range(3):
        assert draw_encounter(a, i) == draw_encounter(b, i) == draw_encounter(a, i)
    assert draw_encounter(a, 0) != draw_encounter(a.replace(seed=8), 0)
    assert draw_encounter(a, 0) != draw_encounter(a, 1)
    sc = encounter_scenario(a, 2)
    assert sc == encounter_scenario(b, 2) and sc.seed == draw_encounter(a, 2).world_seed


def _brute_cpa(s) -> float:
    """The CPA with the OS on the straight route at U, sampled finely (an independent check)."""
    t = np.linspace(0.0, ROUTE_LENGTH / 0.2, 200_001)
    os_ = np.array(START[:2]) + 0.2 * t[:, None] * np.array([math.cos(ROUTE_COURSE), math.sin(ROUTE_COURSE)])
    ts = np.array([s.x, s.y]) + s.speed * t[:, None] * np.array([math.cos(s.psi), math.sin(s.psi)])
    return float(np.min(np.linalg.norm(ts - os_, axis=1)))


def test_every_draw_is_a_real_risk_and_every_type_is_drawn():
    spec = SweepSpec(n=200, seed=3, ships="1-3")
    draws = [draw_encounter(spec, i) for i in range(200)]
    ships = [s for d in draws for s in d.ships]
    assert {len(d.ships) for d in draws} == {1, 2, 3}
    assert {s.type for s in ships} == set(TYPES)
    assert all(s.motion == "straight" for s in ships)
    for s in ships:
        assert s.cpa < SAFE and s.cpa == pytest.approx(abs(s.b), abs=1e-9)
        assert s.tcpa == pytest.approx(s.t_meet, abs=1e-6)
        (lo, hi), (klo, khi) = TYPE_DRAWS[s.type]
        rel = math.degrees(s.psi_rel) % 360.0
        assert (lo % 360 <= rel <= hi % 360) if lo >= 0 else (rel >= lo + 360 or rel <= hi)
        assert klo <= s.k <= khi and 0.35 <= s.f <= 0.75 and abs(s.b) <= 0.9 * SAFE
        assert math.hypot(s.x - START[0], s.y - START[1]) >= 8.0
    for s in ships[:20]:
        assert _brute_cpa(s) == pytest.approx(s.cpa, abs=2e-3)
    for d in draws:
        for i, a in enumerate(d.ships):
            assert all(math.hypot(a.x - b.x, a.y - b.y) >= 3.0 for b in d.ships[i + 1:])


def test_types_subset_and_random_walk_share():
    spec = SweepSpec(n=50, seed=1, types=("head-on", "overtaken"), walk_share=1.0)
    ships = [s for i in range(50) for s in draw_encounter(spec, i).ships]
    assert {s.type for s in ships} == {"head-on", "overtaken"}
    assert all(s.motion == "random_walk" for s in ships)
    sc = encounter_scenario(spec, 0)
    assert sc.ships[0].motion == "random_walk" and sc.start == START and sc.goal == (40.5, 1.5)


# ------------------------------------------------------------------------------------------------
# specs
# ------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("changes, path", [
    ({"ships": 4}, 'sweep.ships = 4: must be 1, 2, 3 or "1-3"'),
    ({"vessel": "boat"}, 'sweep.vessel = "boat"'),
    ({"n": 0}, "sweep.n = 0"),
    ({"types": ["head-on", "crossing"]}, 'sweep.types[1] = "crossing"'),
    ({"types": []}, "sweep.types = []"),
    ({"walk_share": 1.5}, "sweep.walk_share = 1.5"),
    ({"wall_timeout": -1}, "sweep.wall_timeout = -1"),
    ({"source": "suite", "suite": "imazu", "ships": 2}, 'sweep.ships = 2: only goes with source = "random"'),
    ({"suite": "imazu"}, 'sweep.suite = "imazu": only goes with source = "suite"'),
    ({"sheeps": 2}, "unknown key sweep.sheeps = 2; did you mean sweep.ships?"),
])  # fmt: skip
def test_spec_errors_name_the_key_and_value(changes, path, tmp_path):
    table = {**({} if "source" in changes else {"n": 10}), **changes}
    f = tmp_path / "bad.json"
    f.write_text(json.dumps({"sweep": table}))
    with pytest.raises(ScenarioError) as e:
        load_spec(f)
    assert path in str(e.value) and str(f) in str(e.value)


def test_spec_file_round_trip_and_python_errors(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text('[sweep]\nname = "x"\nn = 12\nseed = 5\nships = "1-3"\nvessel = "mujoco"\nT_max = 300\n')
    spec = load_spec(f)
    assert spec == SweepSpec(name="x", n=12, seed=5, ships="1-3", vessel="mujoco", T_max=300.0)
    assert spec.run_timeout == 1800.0 and SweepSpec(n=1).run_timeout == 300.0
    assert SweepSpec.from_dict({"sweep": spec.as_dict()}) == spec
    f.write_text("[sweep]\nships = 2\n")
    with pytest.raises(ScenarioError, match="sweep.n = null"):
        load_spec(f)
    with pytest.raises(ScenarioError, match="SweepSpec.ships = 4"):
        SweepSpec(n=1, ships=4)
    with pytest.raises(ScenarioError, match="no field 'nn'"):
        SweepSpec(n=1).replace(nn=2)
    with pytest.raises(ScenarioError, match="no such sweep spec file"):
        load_spec(tmp_path / "missing.toml")


def test_wilson_interval_against_hand_computed_values():
    # z = 1.96, z^2 = 3.8416. 0/10: hi = (z^2/10) / (1 + z^2/10) = 0.38416 / 1.38416 = 0.27754
    assert wilson_interval(0, 10) == pytest.approx((0.0, 0.27754), abs=1e-5)
    # 5/10: 0.5 -+ 1.96 sqrt(0.025 + 0.009604) / 1.38416 = 0.5 -+ 0.26341
    assert wilson_interval(5, 10) == pytest.approx((0.23659, 0.76341), abs=1e-5)
    # 10/10: lo = 1 / 1.38416 = 0.72246 (symmetric to 0/10)
    assert wilson_interval(10, 10) == pytest.approx((0.72246, 1.0), abs=1e-5)
    # 1/100: (0.01 + 0.019208) / 1.038416 -+ 1.96 sqrt(0.000099 + 0.00009604) / 1.038416
    #        = 0.028127 -+ 0.026360
    assert wilson_interval(1, 100) == pytest.approx((0.00177, 0.05449), abs=1e-5)
    assert wilson_interval(0, 0) == (0.0, 1.0)
    with pytest.raises(ParameterError, match="k = 3 must not exceed n = 2"):
        wilson_interval(3, 2)
    with pytest.raises(ParameterError, match="z must be a positive number"):
        wilson_interval(1, 2, z=0)


# ------------------------------------------------------------------------------------------------
# sweeps
# ------------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    """The SMALL sweep on the local pool with 2 workers."""
    out = tmp_path_factory.mktemp("small")
    return sweep(SMALL, out, workers=2, progress=False)


def test_local_sweep_writes_records_and_report(small):
    out = small.out
    assert small.ran == 4 and small.skipped == 0
    lines = (out / "records.jsonl").read_text().splitlines()
    assert sorted(json.loads(x)["key"] for x in lines) == ["r00000", "r00001", "r00002", "r00003"]
    for name in ("spec.json", "report.md", "report.json", "records.csv", "min_distance.png", "verdicts.png",
                 "failures.png", "sweep.log"):
        assert (out / name).is_file(), name
    assert len((out / "records.csv").read_text().splitlines()) == 5
    r = small.records[0]
    assert r["status"] == "ok" and r["vessel"] == "kinematic" and len(r["draws"]) == 1
    assert set(r["rules"]) == {"safety", "8", "13", "14", "15", "16", "17"}
    assert r["draws"][0]["t_meet"] < 150.0 and r["encounters"] and r["planner_rule"][0] != "none"
    rep = small.report
    assert rep.runs == 4 and rep.status == {"ok": 4} and rep.cpa["below_safe"].k == 4
    assert rep.rules["safety"].n == 4
    assert json.loads((out / "report.json").read_text())["runs"] == 4
    assert "## Compliance per rule" in (out / "report.md").read_text()


def test_failing_run_is_dumped_and_replays_the_same_outcome(small):
    failing = [r for r in small.records if r["failed"]]
    assert len(failing) == 4 and all(not r["reached"] for r in failing)
    rec = failing[0]
    assert rec["key"] == "r00000" and rec["encounters"]
    assert rec["track"]["os"] and len(rec["track"]["ts"]) == len(rec["draws"])
    path = small.out / "failures" / f"{rec['key']}.toml"
    assert f"cse1 run {path} --vessel kinematic" in (small.out / "report.md").read_text()
    sc = load(str(path))
    assert sc.seed == rec["seed"]
    log = run(sc, vessel="kinematic")
    o = log.outcome
    assert (o.reached, list(o.collisions), o.time, list(o.min_distance)) == (
        rec["reached"], rec["collisions"], rec["time"], rec["min_distance"])
    failed = sorted((m, v.rule) for m, v in evaluate_run(log).failures())
    assert failed == sorted((f["ship"], f["rule"]) for f in rec["failures"])


def test_rerun_resumes_without_repeating_a_run(small, caplog):
    with (small.out / "records.jsonl").open("a") as f:
        f.write('{"key": "r0000')  # a record torn by an interrupted write is cut off
    with caplog.at_level(logging.INFO, logger="cse1.systems.sweep"):
        again = sweep(SMALL, small.out, workers=2, progress=False)
    assert again.ran == 0 and again.skipped == 4
    assert len((small.out / "records.jsonl").read_text().splitlines()) == 4
    assert "4 already done, 0 to run" in caplog.text
    sessions = [json.loads(x) for x in (small.out / "sweep.log").read_text().splitlines()]
    assert [(s["ran"], s["skipped"]) for s in sessions[-2:]] == [(4, 0), (0, 4)]
    assert _strip(again.records) == _strip(small.records)
    with pytest.raises(ScenarioError, match=r"sweep.n = 4 there, 5 now"):
        sweep(SMALL.replace(n=5), small.out, workers=1, progress=False)


def test_dask_local_cluster_gives_the_same_records(small, tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None,
                                  silence_logs=logging.ERROR) as cluster, distributed.Client(cluster) as client:
        res = sweep(SMALL, tmp_path, dask=client, progress=False)
    assert res.ran == 4
    assert _strip(res.records) == _strip(small.records)


def test_hang_fault_and_crash_are_recorded_and_the_sweep_carries_on(tmp_path, monkeypatch):
    monkeypatch.setenv(FAULT_ENV, "hang=1,raise=2,exit=3")
    spec = SweepSpec(name="faults", n=5, seed=0, T_max=20.0, wall_timeout=4.0)
    res = sweep(spec, tmp_path, workers=2, progress=False, kill_margin=1.0)
    status = {r["key"]: (r["status"], (r["error"] or {}).get("type")) for r in res.records}
    assert status == {"r00000": ("ok", None), "r00001": ("timeout", "HardTimeout"),
                      "r00002": ("error", "RuntimeError"), "r00003": ("crash", "WorkerDied"),
                      "r00004": ("ok", None)}
    assert res.report.status == {"ok": 2, "timeout": 1, "error": 1, "crash": 1}
    assert (tmp_path / "failures" / "r00002.toml").is_file()
    assert "injected fault" in (tmp_path / "report.md").read_text()


def test_run_task_never_raises_and_reports_a_suite_entry():
    task = make_tasks(SweepSpec(source="suite", scenarios=("head_on",), T_max=30.0))[0]
    rec = run_task(task)
    assert rec["status"] == "ok" and rec["scenario"] == "head_on" and rec["time"] == pytest.approx(30.0)
    assert not rec["reached"] and rec["failed"] and rec["draws"] is None and "track" in rec
    broken = type(task)(task.key, 0, task.spec, {**task.scenario, "speed": -1.0})
    rec = run_task(broken)
    assert rec["status"] == "error" and rec["error"]["type"] == "ScenarioError"
    assert "speed" in rec["error"]["message"]
    assert report([rec]).status == {"error": 1} and report([]).runs == 0


def test_cli_sweep_exits_0_and_2(tmp_path, capsys):
    out = tmp_path / "cli"
    assert cli.main(["sweep", "--random", "2", "--T-max", "20", "--workers", "1", "--out", str(out),
                     "--no-progress"]) == 0
    text = capsys.readouterr().out
    assert "2 runs" in text and "compliance per rule" in text and (out / "report.md").is_file()
    assert cli.main(["sweep", "--random", "2", "--ships", "4", "--out", str(tmp_path / "x")]) == 2
    assert 'sweep.ships = 4: must be 1, 2, 3 or "1-3"' in capsys.readouterr().err
    assert cli.main(["sweep", "--random", "2", "--suite", "imazu"]) == 2
    assert "exactly one of" in capsys.readouterr().err
    spec = tmp_path / "s.toml"
    spec.write_text("[sweep]\nn = 2\nvesel = 'gnc'\n")
    assert cli.main(["sweep", "--spec", str(spec)]) == 2
    assert "unknown key sweep.vesel" in capsys.readouterr().err
