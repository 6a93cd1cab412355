"""Graded tests of lesson 04 — Rules of the road (COLREGs Rules 13-17, thesis 2.1 and 4.2.5).

The student's functions (``course/solutions/04_rules_of_the_road.ipynb``):
``relative_bearing(p_from, psi_from, p_to)`` (positive to starboard, in [-pi, pi));
``to_body(delta_p, psi)``, R(psi)^T delta_p of (4.2.20); ``classify_encounter(beta, alpha,
psi_rel, closing)``, "HO", "GW", "SO", "OTp", "OTs" or "none" by the lesson's sector table;
``region_corners(ts_pose, x_aft, x_fore, y_port, y_stbd)``, a rectangle of the TS frame {t} in
NE corners. Independent truth only: hand cases, scenes built from known bearings, every border
of the table, mirror and rotation symmetry, the thesis' five encounters (6.4.2); nothing from
``cse1.guidance.colregs``. What each test checks and how wrong versions fail:
``docs/course.md``.
"""

from __future__ import annotations

import math

import numpy as np

from cse1.course.grading import answers, graded
from cse1.course.grading.answers import same_angle as _same_angle
from cse1.course.grading.answers import wrap as _wrap

H = math.pi / 8          # head-on half-width (22.5 deg)
O = 5 * math.pi / 8      # overtaking bearing (112.5 deg = 22.5 deg abaft the beam)
TOL = 1e-9
LABELS = ("HO", "GW", "SO", "OTp", "OTs", "none")
ANGLE = "a number (an angle in rad)"  # what relative_bearing should return


def _deg(a: float) -> str:
    return f"{math.degrees(a):.4g} deg"


# --------------------------------------------------------------------------------------------
# Exercise A: relative bearing and the frame change (4.2.20)
# --------------------------------------------------------------------------------------------

def _bearing(ns, p_from, psi_from, p_to) -> float:
    call = f"relative_bearing({tuple(float(v) for v in p_from)}, {psi_from:.6g}, {tuple(float(v) for v in p_to)})"
    got = ns["relative_bearing"](np.array(p_from, float), float(psi_from), np.array(p_to, float))
    return answers.number(got, call, ANGLE), call


def _bearing_diag(p_from, psi_from, p_to, got) -> str:
    dx, dy = p_to[0] - p_from[0], p_to[1] - p_from[1]
    los = math.atan2(dy, dx)
    if _same_angle(got, psi_from - los) and not _same_angle(got, los - psi_from):
        return " The sign is reversed: the bearing is atan2(East, North) of the line of sight MINUS the heading (positive to starboard)."
    if _same_angle(got, math.atan2(dx, dy) - psi_from):
        return " atan2's arguments are swapped: x is North, y East, so the line of sight points at atan2(dy, dx) = atan2(East, North)."
    if _same_angle(got, los - psi_from) and not -math.pi <= got < math.pi:
        return " Right angle, but not wrapped to [-pi, pi): add or subtract 2 pi (e.g. (a + pi) % (2 pi) - pi)."
    if _same_angle(got, los):
        return " That is the true bearing of the line of sight; subtract the heading psi_from to measure it from the bow."
    return ""


@graded(points=2, timeout=10.0, function="relative_bearing",
        hint="beta = wrap(atan2(y_to - y_from, x_to - x_from) - psi_from) with x North, y East, wrapped to [-pi, pi): "
             "dead ahead 0, starboard beam +pi/2, port beam -pi/2, dead astern -pi (not +pi)")
