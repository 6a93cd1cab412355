"""Tests of cse1.systems.suites: Imazu's 22 cases, the congested cases, the suites and their files.

Truth for the Imazu cases is Sawada, Sato & Majima (2021), Appendix 1, Table 4, restated below
as relative bearing / range / relative course / speed (the research note's table), and the
construction itself: every TS on an exact collision course, all ships at C together. The
geometry (closest approach, bearings, encounter types) is computed here from the scenarios'
numbers, independently of the module's helpers. No simulation.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from cse1.errors import ParameterError, ScenarioError
from cse1.guidance.world import TS_RADIUS
from cse1.physics.vessel import LENGTH
from cse1.systems import scenarios as sc
from cse1.systems import suites
from cse1.systems.scenarios import Scenario, available, load

DATA = Path(sc.__file__).parent / "scenario_files"
CASES = range(1, 23)
R, U = 45.0, 0.2
T = R / U  # 225 s
C = (49.5, 49.5)
DEG = math.pi / 180

#: Sawada et al. (2021) Table 4 as relative bearing [deg], range / R, relative course [deg],
#: speed ratio per TS (the research note §2, 6 NM = R): written out independently of the module.
SAWADA = {
    1: [(0.0, 2.0, 180, 1.0)],
    2: [(45.0, 1.414, -90, 1.0)],
    3: [(0.0, 0.3, 0, 0.7)],
    4: [(-67.5, 0.765, 45, 1.0)],
    5: [(0.0, 2.0, 180, 1.0), (45.0, 1.414, -90, 1.0)],
    6: [(85.0, 0.174, -10, 1.0), (67.5, 0.765, -45, 1.0)],
    7: [(0.0, 0.3, 0, 0.7), (67.5, 0.765, -45, 1.0)],
    8: [(0.0, 2.0, 180, 1.0), (45.0, 1.414, -90, 1.0)],
    9: [(75.0, 0.518, -30, 1.0), (45.0, 1.414, -90, 1.0)],
    10: [(45.0, 1.414, -90, 1.0), (-82.5, 0.261, 15, 1.0)],
    11: [(-45.0, 1.414, 90, 1.0), (75.0, 0.518, -30, 1.0)],
    12: [(67.5, 0.765, -45, 1.0), (85.0, 0.174, -10, 1.0)],
    13: [(0.0, 2.0, 180, 1.0), (-85.0, 0.174, 10, 1.0), (-67.5, 0.765, 45, 1.0)],
    14: [(85.0, 0.174, -10, 1.0), (67.5, 0.765, -45, 1.0), (45.0, 1.414, -90, 1.0)],
    15: [(0.0, 0.3, 0, 0.7), (67.5, 0.765, -45, 1.0), (45.0, 1.414, -90, 1.0)],
    16: [(-44.4, 0.707, 45, 0.7), (-45.0, 1.414, 90, 1.0), (45.0, 1.414, -90, 1.0)],
    17: [(0.0, 0.3, 0, 0.7), (-85.0, 0.174, 10, 1.0), (67.5, 0.765, -45, 1.0)],
    18: [(22.5, 1.848, -135, 1.0), (82.5, 0.261, -15, 1.0), (75.0, 0.518, -30, 1.0)],
    19: [(-82.5, 0.261, 15, 1.0), (82.5, 0.261, -15, 1.0), (22.5, 1.848, -135, 1.0)],
    20: [(0.0, 0.3, 0, 0.7), (82.5, 0.261, -15, 1.0), (45.0, 1.414, -90, 1.0)],
    21: [(82.5, 0.261, -15, 1.0), (-82.5, 0.261, 15, 1.0), (45.0, 1.414, -90, 1.0)],
    22: [(0.0, 0.3, 0, 0.7), (67.5, 0.765, -45, 1.0), (45.0, 1.414, -90, 1.0)],
}


# -- independent geometry -------------------------------------------------------------------------
def _wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


def _os(s: Scenario) -> tuple[np.ndarray, np.ndarray]:
    """OS position [m] and velocity [m/s]: at U along its start heading."""
    x, y, psi = s.start
    return np.array([x, y]), s.speed * np.array([math.cos(psi), math.sin(psi)])


def _ts(t) -> tuple[np.ndarray, np.ndarray]:
    return np.array([t.x, t.y]), t.speed * np.array([math.cos(t.psi), math.sin(t.psi)])


def _cpa(s: Scenario, t) -> tuple[float, float]:
    """(time [s], distance [m]) of the closest approach, both ships on straight lines."""
    (p0, v0), (p1, v1) = _os(s), _ts(t)
    dp, dv = p1 - p0, v1 - v0
    tc = -float(dp @ dv) / float(dv @ dv)
    return tc, float(np.linalg.norm(dp + tc * dv))


def _time_to(point, p: np.ndarray, v: np.ndarray) -> float:
    """Time [s] a ship at p with velocity v needs to reach ``point``; asserts it lies on its track."""
    d = np.asarray(point, dtype=float) - p
    t = float(d @ v) / float(v @ v)
    assert t > 0.0
    assert np.linalg.norm(d - t * v) < 1e-9  # on the track, ahead
    return t


def _rule_at_start(s: Scenario, t) -> str:
    """The OS's rule from the start geometry (relative bearing, bearing from the TS, course)."""
    x0, y0, psi0 = s.start
    dx, dy = t.x - x0, t.y - y0
    beta = _wrap(math.atan2(dy, dx) - psi0)  # TS seen from the OS bow, + starboard
    alpha = _wrap(math.atan2(-dy, -dx) - t.psi)  # OS seen from the TS bow
    rel = _wrap(t.psi - psi0)
    if abs(alpha) > 112.5 * DEG:
        return ""  # the OS comes up from abaft the TS's beam: it overtakes (side free)
    if abs(beta) > 112.5 * DEG:
        return "SO"  # the TS overtakes the OS
    if abs(beta) < 22.5 * DEG and abs(_wrap(rel - math.pi)) < 22.5 * DEG:
        return "HO"
    return "GW" if beta > 0 else "SO"


