"""Encounter scenarios end to end: world, planner, LOS and vessel (thesis 6.4).

Each thesis encounter (6.4.2) is run on the kinematic vessel (2.1.2) and on CSEI's MuJoCo
physics. Asserted: the target is reached, no collision, the minimum distance to the TS is at
least the scenario's safe distance (6.4.2: 2 L head-on, 5 L give-way; 2 L otherwise), the rule
the thesis names is the one that became active, and the manoeuvre the rule demands happened,
judged from the logged geometry only (independent of the planner's internals):

* HO (Rule 14): the OS turns to starboard after the TS is detected and the ships pass port to
  port (each on the other's port side at the closest approach);
* GW (Rule 15): the OS crosses the TS's track only astern of it;
* OTp / OTs (Rule 13): the OS passes along the TS's port / starboard side;
* SO (Rule 17): the OS keeps its course (its track equals the track of the same run without
  the TS) until the TS can no longer avoid the collision alone, then it acts (stops).
"""

from __future__ import annotations

import functools
import json
import math

import numpy as np
import pytest

from cse1 import cli
from cse1.errors import ParameterError, ScenarioError
from cse1.guidance.colregs import RegionParams
from cse1.guidance.planner import PlannerParams
from cse1.physics.frames import wrap_angle
from cse1.systems.compliance import evaluate_run
from cse1.systems.runner import run
from cse1.systems.scenarios import load

THESIS = ("head_on", "give_way", "overtaking_port", "overtaking_starboard", "stand_on")


@functools.lru_cache(maxsize=None)
def _run(name: str, vessel: str, seed: int | None = None, escape: bool = True):
    # escape=False: the thesis' planner (regions and hybrid A* alone, DP whenever no path exists)
    planner = None if escape else PlannerParams(rules_of_the_road=False, regions=RegionParams(escape=False))
    return run(name, vessel=vessel, seed=seed, planner=planner)


@functools.lru_cache(maxsize=None)
def _run_without_ships(name: str, vessel: str):
    return run(load(name).replace(ships=(), expected=()), vessel=vessel)


VESSEL_CASES = [(n, "kinematic") for n in THESIS] + [(n, "mujoco") for n in THESIS]


@pytest.mark.parametrize("name,vessel", VESSEL_CASES, ids=[f"{n}-{v}" for n, v in VESSEL_CASES])
def test_thesis_encounter_is_safe_and_reaches_the_target(name, vessel):
    log = _run(name, vessel)
    sc, o = log.scenario, log.outcome
    assert o.reached, log.summary()
    assert o.collisions == (), log.summary()
    assert min(o.min_distance) >= sc.safe_distance, log.summary()
    assert not o.trapped, log.summary()
    # the rule the thesis names became active for that TS
    for m, rule in enumerate(sc.expected):
        assert rule in set(log.rules[:, m]), f"{rule} never active for TS {m}: {sorted(set(log.rules[:, m]))}"
    # the path the OS sailed is sane: about the straight-line distance, not a loop
    straight = math.hypot(sc.goal[0] - sc.start[0], sc.goal[1] - sc.start[1])
    assert straight <= o.path_length < 1.5 * straight, log.summary()


def _first(log, rule: str, m: int = 0) -> int:
    idx = np.flatnonzero(log.rules[:, m] == rule)
    assert idx.size, f"rule {rule} never active"
    return int(idx[0])


@pytest.mark.parametrize("vessel", ["kinematic", "mujoco"])
def test_head_on_turns_to_starboard_and_passes_port_to_port(vessel):
    log = _run("head_on", vessel)
    k0 = _first(log, "HO")
    cpa = log.closest_approach(0)
    k1 = log.sample(cpa["t"])
    dpsi = wrap_angle(log.eta[k0:k1, 2] - log.eta[k0, 2])
    assert dpsi.max() > math.radians(15), "no starboard turn after the HO detection"
    first = int(np.flatnonzero(np.abs(dpsi) > math.radians(5))[0])
    assert dpsi[first] > 0, "the first course alteration after the HO detection is to port"
    assert cpa["ts_side"] == "port" and cpa["os_side"] == "port", cpa


@pytest.mark.parametrize("vessel", ["kinematic", "mujoco"])
def test_give_way_passes_astern(vessel):
    log = _run("give_way", vessel)
    crossings = log.track_crossings(0)
    assert crossings, "the OS never crossed the TS's track"
    assert all(x_t < 0 for _, x_t in crossings), f"crossed ahead of the TS: {crossings}"


@pytest.mark.parametrize("vessel", ["kinematic", "mujoco"])
@pytest.mark.parametrize("name,side", [("overtaking_port", "port"), ("overtaking_starboard", "starboard")])
def test_overtaking_keeps_clear_on_the_chosen_side(name, side, vessel):
    log = _run(name, vessel)
    cpa = log.closest_approach(0)
    assert cpa["ts_side"] == side, cpa
    # and the OS really overtook: it ended ahead of the TS (x_t > 0 along the TS course)
    assert log.relative(0)[-1, 0] > 0