def test_relative_bearing(ns):
    """Compass cases by hand (four headings, dead astern = -pi), then scenes built from a known bearing."""
    q = math.pi / 2
    cases = [
        # (p_from, psi_from, p_to) -> bearing
        (((2.0, 3.0), 0.0, (7.0, 3.0)), 0.0),            # heading North, TS North: dead ahead
        (((2.0, 3.0), 0.0, (2.0, 8.0)), q),              # TS East: starboard beam
        (((2.0, 3.0), 0.0, (2.0, -1.0)), -q),            # TS West: port beam
        (((2.0, 3.0), 0.0, (-3.0, 3.0)), -math.pi),      # TS South: dead astern, -pi by [-pi, pi)
        (((2.0, 3.0), 0.0, (6.0, 7.0)), math.pi / 4),    # North-East: 45 deg on the starboard bow
        (((0.0, 0.0), q, (5.0, 0.0)), -q),               # heading East, TS North: port beam
        (((0.0, 0.0), q, (0.0, 5.0)), 0.0),              # heading East, TS East: ahead
        (((0.0, 0.0), q, (-5.0, 0.0)), q),               # heading East, TS South: starboard beam
        (((0.0, 0.0), q, (0.0, -5.0)), -math.pi),        # heading East, TS West: astern
        (((1.0, 1.0), math.pi, (-4.0, 1.0)), 0.0),       # heading South, TS South: ahead
        (((1.0, 1.0), math.pi, (1.0, -4.0)), q),         # heading South, TS West: starboard
        (((0.0, 0.0), -math.pi / 4, (3.0, 0.0)), math.pi / 4),     # heading North-West, TS North: 45 deg starboard
        (((0.0, 0.0), -math.pi / 4, (-3.0, 3.0)), -math.pi),       # heading North-West, TS South-East: astern
        (((0.0, 0.0), 3.0, (10 * math.cos(-3.0), 10 * math.sin(-3.0))), _wrap(-6.0)),  # across the +-pi cut
    ]
    for (p_from, psi, p_to), want in cases:
        got, call = _bearing(ns, p_from, psi, p_to)
        ok = abs(got - want) < TOL if want == -math.pi else _same_angle(got, want) and -math.pi <= got < math.pi
        if want == -math.pi and not ok and _same_angle(got, want):
            raise AssertionError(f"{call} returned {got:.6f}, but dead astern is -pi = {-math.pi:.6f}: bearings are "
                                 "wrapped to the half-open interval [-pi, pi), so +pi is not allowed (use "
                                 "(a + pi) % (2 pi) - pi, not atan2(sin a, cos a))")
        assert ok, (f"{call} returned {got:.6f} rad ({_deg(got)}), expected {want:.6f} rad ({_deg(want)})."
                    f"{_bearing_diag(p_from, psi, p_to, got)}")
    # scenes built from a known bearing b: p_to = p_from + r (cos(psi + b), sin(psi + b))
    rng = np.random.default_rng(404)
    for _ in range(200):
        p_from = rng.uniform(-50, 50, 2)
        psi = rng.uniform(-4 * math.pi, 4 * math.pi)    # headings need not be wrapped
        b = rng.uniform(-math.pi, math.pi)
        r = rng.uniform(0.5, 30.0)
        p_to = p_from + r * np.array([math.cos(psi + b), math.sin(psi + b)])
        got, call = _bearing(ns, p_from, psi, p_to)
        assert -math.pi <= got < math.pi, f"{call} returned {got:.6f}, outside [-pi, pi): wrap the result"
        assert _same_angle(got, b, 1e-7), (f"{call}: the TS was put at relative bearing {b:.6f} rad ({_deg(b)}) from the "
                                           f"bow, got {got:.6f} rad.{_bearing_diag(p_from, psi, p_to, got)}")


def _body(ns, dp, psi) -> np.ndarray:
    call = f"to_body({tuple(round(float(v), 6) for v in dp)}, {psi:.6g})"
    return answers.array(ns["to_body"](np.array(dp, float), float(psi)), (2,), call), call


@graded(points=2, timeout=10.0, function="to_body",
        hint="(4.2.20): delta_p_1 = R(psi)^T delta_p with R(psi) = [[cos, -sin], [sin, cos]]: ahead = cos dx + sin dy, "
             "starboard = -sin dx + cos dy; heading East, a point to the North is on the port side (negative y)")