# -- Imazu ------------------------------------------------------------------------------------------
def test_imazu_ts_counts_are_sawadas_4_8_10_split():
    counts = [len(suites.imazu(c).ships) for c in CASES]
    assert counts == [1] * 4 + [2] * 8 + [3] * 10
    assert sum(counts) == 50


@pytest.mark.parametrize("case", CASES)
def test_imazu_every_ts_on_an_exact_collision_course(case):
    s = load(f"imazu_{case:02d}")
    p0, v0 = _os(s)
    t_os = _time_to(C, p0, v0)
    assert abs(t_os - T) < 1e-9
    for t in s.ships:
        tc, dc = _cpa(s, t)
        assert dc < 1e-9 and abs(tc - T) < 1e-9
        assert abs(_time_to(C, *_ts(t)) - t_os) < 1e-9  # TS and OS at C within 1e-9 s
        assert np.linalg.norm(p0 + tc * v0 - C) < 1e-9


@pytest.mark.parametrize("case", CASES)
def test_imazu_geometry_is_sawada_table_4(case):
    s = load(f"imazu_{case:02d}")
    x0, y0, psi0 = s.start
    assert len(s.ships) == len(SAWADA[case])
    for t, (bearing, rng, course, k) in zip(s.ships, SAWADA[case]):
        dx, dy = t.x - x0, t.y - y0
        assert math.degrees(_wrap(math.atan2(dy, dx) - psi0)) == pytest.approx(bearing, abs=0.05)
        assert math.hypot(dx, dy) / R == pytest.approx(rng, abs=5e-4)
        assert math.degrees(_wrap(t.psi - psi0)) % 360 == pytest.approx(course % 360, abs=1e-9)
        assert t.speed == pytest.approx(k * U, rel=1e-12)