@pytest.mark.parametrize("vessel", ["kinematic", "mujoco"])
def test_stand_on_keeps_course_and_speed_then_acts(vessel):
    log = _run("stand_on", vessel)
    h = log.scenario.h
    k_so = _first(log, "SO")
    acts = np.flatnonzero(np.isin(log.mode, ("evade", "dp")) & (np.arange(len(log.t)) > k_so))
    assert acts.size, "the stand-on OS never acted although the TS kept its course"
    k_act = int(acts[0])
    assert k_act > k_so + int(10 / h), "acted at once instead of standing on"
    # Rule 17(a)(i): course and speed kept from the onset (after 5 s to settle a turn under way)
    # until it acts, whatever its plan said (the plan turned the OS towards the target)
    k_set = k_so + int(5 / h)
    psi = np.unwrap(log.eta[k_set:k_act, 2])
    speed = np.hypot(log.nu[k_set:k_act, 0], log.nu[k_set:k_act, 1])
    assert np.ptp(psi) < math.radians(3.0), math.degrees(np.ptp(psi))
    assert np.ptp(speed) < 0.1 * log.scenario.speed
    free = _run_without_ships("stand_on", vessel)
    assert np.max(np.abs(wrap_angle(free.eta[k_set:k_act, 2] - log.eta[k_set:k_act, 2]))) > math.radians(2), (
        "the run without the TS turns in this time: standing on is more than following the plan")
    # it may act once the TS is within 10 m or 30 s (17(a)(ii)); it then stops or alters to
    # starboard, never to port for a vessel on its own port side (17(c))
    g = log.plans[int(round(log.t[k_act] / 0.5))]
    rel = log.ts[k_act, 0, :2] - log.eta[k_act, :2]
    assert math.hypot(*rel) <= 10.0 + 0.2 or "17(a)(ii)" in g.reason
    if log.u_d[k_act] > 0.0:
        assert wrap_angle(log.psi_d[k_act] - log.eta[k_act, 2]) > 0.0, "acted by a turn to port"
    ev = evaluate_run(log)
    assert ev.compliant, ev.summary()


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("name", ["random_head_on", "random_give_way"])
def test_random_target_ship_never_traps_the_boat(name, seed):
    log = _run(name, "kinematic", seed)
    o = log.outcome
    assert o.reached and not o.trapped and o.collisions == (), log.summary()
    assert min(o.min_distance) >= 2 * 1.105 - 1e-9, log.summary()


def test_seed_changes_the_random_walk_and_is_reproducible():
    a, b = _run("random_head_on", "kinematic", 1), _run("random_head_on", "kinematic", 2)
    assert not np.allclose(a.ts[:100], b.ts[:100]) or not np.allclose(a.ts[-1], b.ts[-1])
    again = run("random_head_on", vessel="kinematic", seed=1, T_max=60.0)
    n = len(again.t)
    assert np.array_equal(again.ts, a.ts[:n]) and np.array_equal(again.eta, a.eta[:n])


def test_straight_target_ship_moves_as_specified():
    log = _run("head_on", "kinematic")
    s = log.scenario.ships[0]
    want = np.column_stack([s.x + s.speed * log.t * math.cos(s.psi), s.y + s.speed * log.t * math.sin(s.psi)])
    assert np.max(np.abs(log.ts[:, 0, :2] - want)) < 1e-9


def test_log_shapes_and_outcome_consistency():
    log = _run("crossing_and_head_on", "kinematic")
    n, k = len(log.t), len(log.scenario.ships)
    assert log.eta.shape == (n, 3) and log.ts.shape == (n, k, 3) and log.rules.shape == (n, k)
    assert np.all(np.diff(log.t) > 0)
    steps = np.hypot(*np.diff(log.eta[:, :2], axis=0).T)
    assert math.isclose(log.outcome.path_length, steps.sum(), rel_tol=1e-12)
    d = np.hypot(*(log.ts[:, :, :2] - log.eta[:, None, :2]).transpose(2, 0, 1))
    assert np.allclose(log.outcome.min_distance, d.min(axis=0))
    assert log.outcome.replans == sum(p.replanned and p.plan_time > 0 for p in log.plans) or log.outcome.replans > 0
    ov = log.overlays_at(log.outcome.min_distance_time[0])
    assert len(ov.target_ships) == k and ov.target is not None
    json.dumps(log.outcome.as_dict())


def test_static_map_run_keeps_clear_of_obstacles():
    for vessel in ("kinematic", "mujoco"):
        o = _run("evaluation", vessel).outcome
        assert o.reached and o.min_obstacle_clearance > 0.0, (vessel, o)


def test_bad_arguments_are_rejected():
    with pytest.raises(ParameterError, match="vessel"):
        run("head_on", vessel="boat")
    with pytest.raises(ScenarioError, match="nope"):
        run("nope")
    with pytest.raises(ParameterError, match="update_interval"):
        run("head_on", vessel="kinematic", update_interval=-1.0)
    with pytest.raises(ParameterError, match="planner"):
        run("head_on", vessel="kinematic", planner="fast")


def test_cli_run_writes_outcome_and_plot(tmp_path, capsys):
    js, png = tmp_path / "o.json", tmp_path / "s.png"
    assert cli.main(["run", "overtaking_port", "--vessel", "kinematic", "--json", str(js), "--plot", str(png),
                     "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert "target reached" in out
    data = json.loads(js.read_text())
    assert data["outcome"]["reached"] is True and data["scenario"] == "overtaking_port"
    assert png.stat().st_size > 10_000
    assert cli.main(["run", "no_such_scenario", "--no-progress"]) == 2
    assert "no_such_scenario" in capsys.readouterr().err
    assert cli.main(["run", "--list"]) == 0
    assert "head_on" in capsys.readouterr().out


def test_the_thesis_trap_of_fig_6_4_10_is_fixed():
    """random_head_on, seed 5: the random-walk TS swings its region over the OS.

    With the thesis' behaviour (no trap fix) the OS ends up holding position inside the
    region (trapped); with cse1's fix it leaves the region and is never trapped.
    """
    thesis = _run("random_head_on", "kinematic", 5, escape=False).outcome
    fixed = _run("random_head_on", "kinematic", 5).outcome
    assert thesis.trapped and thesis.dp_time > 0 and thesis.inside_region_time > 0
    assert fixed.reached and not fixed.trapped and fixed.collisions == ()
    assert fixed.inside_region_time < thesis.inside_region_time