def test_to_body(ns):
    """Cases by hand (four headings, 30 deg), R^T R = I with det +1, and R(psi) to_body(v) = v (the inverse)."""
    q = math.pi / 2
    r3 = math.sqrt(3.0)
    cases = [
        (((3.0, 4.0), 0.0), (3.0, 4.0)),        # heading North: body = NE
        (((0.0, 5.0), q), (5.0, 0.0)),          # heading East: a point East is ahead
        (((2.0, 0.0), q), (0.0, -2.0)),         # ... and a point North is to port
        (((1.0, 2.0), math.pi), (-1.0, -2.0)),  # heading South
        (((2.0, 0.0), -q), (0.0, 2.0)),         # heading West: North is to starboard
        (((0.0, -3.0), -q), (3.0, 0.0)),        # ... West is ahead
        (((2.0 * r3, 2.0), math.pi / 6), (4.0, 0.0)),   # 4 m along psi = 30 deg: dead ahead
        (((-1.0, r3), math.pi / 6), (0.0, 2.0)),        # 2 m along psi + 90 deg: starboard beam
    ]
    for (dp, psi), want in cases:
        got, call = _body(ns, dp, psi)
        if not np.allclose(got, want, atol=TOL):
            extra = ""
            if np.allclose(got, answers.rotation(psi, 2) @ np.array(dp), atol=TOL):
                extra = " That is R(psi) delta_p (body to {n}); (4.2.20) needs the transpose R(psi)^T ({n} to body)."
            elif np.allclose(got, [dp[0] * math.sin(psi) + dp[1] * math.cos(psi), -dp[0] * math.cos(psi) + dp[1] * math.sin(psi)], atol=TOL):
                extra = " sin and cos look swapped."
            elif np.allclose(got, [want[0], -want[1]], atol=TOL):
                extra = " The starboard component has the wrong sign (body y points to starboard)."
            raise AssertionError(f"{call} returned {np.round(got, 6).tolist()}, expected {list(want)} (ahead, starboard).{extra}")
    rng = np.random.default_rng(4042)
    for _ in range(50):
        psi = rng.uniform(-7.0, 7.0)
        e1, _ = _body(ns, (1.0, 0.0), psi)
        e2, call = _body(ns, (0.0, 1.0), psi)
        M = np.column_stack([e1, e2])           # the matrix of the map: should be R(psi)^T
        assert np.allclose(M.T @ M, np.eye(2), atol=1e-9), (
            f"to_body(., {psi:.4f}) is not a rotation: its matrix M (columns to_body(e_North), to_body(e_East)) gives "
            f"M^T M = {np.round(M.T @ M, 4).tolist()}, not the identity")
        assert np.linalg.det(M) > 0, f"to_body(., {psi:.4f}) is a reflection (det {np.linalg.det(M):.3f}), not a rotation"
        v = rng.uniform(-20, 20, 2)
        b, call = _body(ns, v, psi)
        back = answers.rotation(psi, 2) @ b
        assert np.allclose(back, v, atol=1e-9), (
            f"{call} = {np.round(b, 4).tolist()}: rotating it back with R(psi) should give delta_p again, got "
            f"{np.round(back, 4).tolist()} (to_body must be the inverse of R(psi), i.e. R(psi)^T)")


# --------------------------------------------------------------------------------------------
# Exercise B: the sector table
# --------------------------------------------------------------------------------------------

def _classify(ns, beta, alpha, psi_rel, closing=True) -> str:
    call = f"classify_encounter({beta!r}, {alpha!r}, {psi_rel!r}, {closing!r})"
    res = ns["classify_encounter"](beta, alpha, psi_rel, closing)
    assert isinstance(res, str), f"{call} should return a string (one of {LABELS}), got {type(res).__name__}: {res!r}"
    assert res in LABELS, f"{call} returned {res!r}; the labels are exactly {LABELS} (case matters)"
    return res


def _alpha(beta: float, psi_rel: float) -> float:
    """The bearing of the OS from the TS, which beta and psi_rel fix: alpha = wrap(beta + pi - psi_rel)."""
    return _wrap(beta + math.pi - psi_rel)


@graded(points=2, timeout=10.0, function="classify_encounter",
        hint="check the rows in order and mind which side owns each border: overtaking needs |alpha| > o strictly "
             "(alpha = -pi is OTp), overtaken |beta| > o strictly, head-on |beta| < h and |psi_rel| > pi - h strictly, "
             "then beta >= 0 (dead ahead included) is GW and beta < 0 SO")
