"""Tests of cse1.guidance.world: target ships, their motion, detection, collision, overlays."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cse1.errors import InputError, NonFiniteError, ParameterError, ShapeError
from cse1.guidance.overlays import Overlays, TargetShip
from cse1.guidance.world import TargetShipSpec, World, thesis_target_ship

DEG = math.pi / 180


def _pos(world: World, k: int = 0) -> np.ndarray:
    ts = world.target_ships()[k]
    return np.array([ts.x, ts.y])


def _wrap(a):
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


# -- specs ---------------------------------------------------------------------------------------
def test_thesis_target_ships_6_4_2():
    U = 0.2
    expected = {
        "HO": (38, 9, 3 * math.pi / 4, 0.9 * U),
        "GW": (38, 33, -4 * math.pi / 5, 0.9 * U),
        "OTp": (9, 36, -math.pi / 5, 0.4 * U),
        "OTs": (8, 36, -math.pi / 8, 0.4 * U),
        "SO": (4, 18, 2 * math.pi / 7, 0.9 * U),
    }
    for name, (x, y, psi, u) in expected.items():
        s = thesis_target_ship(name)
        assert (s.x, s.y) == (x, y) and s.psi == pytest.approx(psi) and s.speed == pytest.approx(u)
        assert s.motion == "straight" and s.name == name
        assert s.radius == pytest.approx(1.105 / 2)
    assert thesis_target_ship("HO", motion="random_walk").motion == "random_walk"
    with pytest.raises(ParameterError, match="XX"):
        thesis_target_ship("XX")


@pytest.mark.parametrize(
    "kwargs, exc, text",
    [
        ({"speed": -0.1}, ParameterError, "-0.1"),
        ({"speed": float("nan")}, NonFiniteError, "speed"),
        ({"x": float("inf")}, NonFiniteError, "x"),
        ({"psi": "north"}, ParameterError, "north"),
        ({"radius": 0.0}, ParameterError, "radius"),
        ({"radius": -1}, ParameterError, "-1"),
        ({"motion": "zigzag"}, ParameterError, "zigzag"),
        ({"walk_step": -DEG}, ParameterError, "walk_step"),
        ({"walk_step": 4.0}, ParameterError, "4.0"),
        ({"speed": True}, ParameterError, "True"),
    ],
)
def test_spec_rejects_bad_input(kwargs, exc, text):
    base = {"x": 0.0, "y": 0.0, "psi": 0.0, "speed": 0.1}
    base.update(kwargs)
    with pytest.raises(exc, match=text):
        TargetShipSpec(**base)


def test_spec_is_frozen():
    s = TargetShipSpec(1, 2)
    with pytest.raises(AttributeError):
        s.x = 3.0  # type: ignore[misc]


# -- straight motion -----------------------------------------------------------------------------
def test_straight_line_exact_after_many_steps_and_any_chunking():
    spec = thesis_target_ship("GW")
    v = spec.speed * np.array([math.cos(spec.psi), math.sin(spec.psi)])
    p0 = np.array([spec.x, spec.y])
    t_end = 100.0
    a = World([spec])
    for _ in range(10_000):
        a.step(0.01)
    b = World([spec])
    b.step(t_end)
    c = World([spec])
    for dt in [0.03, 0.07, 0.5, 9.4] * 5 + [50.0]:  # sums to 100 s
        c.step(dt)
    for w in (a, b, c):
        assert w.time == pytest.approx(t_end, abs=1e-9)
        np.testing.assert_allclose(_pos(w), p0 + v * t_end, rtol=0, atol=1e-10)
        ts = w.target_ships()[0]
        assert ts.psi == pytest.approx(spec.psi) and ts.speed == spec.speed
    # also between elementary steps (straight line is exact for any t)
    d = World([spec])
    d.step(0.005)
    d.step(1.2345)
    np.testing.assert_allclose(_pos(d), p0 + v * 1.2395, atol=1e-12)


def test_step_default_is_h_and_zero_dt_is_noop():
    w = World([TargetShipSpec(0, 0, 0, 1.0)])
    assert w.step() == pytest.approx(0.01)
    w.step(0.0)
    assert w.time == pytest.approx(0.01)
    np.testing.assert_allclose(_pos(w), [0.01, 0.0], atol=1e-15)


# -- random walk ---------------------------------------------------------------------------------
def _walker(psi=0.0, speed=0.2, **kw):
    return TargetShipSpec(0.0, 0.0, psi, speed, motion="random_walk", **kw)


def test_random_walk_reproducible_for_seed_and_differs_across_seeds():
    ships = [_walker(), _walker(psi=1.0)]
    a, b, c = World(ships, seed=7), World(ships, seed=7), World(ships, seed=8)
    for w in (a, b, c):
        w.step(20.0)
    assert a.target_ships() == b.target_ships()
    assert a.target_ships()[0] != c.target_ships()[0]
    assert a.target_ships()[0].psi != a.target_ships()[1].psi - 1.0  # ships draw independently
    a.reset()
    assert a.time == 0 and a.target_ships()[0] == TargetShip(0.0, 0.0, 0.0, _walker().radius, 0.2)
    a.step(20.0)
    assert a.target_ships() == b.target_ships()


def test_random_walk_independent_of_chunking():
    ships = [_walker(), thesis_target_ship("HO", motion="random_walk")]
    a, b, c = World(ships, seed=3), World(ships, seed=3), World(ships, seed=3)
    for _ in range(300):
        a.step(0.01)
    b.step(3.0)
    for dt in (0.005, 0.005, 0.29, 0.7, 1.0, 0.99, 0.01):  # sums to 3 s, includes fractions of h
        c.step(dt)
    for w in (b, c):
        for s1, s2 in zip(a.target_ships(), w.target_ships()):
            np.testing.assert_allclose([s1.x, s1.y, s1.psi], [s2.x, s2.y, s2.psi], rtol=0, atol=1e-12)


def test_random_walk_follows_the_documented_scheme():
    """Forward Euler along psi_k, then psi_{k+1} = psi_k + delta (2u - 1), u from the TS's stream."""
    spec = _walker(psi=0.3, speed=0.5)
    w = World([spec], seed=11)
    w.step(1.0)
    rng = np.random.default_rng(np.random.SeedSequence(11).spawn(1)[0])
    x = y = 0.0
    psi = 0.3
    for _ in range(100):
        x += 0.01 * 0.5 * math.cos(psi)
        y += 0.01 * 0.5 * math.sin(psi)
        psi += DEG * (2 * rng.random() - 1)
    ts = w.target_ships()[0]
    assert ts.x == pytest.approx(x, abs=1e-12) and ts.y == pytest.approx(y, abs=1e-12)
    assert ts.psi == pytest.approx(psi, abs=1e-12)