@pytest.mark.parametrize("case", CASES)
def test_imazu_expected_labels_match_the_start_geometry(case):
    s = load(f"imazu_{case:02d}")
    assert s.expected == tuple(_rule_at_start(s, t) for t in s.ships)


def test_imazu_fixed_settings():
    for case in CASES:
        s = suites.imazu(case)
        assert s.extent == (99.0, 99.0) and s.cell == (3.0, 3.0) and not s.obstacles.any()
        assert s.start == (4.5, 49.5, 0.0) and s.goal == (94.5, 49.5)
        assert s.speed == U and s.start_speed == U
        assert (s.detection_radius, s.acceptance, s.T_max, s.h) == (20.0, 0.5, 900.0, 0.01)
        assert s.safe_distance == pytest.approx(2 * LENGTH, abs=1e-15)
        assert all(t.radius == TS_RADIUS and t.motion == "straight" for t in s.ships)
        assert [t.name for t in s.ships] == [f"TS{k}" for k in range(1, len(s.ships) + 1)]


def test_imazu_case_3_overtaken_ship_is_0_3_R_dead_ahead_at_0_7_U():
    s = suites.imazu(3)
    (t,) = s.ships
    assert (t.x - s.start[0], t.y - s.start[1]) == pytest.approx((0.3 * R, 0.0), abs=1e-12)
    assert t.psi == s.start[2] and t.speed == pytest.approx(0.7 * U, rel=1e-15)
    assert s.expected == ("",)


def test_imazu_case_16_ts1_starts_0_7_R_from_C_at_0_7_U():
    t = suites.imazu(16).ships[0]
    assert math.hypot(t.x - C[0], t.y - C[1]) == pytest.approx(0.7 * R, rel=1e-12)
    assert t.speed == pytest.approx(0.7 * U, rel=1e-15) and t.psi == pytest.approx(math.pi / 4)


def test_imazu_duplicates_kept_as_published():
    cases = {c: suites.imazu(c) for c in CASES}
    assert cases[8].ships == cases[5].ships and cases[22].ships == cases[15].ships
    assert "duplicate of case 5" in cases[8].description
    assert "duplicate of case 15" in cases[22].description
    ships = [cases[c].ships for c in CASES if c not in (8, 22)]
    assert len(set(ships)) == len(ships)  # no other two alike


def test_imazu_rescaled():
    s = suites.imazu(5, R=30.0, U=0.5)
    assert s.speed == 0.5 and s.T_max == pytest.approx(4 * 60.0)
    lx, ly = s.extent
    assert lx % 3.0 == 0 and lx >= 2 * 30.0 + 9.0 and lx == ly
    for t in s.ships:
        tc, dc = _cpa(s, t)
        assert dc < 1e-9 and tc == pytest.approx(60.0, abs=1e-9)


@pytest.mark.parametrize("bad", [0, 23, -1, 2.0, True, "5", None])
def test_imazu_bad_case_is_a_parameter_error_naming_it(bad):
    with pytest.raises(ParameterError, match=repr(bad).replace("(", r"\(")):
        suites.imazu(bad)


@pytest.mark.parametrize(("kw", "word"), [({"R": 0.0}, "R"), ({"R": -45.0}, "R"), ({"U": 0.0}, "U"),
                                          ({"U": math.nan}, "U"), ({"R": math.inf}, "R")])  # fmt: skip
def test_imazu_bad_scale_is_a_parameter_error_naming_it(kw, word):
    with pytest.raises(ParameterError, match=rf"\b{word}\b"):
        suites.imazu(1, **kw)


# -- congested --------------------------------------------------------------------------------------
CONGESTED = tuple(suites.CONGESTED)