def test_classify_every_border(ns):
    """Every border of the table exactly, with a neighbour 1e-9 rad inside, and Rule 13 before the crossing rows."""
    e = 1e-9
    pi = math.pi
    d30 = pi / 6
    cases = [
        # (beta, alpha, psi_rel, closing) -> label, what it checks
        ((0.0, 0.0, -pi, False), "none", "not closing: no rule, even dead ahead on a reciprocal course"),
        ((0.1, -pi + 0.1, 0.2, False), "none", "not closing: no rule, even from astern of the TS"),
        ((0.0, 0.0, -pi, True), "HO", "dead ahead, exactly reciprocal (psi_rel = -pi)"),
        # overtaking, port: alpha in [-pi, -o)
        ((d30, -O, _wrap(d30 + pi + O), True), "GW", "alpha = -o exactly is not overtaking (more than 22.5 deg abaft the beam)"),
        ((d30, -O - e, _wrap(d30 + pi + O + e), True), "OTp", "alpha just beyond -o: overtaking on the TS's port quarter"),
        ((0.0, -pi, 0.0, True), "OTp", "alpha = -pi (the OS dead astern of the TS) is OTp by the [-pi, pi) wrap"),
        ((0.2, -pi + 0.1, _wrap(0.2 + pi + pi - 0.1), True), "OTp", "Rule 13 first: overtaking, although the TS is on the starboard bow (GW sector)"),
        # overtaking, starboard: alpha in (o, pi)
        ((-d30, O, _wrap(-d30 + pi - O), True), "SO", "alpha = +o exactly is not overtaking"),
        ((-d30, O + e, _wrap(-d30 + pi - O - e), True), "OTs", "alpha just beyond +o: overtaking on the TS's starboard quarter"),
        ((0.1, pi - 0.2, _wrap(0.1 + 0.2), True), "OTs", "Rule 13 first: overtaking, although the TS is on the starboard bow"),
        ((-0.1, pi - e, _wrap(-0.1 + e), True), "OTs", "alpha just below +pi"),
        # the TS overtaking the OS: |beta| > o
        ((O, 0.0, _wrap(O + pi), True), "GW", "beta = +o exactly is not abaft: crossing from starboard"),
        ((O + e, 0.0, _wrap(O + e + pi), True), "SO", "beta just beyond +o: the TS overtakes the OS from its starboard quarter"),
        ((-O, 0.0, _wrap(-O + pi), True), "SO", "beta = -o exactly: crossing from port"),
        ((-O - e, 0.0, _wrap(-O - e + pi), True), "SO", "beta just beyond -o: the TS overtakes the OS from its port quarter"),
        ((-pi, 0.0, 0.0, True), "SO", "beta = -pi: the TS dead astern, coming up on the OS"),
        # head-on: |beta| < h and |psi_rel| > pi - h
        ((H, _alpha(H, -pi), -pi, True), "GW", "beta = +h exactly is not head-on (less than 22.5 deg): crossing from starboard"),
        ((H - e, _alpha(H - e, -pi), -pi, True), "HO", "beta just inside +h, reciprocal: head-on"),
        ((-H, _alpha(-H, -pi), -pi, True), "SO", "beta = -h exactly is not head-on: crossing from port"),
        ((-H + e, _alpha(-H + e, -pi), -pi, True), "HO", "beta just inside -h, reciprocal: head-on"),
        ((0.0, _alpha(0.0, pi - H), pi - H, True), "GW", "psi_rel = pi - h exactly is not head-on; dead ahead belongs to GW"),
        ((0.0, _alpha(0.0, pi - H + e), pi - H + e, True), "HO", "psi_rel just inside pi - h: head-on"),
        ((0.0, _alpha(0.0, -(pi - H)), -(pi - H), True), "GW", "psi_rel = -(pi - h) exactly is not head-on"),
        ((0.0, _alpha(0.0, -(pi - H) - e), -(pi - H) - e, True), "HO", "psi_rel just inside -(pi - h): head-on"),
        ((0.3, _alpha(0.3, 2.5), 2.5, True), "GW", "fine on the starboard bow but not near-reciprocal: crossing"),
        ((-0.3, _alpha(-0.3, -2.5), -2.5, True), "SO", "fine on the port bow but not near-reciprocal: crossing from port"),
        ((0.6, _alpha(0.6, -pi), -pi, True), "GW", "reciprocal but 34 deg on the starboard bow: crossing, not head-on"),
        # crossing: beta in [0, o] GW, [-o, 0) SO
        ((0.0, _alpha(0.0, 2.0), 2.0, True), "GW", "beta = 0 (dead ahead, not head-on) is GW"),
        ((-e, _alpha(-e, 2.0), 2.0, True), "SO", "beta just below 0: the TS on the port side"),
        ((0.0, _alpha(0.0, 1.0), 1.0, True), "OTs", "the TS dead ahead, the OS 123 deg from its bow: the OS overtakes"),
        ((1.2, _alpha(1.2, -1.5), -1.5, True), "GW", "crossing from starboard"),
        ((-1.2, _alpha(-1.2, 1.5), 1.5, True), "SO", "crossing from port"),
    ]
    for (beta, alpha, psi_rel, closing), want, why in cases:
        got = _classify(ns, beta, alpha, psi_rel, closing)
        assert got == want, (f"classify_encounter({beta!r}, {alpha!r}, {psi_rel!r}, {closing}) returned {got!r}, expected "
                             f"{want!r}: {why} (beta {_deg(beta)}, alpha {_deg(alpha)}, psi_rel {_deg(psi_rel)})")


@graded(points=1, timeout=20.0, function="classify_encounter",
        hint="each label has its sector: OTp alpha < -o, OTs alpha > o, SO |beta| > o (the TS overtaking), HO |beta| < h "
             "with |psi_rel| > pi - h, GW beta in [0, o], SO beta in [-o, 0); anything not closing is 'none'")