def test_random_walk_heading_changes_at_most_one_degree_per_step():
    w = World([_walker(psi=3.1)], seed=5)  # near +pi: exercises wrapping of the snapshot heading
    psis = [w.target_ships()[0].psi]
    prev = _pos(w)
    for _ in range(2000):
        w.step(0.01)
        ts = w.target_ships()[0]
        psis.append(ts.psi)
        assert math.hypot(ts.x - prev[0], ts.y - prev[1]) == pytest.approx(0.2 * 0.01)
        prev = _pos(w)
        assert -math.pi <= ts.psi < math.pi
    d = np.abs(_wrap(np.diff(psis)))
    assert d.max() <= DEG + 1e-12
    assert d.max() > 0.95 * DEG  # uniform on [-1, 1] deg: large changes occur
    assert np.mean(d) == pytest.approx(DEG / 2, rel=0.05)  # E|U(-d, d)| = d / 2


def test_random_walk_statistics():
    """dpsi ~ U[-d, d]: mean 0, variance d^2/3; after n steps variance n d^2/3 (spread ~ sqrt n)."""
    m = 400  # independent walkers (speed 0: heading only)
    w = World([_walker(speed=0.0) for _ in range(m)], seed=2020)
    var1 = DEG**2 / 3
    finals = {}
    for n in (625, 2500):
        w.step((n - (max(finals) if finals else 0)) * 0.01)
        finals[n] = np.array([ts.psi for ts in w.target_ships()])  # psi0 = 0, |psi| << pi here
    for n, psi in finals.items():
        sd = math.sqrt(n * var1)
        # mean: standard error sd / sqrt(m); allow 4 standard errors
        assert abs(psi.mean()) < 4 * sd / math.sqrt(m)
        # variance: relative standard error sqrt(2 / (m - 1)) ~ 7 %; allow 25 %
        assert psi.var(ddof=1) == pytest.approx(n * var1, rel=0.25)
    ratio = finals[2500].std(ddof=1) / finals[625].std(ddof=1)
    assert ratio == pytest.approx(2.0, rel=0.2)  # sqrt(2500 / 625)


def test_straight_ship_unaffected_by_random_ones():
    straight = thesis_target_ship("SO")
    a = World([straight])
    b = World([_walker(), straight], seed=1)
    a.step(10.0)
    b.step(10.0)
    assert a.target_ships()[0] == b.target_ships()[1]


# -- detection and collision ---------------------------------------------------------------------
def test_detection_at_exactly_r_d_counts():
    os_p = (1.5, 40.5)
    ships = [
        TargetShipSpec(1.5 + 12.0, 40.5 - 16.0),  # distance 20 exactly (3-4-5)
        TargetShipSpec(1.5 + 20.0 + 1e-9, 40.5),  # just outside
        TargetShipSpec(1.5, 40.5 - 20.0),  # exactly 20 along East
        TargetShipSpec(30.0, 0.0),  # far
    ]
    w = World(ships)
    assert w.detected(os_p) == (0, 2)
    assert w.detected((1.5, 40.5, 1.0)) == (0, 2)  # a pose works too
    assert w.detected(os_p, radius=30.0) == (0, 1, 2)
    assert World(ships, detection_radius=19.999).detected(os_p) == ()


def test_detection_changes_as_ship_approaches():
    w = World([TargetShipSpec(30.0, 0.0, math.pi, 1.0)])  # heading South at 1 m/s
    assert w.detected((0.0, 0.0)) == ()
    w.step(10.0)  # at 20 m
    assert w.detected((0.0, 0.0)) == (0,)