def test_congested_cases_cover_the_brief():
    assert 5 <= len(CONGESTED) <= 6 and all(n.startswith("congested_") for n in CONGESTED)
    rules = [set(suites.congested(n).expected) for n in CONGESTED]
    assert all(len(suites.congested(n).ships) >= 2 for n in CONGESTED)
    assert any({"HO", "GW"} <= r for r in rules) and any({"HO", "SO"} <= r for r in rules)
    assert any({"GW", "SO"} <= r and "HO" not in r for r in rules)
    assert any(len(suites.congested(n).ships) == 4 for n in CONGESTED)
    fast = [t for n in CONGESTED for t in suites.congested(n).ships if t.speed > U]
    assert fast and all(t.speed == pytest.approx(1.5 * U) for t in fast)


@pytest.mark.parametrize("name", CONGESTED)
def test_congested_collision_courses_as_designed(name):
    s = load(name)
    assert s == suites.congested(name)
    assert s.start == (1.5, 40.5, -math.pi / 4) and s.goal == (40.5, 1.5) and s.extent == (42.0, 42.0)
    assert s.start_speed == s.speed == U and s.description.strip()
    p0, v0 = _os(s)
    route = math.hypot(s.goal[0] - p0[0], s.goal[1] - p0[1])
    assert route == pytest.approx(55.154, abs=1e-3)
    meet = suites.CONGESTED_MEETING
    c = p0 + meet * v0  # the collision point, on the OS route
    assert 0.45 <= meet * U / route <= 0.60
    assert min(c[0], c[1], 42.0 - c[0], 42.0 - c[1]) > 9.0  # well inside the map
    for t, design in zip(s.ships, suites.CONGESTED[name].ships):
        p1, v1 = _ts(t)
        assert abs(_time_to(c, p1, v1) - (meet + design.delay)) < 1e-9
        assert abs(design.delay) <= 6.0
        assert np.linalg.norm(p1 - p0) >= 8.0
        tc, dc = _cpa(s, t)
        assert dc < LENGTH and 0 < tc < s.T_max  # without avoidance they would collide


@pytest.mark.parametrize("name", CONGESTED)
def test_congested_expected_labels_match_the_start_geometry(name):
    s = load(name)
    assert s.expected == tuple(_rule_at_start(s, t) for t in s.ships)


def test_congested_unknown_name():
    with pytest.raises(ScenarioError, match="congested_nope.*congested_both_sides"):
        suites.congested("congested_nope")


# -- suites and files -------------------------------------------------------------------------------
def test_suites():
    assert set(suites.SUITES) == {"thesis", "imazu", "congested"}
    assert suites.SUITES["thesis"] == (
        "head_on", "give_way", "overtaking_port", "overtaking_starboard", "stand_on",
        "random_head_on", "random_give_way", "crossing_and_head_on", "gnc_crossing",
    )  # fmt: skip
    assert suites.SUITES["imazu"] == tuple(f"imazu_{c:02d}" for c in CASES)
    assert suites.SUITES["congested"] == CONGESTED
    for name, members in suites.SUITES.items():
        assert set(members) <= set(available())
        assert tuple(s.name for s in suites.suite(name)) == members


def test_unknown_suite_names_it_and_lists_the_known():
    with pytest.raises(ScenarioError, match=r"'imazoo'.*thesis, imazu, congested"):
        suites.suite("imazoo")


def test_committed_files_are_what_the_code_builds(tmp_path):
    written = suites.write_suite_files(tmp_path)
    names = {p.stem for p in written}
    assert names == set(suites.SUITES["imazu"]) | set(CONGESTED)
    for p in written:
        committed = DATA / p.name
        assert committed.read_text(encoding="utf-8") == p.read_text(encoding="utf-8"), p.name
        assert sc.load(p) == load(p.stem)
    for c in CASES:
        assert load(f"imazu_{c:02d}") == suites.imazu(c)
        head = (DATA / f"imazu_{c:02d}.toml").read_text(encoding="utf-8").splitlines()[:4]
        assert any("Sawada" in line for line in head) and any("Imazu 1987" in line for line in head)
        assert any("R = 45 m" in line for line in head)