def test_classify_inside_each_sector(ns):
    """Random consistent triples (alpha = wrap(beta + pi - psi_rel)) drawn inside each sector, 1e-6 rad from its borders."""
    rng = np.random.default_rng(4043)
    d = 1e-6
    u = rng.uniform
    n = 0
    for _ in range(150):
        # OTp / OTs: the OS abaft the TS's beam by more than 22.5 deg; beta anywhere ahead of the OS's own abeam line
        beta = u(-O + d, O - d)
        for want, alpha in (("OTp", u(-math.pi, -O - d)), ("OTs", u(O + d, math.pi - d))):
            psi_rel = _wrap(beta + math.pi - alpha)
            got = _classify(ns, beta, alpha, psi_rel)
            assert got == want, (f"classify_encounter({beta:.6f}, {alpha:.6f}, {psi_rel:.6f}, True) returned {got!r}: the OS "
                                 f"is {_deg(alpha)} from the TS's bow (more than 22.5 deg abaft its beam), so it overtakes: {want!r}")
            n += 1
        # the TS overtaking the OS
        alpha = u(-O + d, O - d)
        beta = u(O + d, math.pi - d) * (1 if rng.random() < 0.5 else -1)
        psi_rel = _wrap(beta + math.pi - alpha)
        got = _classify(ns, beta, alpha, psi_rel)
        assert got == "SO", (f"classify_encounter({beta:.6f}, {alpha:.6f}, {psi_rel:.6f}, True) returned {got!r}: the TS bears "
                             f"{_deg(beta)}, more than 22.5 deg abaft the OS's beam, so it overtakes the OS: 'SO'")
        # head-on
        beta = u(-H + d, H - d)
        psi_rel = (math.pi - u(0.0, H - d)) * (1 if rng.random() < 0.5 else -1)
        got = _classify(ns, beta, _alpha(beta, psi_rel), psi_rel)
        assert got == "HO", (f"classify_encounter({beta:.6f}, {_alpha(beta, psi_rel):.6f}, {psi_rel:.6f}, True) returned {got!r}: "
                             f"the TS is fine ahead ({_deg(beta)}) on a nearly reciprocal course ({_deg(psi_rel)}): 'HO'")
        # crossing, both sides (not head-on)
        for sign, want in ((1, "GW"), (-1, "SO")):
            while True:
                beta = sign * u(d, O - d)
                alpha = u(-O + d, O - d)
                psi_rel = _wrap(beta + math.pi - alpha)
                if not (abs(beta) < H + d and abs(psi_rel) > math.pi - H - d):
                    break
            got = _classify(ns, beta, alpha, psi_rel)
            assert got == want, (f"classify_encounter({beta:.6f}, {alpha:.6f}, {psi_rel:.6f}, True) returned {got!r}: a crossing "
                                 f"with the TS on the OS's {'starboard' if sign > 0 else 'port'} side ({_deg(beta)}): {want!r}")
        # not closing
        beta, psi_rel = u(-math.pi, math.pi), u(-math.pi, math.pi)
        got = _classify(ns, beta, _alpha(beta, psi_rel), psi_rel, False)
        assert got == "none", f"classify_encounter({beta:.6f}, {_alpha(beta, psi_rel):.6f}, {psi_rel:.6f}, False) returned {got!r}: not closing means 'none'"
        n += 6
    assert n > 1000


_MIRROR = {"HO": "HO", "GW": "SO", "SO": "GW", "OTp": "OTs", "OTs": "OTp", "none": "none"}


@graded(points=1, timeout=20.0, function="classify_encounter",
        hint="the table is symmetric: mirroring the scene port <-> starboard negates beta, alpha and psi_rel and swaps "
             "GW <-> SO (crossing) and OTp <-> OTs, keeps HO; use |beta| and |psi_rel| where the text does")
def test_classify_mirror_symmetry(ns):
    """Mirror image East <-> West: (beta, alpha, psi_rel) -> (-beta, -alpha, -psi_rel) swaps the sides of every rule."""
    rng = np.random.default_rng(4044)
    checked = 0
    for _ in range(3000):
        beta, psi_rel = rng.uniform(-math.pi, math.pi, 2)
        alpha = _alpha(beta, psi_rel)
        near = min(abs(abs(v) - b) for v in (beta, alpha) for b in (0.0, H, O, math.pi))
        near = min(near, abs(abs(psi_rel) - (math.pi - H)), math.pi - abs(psi_rel))
        if near < 1e-6:
            continue                              # the borders are owned by one side: not symmetric there
        closing = bool(rng.random() < 0.9)
        a = _classify(ns, beta, alpha, psi_rel, closing)
        b = _classify(ns, -beta, -alpha, -psi_rel, closing)
        want = "SO" if a == "SO" and abs(beta) > O else _MIRROR[a]   # the TS overtaking the OS mirrors to itself
        assert b == want, (f"classify_encounter({beta:.6f}, {alpha:.6f}, {psi_rel:.6f}, {closing}) = {a!r}, but its mirror "
                           f"image classify_encounter({-beta:.6f}, {-alpha:.6f}, {-psi_rel:.6f}, {closing}) = {b!r}; "
                           f"port <-> starboard should turn {a!r} into {want!r}")
        checked += 1
    assert checked > 2500