def test_collision_of_disks_by_hand():
    ships = [
        TargetShipSpec(3.0, 4.0, radius=2.0),  # distance 5 from origin
        TargetShipSpec(-6.0, 8.0, radius=1.0),  # distance 10
    ]
    w = World(ships)
    assert w.collision((0.0, 0.0), 3.0) == (0,)  # 5 <= 3 + 2: touching counts
    assert w.collision((0.0, 0.0), 2.999) == ()
    assert w.collision((0.0, 0.0), 9.0) == (0, 1)
    assert w.collision((-6.0, 8.5), 0.1) == (1,)


# -- overlays ------------------------------------------------------------------------------------
def test_overlays_hold_obstacles_ships_tracks_and_r_d():
    obs = np.zeros((14, 14), dtype=bool)
    obs[5:9, 5:9] = True
    spec = TargetShipSpec(10.0, 10.0, 0.0, 1.0)
    w = World([spec, TargetShipSpec(40.0, 40.0)], obstacles=obs, track_interval=1.0)
    w.step(5.0)
    ov = w.overlays(target=(40.5, 1.5))
    assert isinstance(ov, Overlays)
    np.testing.assert_array_equal(ov.obstacles, obs)
    assert ov.cell == (3.0, 3.0) and ov.detection_radius == 20.0 and ov.target == (40.5, 1.5)
    assert ov.target_ships == w.target_ships()
    track = ov.target_ship_tracks[0]
    np.testing.assert_allclose(track, [[10 + t, 10] for t in range(6)], atol=1e-12)
    np.testing.assert_array_equal(ov.target_ship_tracks[1], [[40.0, 40.0]] * 6)  # at rest: samples in time
    near = w.overlays(os_pose=(10.0, 10.0, 0.0), only_detected=True)
    assert len(near.target_ships) == 1 and near.target_ships[0].x == pytest.approx(15.0)
    with pytest.raises(ParameterError, match="os_pose"):
        w.overlays(only_detected=True)


def test_tracks_are_bounded_and_chunking_independent():
    spec = _walker(speed=1.0)
    a = World([spec], track_interval=0.1, track_length=50)
    b = World([spec], track_interval=0.1, track_length=50)
    for _ in range(1000):
        a.step(0.01)
    b.step(10.0)
    ta, tb = a.tracks()[0], b.tracks()[0]
    assert ta.shape == (50, 2)
    np.testing.assert_allclose(ta, tb, atol=1e-12)
    np.testing.assert_allclose(ta[-1], _pos(a), atol=0)


def test_default_workspace_is_table_6_4_1():
    w = World()
    assert w.obstacles.shape == (14, 14) and not w.obstacles.any()
    assert w.extent == (42.0, 42.0) and w.h == 0.01 and w.detection_radius == 20.0
    assert len(w) == 0 and w.target_ships() == () and w.detected((0, 0)) == ()
    assert w.velocities().shape == (0, 2)


def test_velocities():
    w = World([TargetShipSpec(0, 0, math.pi / 2, 0.3)])
    np.testing.assert_allclose(w.velocities(), [[0.0, 0.3]], atol=1e-15)


# -- bad input -----------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "kwargs, exc, text",
    [
        ({"seed": -1}, ParameterError, "-1"),
        ({"seed": 1.5}, ParameterError, "1.5"),
        ({"seed": "a"}, ParameterError, "'a'"),
        ({"seed": True}, ParameterError, "True"),
        ({"obstacles": np.zeros(14, dtype=bool)}, ShapeError, r"\(14,\)"),
        ({"obstacles": np.full((3, 3), 2)}, ParameterError, "boolean"),
        ({"cell": (3.0,)}, ShapeError, "cell"),
        ({"cell": (3.0, -1.0)}, ParameterError, "-1"),
        ({"h": 0.0}, ParameterError, "h"),
        ({"h": float("nan")}, NonFiniteError, "h"),
        ({"detection_radius": -20}, ParameterError, "-20"),
        ({"track_length": 0}, ParameterError, "track_length"),
        ({"ships": [(1, 2)]}, ParameterError, r"ships\[0\]"),
    ],
)
def test_world_rejects_bad_input(kwargs, exc, text):
    with pytest.raises(exc, match=text):
        World(**kwargs)


def test_queries_reject_bad_input():
    w = World([TargetShipSpec(0, 0)])
    with pytest.raises(ParameterError, match="-1"):
        w.step(-1.0)
    with pytest.raises(NonFiniteError, match="dt"):
        w.step(float("inf"))
    with pytest.raises(ShapeError, match="os_position"):
        w.detected((1.0, 2.0, 3.0, 4.0))
    with pytest.raises(NonFiniteError, match="os_position"):
        w.detected((float("nan"), 0.0))
    with pytest.raises(ParameterError, match="radius"):
        w.detected((0, 0), radius=0)
    with pytest.raises(ParameterError, match="os_radius"):
        w.collision((0, 0), -1.0)
    with pytest.raises(InputError):
        w.collision("here", 1.0)
