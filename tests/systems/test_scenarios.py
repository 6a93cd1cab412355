"""Tests of cse1.systems.scenarios: the Scenario type, the scenario files and the built-ins.

Truth for the built-ins is the thesis (Fleischer 2020): Table 6.4.1 for the OS and the
workspace, 6.4.2 for the target ships and safe distances, 6.4.3 for the random TS; the TS are
compared with ``cse1.guidance.world.thesis_target_ship`` field by field (exact float equality: the files
spell "3/4 pi", "0.9 U", which must give the same numbers).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from cse1.errors import InputError, ScenarioError
from cse1.guidance.world import TS_RADIUS, TargetShipSpec, World, thesis_target_ship
from cse1.physics.vessel import LENGTH
from cse1.systems import scenarios as sc
from cse1.systems.scenarios import RULES, Scenario, available, dump, dumps, load, loads, parse_angle
from cse1.systems.suites import SUITES

L = LENGTH
ENCOUNTERS = {  # built-in name: (thesis TS, motion, safe distance [m])
    "head_on": ("HO", "straight", 2 * L),
    "give_way": ("GW", "straight", 5 * L),
    "overtaking_port": ("OTp", "straight", 2 * L),
    "overtaking_starboard": ("OTs", "straight", 2 * L),
    "stand_on": ("SO", "straight", 2 * L),
    "random_give_way": ("GW", "random_walk", 5 * L),
    "random_head_on": ("HO", "random_walk", 2 * L),
}
THESIS_FILES = (*ENCOUNTERS, "evaluation", "crossing_and_head_on", "gnc_crossing")
BUILTINS = (*THESIS_FILES, *SUITES["imazu"], *SUITES["congested"])  # the suites: tests/systems/test_suites.py
DATA = Path(sc.__file__).parent / "scenario_files"


def _table_6_4_1(s: Scenario) -> None:
    assert s.cell == (3.0, 3.0) and s.extent == (42.0, 42.0) and s.obstacles.shape == (14, 14)
    assert s.start == (1.5, 40.5, 0.0) and s.goal == (40.5, 1.5)
    assert s.speed == 0.2 and s.acceptance == 0.5 and s.detection_radius == 20.0 and s.h == 0.01
    assert s.T_max == 600.0 and s.seed == 0


# -- the built-ins -------------------------------------------------------------------------------
def test_available_lists_every_file_and_names_match():
    assert set(available()) == set(BUILTINS)
    assert available() == tuple(sorted(available()))
    for name in available():
        assert (DATA / f"{name}.toml").is_file()
        assert load(name).name == name
        assert load(name).description.strip()


@pytest.mark.parametrize("name", list(ENCOUNTERS))
def test_encounter_builtins_are_the_thesis_values(name):
    ts, motion, safe = ENCOUNTERS[name]
    s = load(name)
    _table_6_4_1(s)
    assert not s.obstacles.any()  # 6.4.2 states no static obstacles for the encounters
    assert s.ships == (thesis_target_ship(ts, motion),)  # exact, every field
    assert s.expected == (ts,)
    assert s.safe_distance == pytest.approx(safe, abs=1e-15)
    if motion == "random_walk":
        assert s.ships[0].walk_step == math.radians(1.0)  # +-1.0 deg per step (6.4.3)


def test_thesis_numbers_spelled_out():
    # The numbers of 6.4.2 written here once more, independently of cse1.guidance.world.
    U = 0.2
    truth = {
        "head_on": (38, 9, 3 * math.pi / 4, 0.9 * U),
        "give_way": (38, 33, -4 * math.pi / 5, 0.9 * U),
        "overtaking_port": (9, 36, -math.pi / 5, 0.4 * U),
        "overtaking_starboard": (8, 36, -math.pi / 8, 0.4 * U),
        "stand_on": (4, 18, 2 * math.pi / 7, 0.9 * U),
    }
    for name, (x, y, psi, u) in truth.items():
        (t,) = load(name).ships
        assert (t.x, t.y) == (x, y) and t.psi == pytest.approx(psi, abs=1e-15)
        assert t.speed == pytest.approx(u, abs=1e-15) and t.radius == TS_RADIUS
    assert load("head_on").safe_distance == pytest.approx(2 * 1.105)
    assert load("give_way").safe_distance == pytest.approx(5 * 1.105)


def test_evaluation_is_the_evaluation_map():
    s = load("evaluation")
    occ, cell, start, goal = sc.evaluation_map()
    assert np.array_equal(s.obstacles, occ)
    assert (s.cell, s.start, s.goal) == (cell, start, goal)
    assert s.ships == () and s.expected == ()
    _table_6_4_1(s)


def test_crossing_and_head_on():
    s = load("crossing_and_head_on")
    _table_6_4_1(s)
    assert len(s.ships) == 2 and s.ships[0] == thesis_target_ship("HO")
    assert s.expected == ("HO", "SO")
    assert s.safe_distance == pytest.approx(2 * L)


def test_gnc_crossing_is_give_way_with_static_obstacles_off_the_ts_track():
    # thesis 6.5 (reconstructed): the 6.4.2 give-way TS plus static blocks it never sails through
    s = load("gnc_crossing")
    _table_6_4_1(s)
    assert s.ships == (thesis_target_ship("GW"),) and s.expected == ("GW",)
    assert s.safe_distance == pytest.approx(5 * L)
    assert s.obstacles.sum() == 16
    ts = s.ships[0]
    t = np.linspace(0.0, s.T_max, 20001)
    x = ts.x + ts.speed * math.cos(ts.psi) * t
    y = ts.y + ts.speed * math.sin(ts.psi) * t
    i, j = np.floor(x / s.cell[0]).astype(int), np.floor(y / s.cell[1]).astype(int)
    inside = (i >= 0) & (i < s.obstacles.shape[0]) & (j >= 0) & (j < s.obstacles.shape[1])
    assert inside[:100].all() and not s.obstacles[i[inside], j[inside]].any()
    # nor do the start, the goal or the direct course's first 15 m touch a block (Fig. 6.5.3:
    # "initially, both paths are attracted straight towards the target")
    d = np.linspace(0.0, 15.0, 301)
    c = math.atan2(s.goal[1] - s.start[1], s.goal[0] - s.start[0])
    xo, yo = s.start[0] + d * math.cos(c), s.start[1] + d * math.sin(c)
    assert not s.obstacles[np.floor(xo / 3).astype(int), np.floor(yo / 3).astype(int)].any()


@pytest.mark.parametrize("name", [n for n in THESIS_FILES if n != "evaluation"])
def test_expected_rule_is_what_colregs_classifies_on_first_detection(name):
    # Both ships on straight lines, the OS on the direct course start -> goal at U (dt = 0.1 s).
    from cse1.guidance.colregs import classify

    s = load(name)
    course = math.atan2(s.goal[1] - s.start[1], s.goal[0] - s.start[0])
    v_os = s.speed * np.array([math.cos(course), math.sin(course)])
    first = {}
    for k, ts in enumerate(s.ships):
        v_ts = ts.speed * np.array([math.cos(ts.psi), math.sin(ts.psi)])
        for n in range(6000):
            t = 0.1 * n
            p_os = np.array(s.start[:2]) + v_os * t
            p_ts = np.array([ts.x, ts.y]) + v_ts * t
            if np.hypot(*(p_ts - p_os)) <= s.detection_radius:
                first[k] = t
                assert classify((*p_os, course), v_os, (*p_ts, ts.psi), v_ts).value == s.expected[k]
                break
        else:
            pytest.fail(f"{name}: TS {k} never detected")
    if name == "crossing_and_head_on":  # the numbers its description gives
        assert first[0] == pytest.approx(74.8, abs=0.15) and first[1] == pytest.approx(103.8, abs=0.15)
        w = s.world()
        w.step(first[1])
        p_os = np.array(s.start[:2]) + v_os * first[1]
        assert w.detected(p_os) == (0, 1)  # HO is still inside r_d when CR is detected


# -- round trips -----------------------------------------------------------------------------------
def _custom() -> Scenario:
    rng = np.random.default_rng(3)
    occ = rng.random((9, 7)) < 0.3
    occ[0, 0] = occ[8, 6] = False
    return Scenario(
        name="custom",
        description='quotes " and \\ backslash, a newline\nand unicode: ψ ≥ 0 \x7f',
        obstacles=occ,
        cell=(0.7, 1.3),
        start=(0.35, 0.65, -1.0),
        goal=(9 * 0.7 - 0.35, 7 * 1.3 - 0.65),
        speed=0.15,
        acceptance=0.3,
        detection_radius=7.5,
        ships=(
            TargetShipSpec(1.0, 2.0, 0.1, 0.05, name="A"),
            TargetShipSpec(-3.0, 20.0, -2.0, 0.0, radius=1.0, motion="random_walk", walk_step=0.02),
            TargetShipSpec(4.0, 4.0, 7.0, 0.3, name="C"),
        ),
        safe_distance=0.0,
        expected=("GW", "", "OTs"),
        T_max=123.4,
        seed=42,
        h=0.02,
    )


@pytest.mark.parametrize("name", [*BUILTINS, "<custom>"])
def test_dict_round_trip(name):
    s = _custom() if name == "<custom>" else load(name)
    d = s.to_dict()
    json.dumps(d)  # plain data
    assert Scenario.from_dict(d) == s
    assert Scenario.from_dict(json.loads(json.dumps(d))) == s


@pytest.mark.parametrize("fmt", ["toml", "json"])
@pytest.mark.parametrize("name", ["head_on", "evaluation", "crossing_and_head_on", "<custom>"])
def test_file_round_trip(tmp_path, fmt, name):
    s = _custom() if name == "<custom>" else load(name)
    p = dump(s, tmp_path / f"x.{fmt}")
    assert load(p) == s and load(str(p)) == s
    assert loads(dumps(s, fmt), fmt) == s
    assert loads(p.read_text(encoding="utf-8"), fmt) == s


def test_blocks_cover_exactly():
    rng = np.random.default_rng(0)
    for _ in range(50):
        occ = rng.random((rng.integers(1, 12), rng.integers(1, 12))) < rng.random()
        blocks = sc._blocks(occ)
        back = np.zeros_like(occ)
        for i0, i1, j0, j1 in blocks:
            assert not back[i0 : i1 + 1, j0 : j1 + 1].any()  # disjoint
            back[i0 : i1 + 1, j0 : j1 + 1] = True
        assert np.array_equal(back, occ)
    assert sc._blocks(sc.evaluation_map()[0]) == [
        [2, 2, 7, 7],
        [3, 4, 10, 12],
        [5, 8, 5, 8],
        [9, 9, 0, 4],
        [11, 11, 9, 9],
    ]


def test_no_expected_and_defaults():
    s = loads('name = "x"\n[[ship]]\nx = 1.0\ny = 2.0\npsi = 0\nspeed = "U"\n')
    assert s.expected == () and s.ships[0].speed == 0.2 and s.ships[0].motion == "straight"
    assert s.safe_distance == pytest.approx(2 * L) and s.ships[0].radius == TS_RADIUS
    _table_6_4_1(s)
    s = loads(
        'name = "x"\n[[ship]]\nx = 1\ny = 2\npsi = 0\nspeed = 0\n[[ship]]\nx = 1\ny = 9\npsi = 0\nspeed = 0\nexpected = "SO"\n'
    )
    assert s.expected == ("", "SO")
    assert loads('name = "bare"').ships == ()


# -- value forms ------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "text, value",
    [
        ("pi", math.pi), ("-pi", -math.pi), ("+pi", math.pi), ("3/4 pi", 3 * math.pi / 4),
        ("-4/5 pi", -4 * math.pi / 5), ("-1/5 pi", -math.pi / 5), ("pi/8", math.pi / 8),
        ("-pi/5", -math.pi / 5), ("0.5 pi", math.pi / 2), ("2pi", 2 * math.pi), ("3/4*pi", 3 * math.pi / 4),
        (" 2/7 pi ", 2 * math.pi / 7), ("90 deg", math.pi / 2), ("-1 deg", -math.pi / 180), ("1.5deg", math.radians(1.5)),
    ],
)  # fmt: skip
def test_angles(text, value):
    assert parse_angle(text) == value  # exact: the same arithmetic as the thesis constants


@pytest.mark.parametrize(
    "text",
    [
        "",
        "pie",
        "3/0 pi",
        "1/2 pi/3",
        "pi pi",
        "3/4",
        "0.5",
        "1/2.5 pi",
        "- 1/2 pi x",
        "3/4 PI",
        "90 degrees",
        "pi*2",
    ],
)
def test_bad_angles(text):
    assert parse_angle(text) is None


def test_multiples_of_U_and_L():
    s = loads(
        'name = "x"\nspeed = 0.25\nsafe_distance = "5 L"\nacceptance = "0.5L"\ndetection_radius = "10*L"\n'
        '[[ship]]\nx = 1\ny = 2\npsi = "pi"\nspeed = "0.4 U"\nradius = "L"\n'
    )
    assert s.safe_distance == 5 * L and s.acceptance == 0.5 * L and s.detection_radius == 10 * L
    assert s.ships[0].speed == 0.4 * 0.25 and s.ships[0].radius == L


# -- bad files -------------------------------------------------------------------------------------
BASE = """\
name = "base"
speed = 0.2
start = [1.5, 40.5, 0.0]
goal = [40.5, 1.5]
safe_distance = "2 L"