# --------------------------------------------------------------------------------------------
# Exercises A + B together: scenes from poses
# --------------------------------------------------------------------------------------------

def _scene_label(ns, os_pose, os_vel, ts_pose, ts_vel) -> tuple[str, str]:
    p1, p2 = np.array(os_pose[:2], float), np.array(ts_pose[:2], float)
    beta = answers.number(ns["relative_bearing"](p1, float(os_pose[2]), p2), "relative_bearing", ANGLE)
    alpha = answers.number(ns["relative_bearing"](p2, float(ts_pose[2]), p1), "relative_bearing", ANGLE)
    psi_rel = _wrap(ts_pose[2] - os_pose[2])
    dp, dv = p2 - p1, np.asarray(ts_vel, float) - np.asarray(os_vel, float)
    closing = bool(dp @ dv < 0.0)
    call = f"classify_encounter({beta:.6f}, {alpha:.6f}, {psi_rel:.6f}, {closing})"
    return _classify(ns, beta, alpha, psi_rel, closing), call


def _v(psi: float, u: float) -> np.ndarray:
    return u * np.array([math.cos(psi), math.sin(psi)])


def _rotate(scene, angle, centre, shift):
    os_pose, os_vel, ts_pose, ts_vel = scene
    R = answers.rotation(angle, 2)
    out = []
    for pose in (os_pose, ts_pose):
        p = R @ (np.array(pose[:2]) - centre) + centre + shift
        out.append((p[0], p[1], pose[2] + angle))
    return out[0], R @ os_vel, out[1], R @ ts_vel


def _thesis_scenes() -> dict:
    """The five encounters of 6.4.2 at first detection (|dp| = r_d = 20 m), both ships on straight lines.

    OS from (1.5, 40.5) m straight towards the target (40.5, 1.5) m at U = 0.2 m/s; the TS of
    6.4.2 (position, heading, speed as a fraction of U). Labels: the thesis' own (6.4.2: "the
    situations are correctly classified").
    """
    start, goal, U = np.array([1.5, 40.5]), np.array([40.5, 1.5]), 0.2
    psi_os = math.atan2(goal[1] - start[1], goal[0] - start[0])
    v_os = _v(psi_os, U)
    ships = {"HO": (38.0, 9.0, 3 * math.pi / 4, 0.9), "GW": (38.0, 33.0, -4 * math.pi / 5, 0.9),
             "OTp": (9.0, 36.0, -math.pi / 5, 0.4), "OTs": (8.0, 36.0, -math.pi / 8, 0.4),
             "SO": (4.0, 18.0, 2 * math.pi / 7, 0.9)}
    out = {}
    for name, (x, y, psi, frac) in ships.items():
        v_ts = _v(psi, frac * U)
        dp0, dv = np.array([x, y]) - start, v_ts - v_os
        a, b, c = dv @ dv, 2 * dp0 @ dv, dp0 @ dp0 - 20.0 ** 2
        t = 0.0 if c <= 0 else (-b - math.sqrt(b * b - 4 * a * c)) / (2 * a)   # first time |dp(t)| = 20 m
        p1, p2 = start + t * v_os, np.array([x, y]) + t * v_ts
        out[name] = ((p1[0], p1[1], psi_os), v_os, (p2[0], p2[1], psi), v_ts)
    return out


@graded(points=1, timeout=20.0, function=("relative_bearing", "classify_encounter"),
        hint="beta = relative_bearing(p_OS, psi_OS, p_TS), alpha = relative_bearing(p_TS, psi_TS, p_OS); the labels of "
             "the thesis' five encounters at first detection, and turning the whole scene, must not change")
def test_scenes_from_poses(ns):
    """Hand-made scenes and the thesis' five encounters at first detection (6.4.2), each also rotated and moved."""
    q = math.pi / 2
    scenes = {
        # OS at the origin heading North at 0.2 m/s unless said otherwise
        "TS 10 m ahead on the opposite course": (((0, 0, 0.0), _v(0.0, 0.2), (10, 0, math.pi), _v(math.pi, 0.2)), "HO"),
        "TS 10 m North-East heading West": (((0, 0, 0.0), _v(0.0, 0.2), (10, 10, -q), _v(-q, 0.2)), "GW"),
        "TS 10 m North-West heading East": (((0, 0, 0.0), _v(0.0, 0.2), (10, -10, q), _v(q, 0.2)), "SO"),
        "OS overtakes a slow TS 8 m ahead, TS 1 m to the East": (((0, 0, 0.0), _v(0.0, 0.2), (8, 1, 0.0), _v(0.0, 0.05)), "OTp"),
        "OS overtakes a slow TS 8 m ahead, TS 1 m to the West": (((0, 0, 0.0), _v(0.0, 0.2), (8, -1, 0.0), _v(0.0, 0.05)), "OTs"),
        "a fast TS comes up from 8 m astern": (((0, 0, 0.0), _v(0.0, 0.1), (-8, 1, 0.0), _v(0.0, 0.3)), "SO"),
        "TS 10 m ahead, same course, faster (opening)": (((0, 0, 0.0), _v(0.0, 0.1), (10, 0, 0.0), _v(0.0, 0.3)), "none"),
        "OS heading East, TS 10 m East on the opposite course": (((5, 5, q), _v(q, 0.2), (5, 15, -q), _v(-q, 0.2)), "HO"),
        "OS heading South, TS to the South-West heading East": (((0, 0, math.pi), _v(math.pi, 0.2), (-10, -8, q), _v(q, 0.2)), "GW"),
    }
    for name, scene in _thesis_scenes().items():
        scenes[f"thesis 6.4.2 {name} at first detection"] = (scene, name)
    rng = np.random.default_rng(4045)
    for what, (scene, want) in scenes.items():
        scene = tuple(np.array(v, float) for v in scene)
        got, call = _scene_label(ns, *scene)
        assert got == want, f"{what}: {call} returned {got!r}, expected {want!r}"
        for _ in range(4):
            angle = rng.uniform(-2 * math.pi, 2 * math.pi)
            moved = _rotate(scene, angle, rng.uniform(-30, 30, 2), rng.uniform(-30, 30, 2))
            got_m, call_m = _scene_label(ns, *moved)
            assert got_m == want, (f"{what}, with the whole scene turned by {_deg(angle)} and moved: {call_m} returned "
                                   f"{got_m!r}, expected {want!r} (turning the scene changes no relative bearing)")


# --------------------------------------------------------------------------------------------
# Exercise C: the rectangle of an avoidance region in the TS frame
# --------------------------------------------------------------------------------------------

def _corners(ns, ts_pose, x_aft, x_fore, y_port, y_stbd) -> tuple[np.ndarray, str]:
    call = f"region_corners({tuple(round(float(v), 6) for v in ts_pose)}, {x_aft:g}, {x_fore:g}, {y_port:g}, {y_stbd:g})"
    res = ns["region_corners"](tuple(float(v) for v in ts_pose), x_aft, x_fore, y_port, y_stbd)
    return answers.array(res, (4, 2), call), call


_ORDER = ("aft-port", "fore-port", "fore-starboard", "aft-starboard")


def _corner_diag(ts_pose, local, got) -> str:
    x0, y0, psi = ts_pose
    c, s = math.cos(psi), math.sin(psi)
    loc = np.array(local)
    if np.allclose(got, np.column_stack([x0 + c * loc[:, 0] + s * loc[:, 1], y0 - s * loc[:, 0] + c * loc[:, 1]]), atol=1e-9):
        return " That is R(psi)^T applied to the corners; from {t} to {n} it is R(psi) (the inverse of (4.2.20))."
    if np.allclose(got, np.column_stack([x0 + s * loc[:, 0] - c * loc[:, 1], y0 + c * loc[:, 0] + s * loc[:, 1]]), atol=1e-9):
        return " sin and cos look swapped."
    if np.allclose(got, np.column_stack([x0 + c * loc[:, 0] + s * loc[:, 1], y0 + s * loc[:, 0] - c * loc[:, 1]]), atol=1e-9):
        return " Port and starboard are mirrored: y_t points to the TS's starboard, i.e. to the East when it heads North."
    if np.allclose(np.sort(got, axis=0), np.sort(np.column_stack([x0 + c * loc[:, 0] - s * loc[:, 1], y0 + s * loc[:, 0] + c * loc[:, 1]]), axis=0), atol=1e-9):
        return f" The right corners, but in the wrong order: the order is {', '.join(_ORDER)}."
    return ""


@graded(points=2, timeout=10.0, function="region_corners",
        hint="a point (x_t, y_t) of {t} is p_TS + R(psi_TS) (x_t, y_t) in {n}; heading North, x_t is North and y_t East; "
             "heading East, x_t is East and y_t South; order aft-port, fore-port, fore-starboard, aft-starboard")