[workspace]
size = [42.0, 42.0]
cell = [3.0, 3.0]
blocks = [[5, 8, 5, 8]]

[[ship]]
name = "HO"
x = 38.0
y = 9.0
psi = "3/4 pi"
speed = "0.9 U"
motion = "straight"
expected = "HO"

[[ship]]
name = "GW"
x = 38.0
y = 33.0
psi = "-4/5 pi"
speed = "0.9 U"
expected = "GW"
"""


def _edit(old: str, new: str, count: int = 1) -> str:
    assert old in BASE
    return BASE.replace(old, new, count)


BAD = {  # case: (file text, fragments the message must contain)
    "unknown top key": (_edit("speed = 0.2", "sped = 0.2"), ["unknown key sped", "0.2", "did you mean speed"]),
    "unknown ship key": (_edit('motion = "straight"', 'motoin = "straight"'), ["ship[0].motoin", '"straight"']),
    "unknown workspace key": (_edit("blocks =", "block ="), ["workspace.block", "[[5, 8, 5, 8]]"]),
    "bad angle": (_edit('psi = "-4/5 pi"', 'psi = "-4/5 pie"'), ["ship[1].psi", '"-4/5 pie"', "angle"]),
    "angle as text number": (_edit('psi = "3/4 pi"', 'psi = "2.35"'), ["ship[0].psi", '"2.35"']),
    "negative ship speed": (_edit('speed = "0.9 U"\nexpected = "GW"', "speed = -0.1\nexpected = \"GW\""),
                            ["ship[1].speed", "-0.1", ">= 0"]),
    "bad speed multiple": (_edit('speed = "0.9 U"', 'speed = "0.9 V"'), ["ship[0].speed", '"0.9 V"', "k U"]),
    "negative OS speed": (_edit("speed = 0.2", "speed = -0.2"), ["speed", "-0.2", "> 0"]),
    "zero OS speed": (_edit("speed = 0.2", "speed = 0"), ["speed = 0:", "> 0"]),
    "start in obstacle": (_edit("blocks = [[5, 8, 5, 8]]", "blocks = [[5, 8, 5, 8], [0, 1, 12, 13]]"),
                          ["start", "[1.5, 40.5, 0.0]", "obstacle cell [0, 13]", "workspace.blocks[1]"]),
    "start on an obstacle edge": (_edit("blocks = [[5, 8, 5, 8]]", "blocks = [[0, 0, 0, 0]]").replace(
        "start = [1.5, 40.5, 0.0]", "start = [3.0, 1.5, 0.0]"), ["start", "[3.0, 1.5, 0.0]", "obstacle cell [0, 0]"]),
    "goal in obstacle": (_edit("goal = [40.5, 1.5]", "goal = [21.0, 21.0]"), ["goal", "[21.0, 21.0]", "obstacle cell"]),
    "start outside": (_edit("start = [1.5, 40.5, 0.0]", "start = [1.5, 42.5, 0.0]"),
                      ["start", "[1.5, 42.5, 0.0]", "outside the workspace"]),
    "goal negative": (_edit("goal = [40.5, 1.5]", "goal = [-0.5, 1.5]"), ["goal", "[-0.5, 1.5]", "outside"]),
    "start too short": (_edit("start = [1.5, 40.5, 0.0]", "start = [1.5, 40.5]"), ["start", "[1.5, 40.5]", "3"]),
    "start heading bad": (_edit("start = [1.5, 40.5, 0.0]", 'start = [1.5, 40.5, "north"]'), ["start[2]", '"north"']),
    "block out of range": (_edit("blocks = [[5, 8, 5, 8]]", "blocks = [[5, 14, 5, 8]]"),
                           ["workspace.blocks[0]", "[5, 14, 5, 8]", "13"]),
    "block reversed": (_edit("blocks = [[5, 8, 5, 8]]", "blocks = [[5, 8, 8, 5]]"), ["workspace.blocks[0]", "[5, 8, 8, 5]"]),
    "block not integers": (_edit("blocks = [[5, 8, 5, 8]]", "blocks = [[5, 8, 5.0, 8]]"),
                           ["workspace.blocks[0]", "[5, 8, 5.0, 8]", "integers"]),
    "size not a multiple": (_edit("size = [42.0, 42.0]", "size = [42.0, 40.0]"),
                            ["workspace.size[1]", "40.0", "whole number of cells"]),
    "cell negative": (_edit("cell = [3.0, 3.0]", "cell = [3.0, -3.0]"), ["workspace.cell[1]", "-3.0"]),
    "duplicate TS name": (_edit('name = "GW"', 'name = "HO"'), ["ship[1].name", '"HO"', "ship[0].name"]),
    "unknown rule": (_edit('expected = "GW"', 'expected = "CR"'), ["ship[1].expected", '"CR"', "HO, GW, SO, OTp, OTs"]),
    "rule wrong case": (_edit('expected = "GW"', 'expected = "otp"'), ["ship[1].expected", '"otp"']),
    "unknown motion": (_edit('motion = "straight"', 'motion = "zigzag"'), ["ship[0].motion", '"zigzag"', "random_walk"]),
    "walk step too big": (_edit('motion = "straight"', 'motion = "random_walk"\nwalk_step = "2 pi"'),
                          ["ship[0].walk_step", '"2 pi"']),
    "bad safe distance": (_edit('safe_distance = "2 L"', 'safe_distance = "2 m"'), ["safe_distance", '"2 m"', "k L"]),
    "negative safe distance": (_edit('safe_distance = "2 L"', "safe_distance = -1.0"), ["safe_distance", "-1.0"]),
    "seed not integer": (_edit("speed = 0.2", "speed = 0.2\nseed = 1.5"), ["seed", "1.5", "integer"]),
    "seed bool": (_edit("speed = 0.2", "speed = 0.2\nseed = true"), ["seed", "true"]),
    "h above T_max": (_edit("speed = 0.2", "speed = 0.2\nT_max = 0.001"), ["h = 0.01", "T_max = 0.001"]),
    "NaN": (_edit("x = 38.0", "x = nan"), ["ship[0].x", "NaN", "finite"]),
    "name not string": (_edit('name = "base"', "name = 3"), ["name", "3", "string"]),
    "missing name": (_edit('name = "base"\n', ""), ["missing required key name"]),
    "missing ship speed": (_edit('speed = "0.9 U"\nmotion', "motion"), ["missing required key ship[0].speed"]),
    "missing ship psi": (_edit('psi = "-4/5 pi"\n', ""), ["missing required key ship[1].psi"]),
    "ship table and array": (_edit("[[ship]]", "[ship]"), ["invalid TOML", "line 21"]),
    "ship a table": ('name = "x"\n[ship]\nx = 1\n', ["ship", "array of tables"]),
    "bad TOML": (_edit("speed = 0.2", "speed = = 0.2"), ["invalid TOML", "line 2"]),
    "bad TOML string": (_edit('psi = "3/4 pi"', 'psi = "3/4 pi'), ["invalid TOML", "line 16"]),
}  # fmt: skip


@pytest.mark.parametrize("case", list(BAD))
def test_bad_files_raise_scenario_error_naming_file_key_and_value(tmp_path, case):
    text, fragments = BAD[case]
    path = tmp_path / "bad_case.toml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(ScenarioError) as info:
        load(path)
    msg = str(info.value)
    assert msg.startswith(str(path)), msg
    for frag in fragments:
        assert frag in msg, f"{frag!r} not in {msg!r}"
    assert isinstance(info.value, InputError) and isinstance(info.value, ValueError)
    with pytest.raises(ScenarioError, match="<string>"):  # the same from a string
        loads(text)


def test_base_file_is_good():
    s = loads(BASE)
    assert s.expected == ("HO", "GW") and s.obstacles.sum() == 16


def test_json_files(tmp_path):
    d = load("give_way").to_dict()
    d["ship"][0]["psi"] = "-4/5 pi"
    d["ship"][0]["speed"] = "0.9 U"
    p = tmp_path / "gw.json"
    p.write_text(json.dumps(d), encoding="utf-8")
    assert load(p) == load("give_way")
    d["ship"][0]["speed"] = "fast"
    p.write_text(json.dumps(d, indent=1), encoding="utf-8")
    with pytest.raises(ScenarioError, match=r"gw\.json: ship\[0\]\.speed = \"fast\""):
        load(p)
    p.write_text('{"name": "x",\n "speed": 0.2,,\n}', encoding="utf-8")
    with pytest.raises(ScenarioError, match=r"gw\.json: invalid JSON at line 2"):
        load(p)
    p.write_text("[1, 2]", encoding="utf-8")
    with pytest.raises(ScenarioError, match="gw.json: the top level must be a table"):
        load(p)


def test_load_errors(tmp_path):
    with pytest.raises(ScenarioError) as info:
        load("head_onn")
    msg = str(info.value)
    assert "'head_onn'" in msg and "did you mean 'head_on'" in msg
    assert all(n in msg for n in BUILTINS)
    with pytest.raises(ScenarioError, match="no such scenario file"):
        load(tmp_path / "missing.toml")
    (tmp_path / "s.yaml").write_text("name: x")
    with pytest.raises(ScenarioError, match=r"\.yaml"):
        load(tmp_path / "s.yaml")
    (tmp_path / "latin.toml").write_bytes('name = "\xe9"'.encode("latin-1"))
    with pytest.raises(ScenarioError, match="latin.toml: not UTF-8"):
        load(tmp_path / "latin.toml")
    with pytest.raises(ScenarioError, match="format"):
        loads('name = "x"', format="yaml")
    with pytest.raises(ScenarioError):
        load(3)
    s = load("head_on")
    assert load(s) is s


# -- the dataclass -----------------------------------------------------------------------------------
def test_defaults_are_table_6_4_1():
    s = Scenario("plain")
    _table_6_4_1(s)
    assert not s.obstacles.any() and s.ships == () and s.expected == ()
    assert s.safe_distance == pytest.approx(2 * L) and s.description == ""


def test_scenario_is_frozen_and_read_only():
    occ = np.zeros((4, 5), dtype=int)
    s = Scenario("ro", obstacles=occ, start=(1.0, 1.0, 0.0), goal=(10.0, 13.0))
    occ[0, 0] = 1
    assert not s.obstacles.any() and s.obstacles.dtype == bool  # a copy
    with pytest.raises(ValueError):
        s.obstacles[0, 0] = True
    with pytest.raises(AttributeError):
        s.speed = 1.0  # type: ignore[misc]
    assert hash(s) == hash(Scenario("ro", obstacles=np.zeros((4, 5), bool), start=(1, 1, 0), goal=(10, 13)))
    assert s == Scenario("ro", obstacles=np.zeros((4, 5), bool), start=(1, 1, 0), goal=(10, 13))
    assert s != Scenario("ro", obstacles=np.zeros((5, 4), bool), start=(1, 1, 0), goal=(10, 10))
    assert s != "ro"


@pytest.mark.parametrize(
    "kwargs, fragment",
    [
        ({"name": ""}, "Scenario.name"),
        ({"start": (1.5, 43.0, 0.0)}, "Scenario.start = [1.5, 43.0, 0.0] lies outside"),
        ({"obstacles": np.ones((14, 14), bool)}, "Scenario.start"),
        ({"goal": (40.5, 1.5, 0.0)}, "Scenario.goal"),
        ({"goal": (float("nan"), 1.5)}, "Scenario.goal[0]"),
        ({"cell": (3.0, 0.0)}, "Scenario.cell[1]"),
        ({"obstacles": np.full((14, 14), 2)}, "Scenario.obstacles"),
        ({"obstacles": np.zeros(14, bool)}, "Scenario.obstacles"),
        ({"speed": -0.2}, "Scenario.speed"),
        ({"speed": "0.9 U"}, "Scenario.speed"),
        ({"acceptance": 0.0}, "Scenario.acceptance"),
        ({"safe_distance": -1.0}, "Scenario.safe_distance"),
        ({"seed": -1}, "Scenario.seed"),
        ({"seed": 1.0}, "Scenario.seed"),
        ({"h": 0.0}, "Scenario.h"),
        ({"T_max": 0.005}, "Scenario.h"),
        ({"ships": (1, 2)}, "Scenario.ships[0]"),
        (
            {"ships": (thesis_target_ship("HO"), thesis_target_ship("HO"))},
            'ships[1].name = "HO" duplicates ships[0]',
        ),
        ({"ships": (thesis_target_ship("HO"),), "expected": ("HO", "GW")}, "2 entries for 1 ships"),
        ({"ships": (thesis_target_ship("HO"),), "expected": ("XX",)}, 'Scenario.expected[0] = "XX"'),
        ({"ships": (thesis_target_ship("HO"),), "expected": "HO"}, "Scenario.expected"),
    ],
)
def test_bad_scenarios(kwargs, fragment):
    kwargs = {"name": "bad", **kwargs}
    with pytest.raises(ScenarioError) as info:
        Scenario(**kwargs)
    assert fragment in str(info.value)


def test_unnamed_ships_may_repeat_and_single_spec_is_accepted():
    a = TargetShipSpec(10.0, 10.0)
    assert len(Scenario("u", ships=(a, a)).ships) == 2
    assert Scenario("one", ships=a).ships == (a,)
    assert Scenario("list", ships=[a], expected=["GW"]).expected == ("GW",)
    assert set(RULES) == {"HO", "GW", "SO", "OTp", "OTs"}


def test_replace():
    s = load("head_on")
    t = s.replace(seed=5, T_max=100.0)
    assert (t.seed, t.T_max, t.ships) == (5, 100.0, s.ships) and s.seed == 0
    with pytest.raises(ScenarioError, match="did you mean 'seed'"):
        s.replace(sed=5)
    with pytest.raises(ScenarioError, match="1 entries for 0 ships"):
        s.replace(ships=())
    assert s.replace(ships=(), expected=()).ships == ()


# -- world() ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["head_on", "overtaking_starboard", "crossing_and_head_on"])
def test_world_moves_ships_on_straight_lines(name):
    s = load(name)
    w = s.world()
    assert isinstance(w, World) and len(w) == len(s.ships)
    assert np.array_equal(w.obstacles, s.obstacles) and w.cell == s.cell
    assert (w.seed, w.h, w.detection_radius) == (s.seed, s.h, s.detection_radius)
    for t_end in (0.5, 12.34, 100.0):
        w.step(t_end - w.time)
        assert w.time == pytest.approx(t_end)
        for spec, ts in zip(s.ships, w.target_ships()):
            x = spec.x + spec.speed * t_end * math.cos(spec.psi)
            y = spec.y + spec.speed * t_end * math.sin(spec.psi)
            assert (ts.x, ts.y) == pytest.approx((x, y), abs=1e-9)
            assert ts.radius == spec.radius and ts.speed == spec.speed


def test_world_random_walk_is_reproducible_and_seeded():
    s = load("random_head_on")
    a, b, c = s.world(), s.world(), s.replace(seed=1).world()
    for w in (a, b, c):
        w.step(30.0)
    pa, pb, pc = (np.array([w.target_ships()[0].x, w.target_ships()[0].y]) for w in (a, b, c))
    assert np.array_equal(pa, pb) and not np.array_equal(pa, pc)
    straight = np.array(
        [38 + 0.18 * 30 * math.cos(3 * math.pi / 4), 9 + 0.18 * 30 * math.sin(3 * math.pi / 4)]
    )
    assert np.linalg.norm(pa - straight) < 0.18 * 30  # still somewhere near, but not on the line
    assert not np.allclose(pa, straight, atol=1e-6)


def test_world_kwargs():
    w = load("give_way").world(track_interval=1.0)
    w.step(5.0)
    assert len(w.tracks()[0]) == 6