def test_region_corners_by_hand(ns):
    """Rectangles around a TS heading North, East, South, West and North-East, corners worked out by hand."""
    r2 = math.sqrt(2.0) / 2
    ext = (-1.0, 4.0, -2.0, 3.0)    # x_aft, x_fore, y_port, y_stbd
    cases = [
        ((10.0, 20.0, 0.0), [(9, 18), (14, 18), (14, 23), (9, 23)]),                      # North: x_t North, y_t East
        ((10.0, 20.0, math.pi / 2), [(12, 19), (12, 24), (7, 24), (7, 19)]),              # East: x_t East, y_t South
        ((10.0, 20.0, math.pi), [(11, 22), (6, 22), (6, 17), (11, 17)]),                  # South: x_t South, y_t West
        ((10.0, 20.0, -math.pi / 2), [(8, 21), (8, 16), (13, 16), (13, 21)]),             # West: x_t West, y_t North
        ((0.0, 0.0, math.pi / 4), [(r2 * (-1 + 2), r2 * (-1 - 2)), (r2 * (4 + 2), r2 * (4 - 2)),
                                   (r2 * (4 - 3), r2 * (4 + 3)), (r2 * (-1 - 3), r2 * (-1 + 3))]),  # North-East
    ]
    for pose, want in cases:
        got, call = _corners(ns, pose, *ext)
        want = np.array(want, dtype=float)
        if not np.allclose(got, want, atol=1e-9):
            local = [(ext[0], ext[2]), (ext[1], ext[2]), (ext[1], ext[3]), (ext[0], ext[3])]
            raise AssertionError(f"{call} returned {np.round(got, 4).tolist()}, expected {np.round(want, 4).tolist()} "
                                 f"({', '.join(_ORDER)}; NE points [m]).{_corner_diag(pose, local, got)}")


@graded(points=1, timeout=10.0, function="region_corners",
        hint="each corner keeps its distance and its bearing from the TS: corner (x_t, y_t) lies hypot(x_t, y_t) from the TS "
             "centre, atan2(y_t, x_t) to starboard of its heading; the rectangle turns with the TS")
def test_region_corners_invariants(ns):
    """Random rectangles: sides and right angles, each corner's distance and bearing from the TS, turning with the TS."""
    rng = np.random.default_rng(4046)
    for _ in range(100):
        pose = (*rng.uniform(-40, 40, 2), rng.uniform(-7, 7))
        x_aft, y_port = -rng.uniform(0.2, 5), -rng.uniform(0.2, 8)
        x_fore, y_stbd = rng.uniform(0.2, 20), rng.uniform(0.2, 8)
        got, call = _corners(ns, pose, x_aft, x_fore, y_port, y_stbd)
        local = [(x_aft, y_port), (x_fore, y_port), (x_fore, y_stbd), (x_aft, y_stbd)]
        p0 = np.array(pose[:2])
        for k, ((xt, yt), name) in enumerate(zip(local, _ORDER)):
            d = got[k] - p0
            assert math.isclose(math.hypot(*d), math.hypot(xt, yt), rel_tol=1e-9, abs_tol=1e-9), (
                f"{call}: the {name} corner {np.round(got[k], 4).tolist()} is {math.hypot(*d):.4f} m from the TS centre, but "
                f"(x_t, y_t) = ({xt:.3f}, {yt:.3f}) is {math.hypot(xt, yt):.4f} m from it.{_corner_diag(pose, local, got)}")
            rel = _wrap(math.atan2(d[1], d[0]) - pose[2])
            assert _same_angle(rel, math.atan2(yt, xt), 1e-7), (
                f"{call}: the {name} corner lies {_deg(rel)} from the TS's heading (+ starboard), but (x_t, y_t) = "
                f"({xt:.3f}, {yt:.3f}) is at {_deg(math.atan2(yt, xt))}.{_corner_diag(pose, local, got)}")
        sides = np.roll(got, -1, axis=0) - got
        assert np.allclose([sides[k] @ sides[(k + 1) % 4] for k in range(4)], 0.0, atol=1e-7), f"{call}: the corners do not make right angles"
        turn = rng.uniform(-math.pi, math.pi)
        turned, call2 = _corners(ns, (pose[0], pose[1], pose[2] + turn), x_aft, x_fore, y_port, y_stbd)
        assert np.allclose(turned, p0 + (got - p0) @ answers.rotation(turn, 2).T, atol=1e-7), (
            f"{call2}: turning the TS by {_deg(turn)} should turn its rectangle about the TS centre by the same angle "
            "(clockwise seen from above, North towards East)")
