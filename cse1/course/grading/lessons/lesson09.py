"""Graded tests of lesson 09 — The autonomous transit (thesis 2.2, 3.2.1, 6.5).

The student's functions (``course/solutions/09_autonomous_transit.ipynb``):
``gnc_step(sensors, observer, controller, allocator, sim, t, h, tau_applied, bias)``, one step
of the inner loop (measure, observe with the last step's thrust, control on the estimates,
allocate, step the physics with the bias R(psi)^T b), returning ``(y, tau, u, tau_applied)``
with tau_applied = B_e u; ``deviation_kpis(p, p_d, following)``, (6.5.2a)-(6.5.2b). The step
wires cse1's own blocks; the truth is independent of the wiring: MuJoCo's motion, the
simulator's account of the forces, a recording stand-in for the controller, and deviations
computed here (for the KPIs also ``GNCLog.kpis()``). What each test checks and how wrong
versions fail: ``docs/course.md``.
"""

from __future__ import annotations

import math

import numpy as np

from cse1.course.grading import answers, graded
from cse1.course.grading.answers import fmt

PI = math.pi
B_THESIS = np.array([0.3, 0.1, 0.02])           # 6.5.1, [N, N, N m] in {n}
SIGMA = (0.2, math.radians(0.5))                 # 6.5.1, GNSS [m] and compass [rad]
VSP_MAX, BT_MAX = 1.03, 2.629                    # ThrusterLimits (docs/parameters.md) [N]
# a hand-made path: 4 m North, then North-East, then East (a hybrid A* kind of zig-zag)
WPS = np.array([[0.0, 0.0], [4.0, 0.0], [7.0, 3.0], [7.0, 7.0]])
H = 0.05                                         # [s]: 20 Hz keeps the closed loops short


# --------------------------------------------------------------------------------------------
# helpers
# --------------------------------------------------------------------------------------------


def _fmt(v) -> str:
    return fmt(v, 4)


class _Recorder:
    """Stands in for the ManeuveringController: records what it is given, then asks the real one."""

    def __init__(self, controller):
        self._ctl = controller
        self.calls: list = []

    def update(self, eta, nu, t, dt, b_hat=(0.0, 0.0, 0.0)):
        self.calls.append((np.array(eta, dtype=float), np.array(nu, dtype=float), float(t), float(dt),
                           np.array(b_hat, dtype=float)))
        return self._ctl.update(eta, nu, t, dt, b_hat)

    def __getattr__(self, name):
        return getattr(self._ctl, name)


class _Fixed:
    """A controller that always asks for the same tau (zero: a boat left to the bias)."""

    def __init__(self, tau=(0.0, 0.0, 0.0)):
        self.tau = np.array(tau, dtype=float)
        self.s = 0.0
        self.reference = None
        self.calls: list = []

    def update(self, eta, nu, t, dt, b_hat=(0.0, 0.0, 0.0)):
        self.calls.append((np.array(eta, dtype=float), np.array(nu, dtype=float), float(t), float(dt),
                           np.array(b_hat, dtype=float)))
        return self.tau.copy()


def _controller(path_wps, psi0, h):
    from cse1.control.backstepping import ManeuveringController
    from cse1.guidance.bezier import BezierPath
    from cse1.physics.design_model import DesignModel
    from cse1.systems.pathfollow import PathFollowParams, speed_function

    P = PathFollowParams(dt=h, ramp_time=5.0)
    path = BezierPath.from_waypoints(path_wps, psi0, P.bezier)
    return ManeuveringController(path, speed_function(path, P), model=DesignModel.from_vessel(), gains=P.gains,
                                 s_max=path.s_max)


def _loop(ns, *, eta0, T, controller, bias=B_THESIS, sigma=SIGMA, seed=1, h=H, what=""):
    """The student's gnc_step in a loop on cse1's blocks; per step the truth, the observer, the returns."""
    from cse1.control.allocation import Allocator
    from cse1.navigation.observer import GNSSCompass, PassiveObserver
    from cse1.physics.sim import Simulator

    step = ns["gnc_step"]
    sensors = GNSSCompass(sigma[0], sigma[1], rate=1.0 / h, seed=seed)
    observer = PassiveObserver(eta0=eta0)
    rows = []
    with Simulator(dt=h) as sim:
        sim.reset(eta=eta0)
        allocator = Allocator(limits=sim.limits)
        B = sim.thrust_matrix
        tau_applied = np.zeros(3)
        for k in range(round(T / h)):
            t = k * h
            eta, nu = sim.eta, sim.nu
            pre = (observer.eta_hat.copy(), observer.nu_hat.copy(), observer.b_hat.copy())
            n_calls = len(controller.calls)
            where = f"gnc_step(...) at t = {t:.2f} s{what}"
            out = step(sensors, observer, controller, allocator, sim, t, h, tau_applied.copy(), np.array(bias, float))
            y, tau, u, tau_new = answers.parts(out, ("y", "tau", "u", "tau_applied"), where)
            at = f" at t = {t:.2f} s{what}"
            if y is not None:
                y = answers.array(y, (3,), f"gnc_step(...)[0] (y){at}")
            tau = answers.array(tau, (3,), f"gnc_step(...)[1] (tau){at}")
            u = answers.array(u, (5,), f"gnc_step(...)[2] (u){at}")
            tau_new = answers.array(tau_new, (3,), f"gnc_step(...)[3] (tau_applied){at}")
            assert abs(sim.time - (t + h)) < 1e-9, (
                f"{where}: the simulator's clock went from {t:.2f} s to {sim.time:.4f} s; one call of gnc_step must "
                f"advance the physics by exactly one step of h = {h:g} s (sim.step once)")
            reference = getattr(controller, "reference", None)
            rows.append({"t": t, "eta": eta, "nu": nu, "pre": pre,
                         "post": (observer.eta_hat.copy(), observer.nu_hat.copy(), observer.b_hat.copy()),
                         "calls": controller.calls[n_calls:], "y": y, "tau": tau, "u": u,
                         "tau_applied_in": tau_applied.copy(), "tau_applied": tau_new, "sim_u": sim.u,
                         "sim_tau": sim.tau, "B": B, "s": float(getattr(controller, "s", 0.0)),
                         "reference": None if reference is None else np.array(reference, dtype=float)})
            tau_applied = tau_new
        rows.append({"t": sim.time, "eta": sim.eta, "nu": sim.nu})
    return rows


# --------------------------------------------------------------------------------------------
# Exercise 1: one step of the inner loop
# --------------------------------------------------------------------------------------------

@graded(points=2, timeout=20.0, function="gnc_step",
        hint="measure -> observer.update(y, tau_applied, h) -> controller.update(observer.eta_hat, observer.nu_hat, t, h, "
             "observer.b_hat) -> allocator(tau) -> sim.step(tau=R(psi)^T b, u=a.u) once -> return (y, tau, a.u, "
             "sim.thrust_matrix @ sim.u); the observer needs the thrust of the last step, so pass on what you return")
def test_step_follows_the_path(ns):
    """Your step in a 40 s closed loop with the 6.5.1 noise and bias: the boat follows a hand-made path within the thrust."""
    ctl = _Recorder(_controller(WPS, 0.0, H))
    rows = _loop(ns, eta0=(0.0, 0.0, 0.0), T=40.0, controller=ctl, what=" (following a path)")
    steps = rows[:-1]
    for r in steps:
        assert len(r["calls"]) == 1, (
            f"at t = {r['t']:.2f} s gnc_step called controller.update {len(r['calls'])} times; once per step (each call "
            "advances the path parameter s)")
        u = r["u"]
        vsp = (math.hypot(u[0], u[1]), math.hypot(u[2], u[3]))
        assert max(vsp) <= VSP_MAX + 1e-6 and abs(u[4]) <= BT_MAX + 1e-6, (
            f"at t = {r['t']:.2f} s the returned u = {_fmt(u)} is beyond the thrusters (each VSP at most {VSP_MAX} N, "
            f"the BT {BT_MAX} N): return the allocator's commands a.u")
    t = np.array([r["t"] for r in steps])
    p = np.array([r["eta"][:2] for r in steps])
    p_d = np.array([r["reference"][:2] for r in steps])
    dev = np.hypot(*(p_d - p).T)
    est = np.hypot(*(np.array([r["post"][0][:2] for r in steps]) - p).T)
    k = int(np.argmax(dev))
    assert dev.mean() < 0.12 and dev.max() < 0.35, (
        f"the boat does not follow the path: |p_d - p| is {dev.mean():.3f} m on average and {dev.max():.3f} m at "
        f"t = {t[k]:.1f} s (a correct step gives about 0.06 m and 0.15 m here); the observer's position estimate is "
        f"{np.sqrt(np.mean(est ** 2)):.3f} m rms from the truth, b_hat ends at {_fmt(steps[-1]['post'][2])} "
        f"(b = {_fmt(B_THESIS)} in {{n}}). Check the order (measure, observer, controller, allocation, physics) and "
        "that the observer gets the thrust of the last step, with dt = h")
    s_end = steps[-1]["s"]
    assert s_end > 1.4, (f"after 40 s the path parameter is only s = {s_end:.2f} (a correct step gets past 1.6): pass "
                         "t and dt = h to controller.update")
    out = np.array([np.abs(r["tau"] - r["B"] @ r["sim_u"]).max() > 1e-6 for r in steps])
    idle = np.array([np.abs(r["sim_u"]).max() < 1e-12 and np.abs(r["tau"]).max() > 1e-3 for r in steps])
    assert idle.mean() <= 0.02, (
        f"in {100 * idle.mean():.0f} % of the steps the thrusters ran with u = 0 although the controller asked for a "
        "force: the controller's tau goes to the allocator, and its commands a.u to sim.step(u=...)")
    assert out.mean() <= 0.02, (
        f"in {100 * out.mean():.0f} % of the steps the thrusters did not give the tau the controller asked for (a correct "
        "step: none on this path). A controller fed noisy measurements instead of the observer's estimates asks for "
        "jumps no thruster can follow")


def _close(a, b, tol=1e-9) -> bool:
    return a.shape == b.shape and bool(np.all(np.abs(a - b) <= tol))


@graded(points=2, timeout=20.0, function="gnc_step",
        hint="the controller must be given observer.eta_hat, observer.nu_hat and observer.b_hat (update(eta_hat, nu_hat, "
             "t, h, b_hat)): not sim.eta / sim.nu (no one on board knows the truth), not the measurement y, and not "
             "without b_hat (then the controller cannot cancel the bias)")
def test_controller_sees_only_the_estimates(ns):
    """A recording stand-in for the controller: it must get the observer's eta_hat, nu_hat and b_hat, never the truth."""
    ctl = _Recorder(_controller(WPS, 0.0, H))
    rows = _loop(ns, eta0=(0.0, 0.0, 0.0), T=20.0, controller=ctl, what=" (following a path)")
    for r in rows[:-1]:
        assert len(r["calls"]) == 1, (f"at t = {r['t']:.2f} s gnc_step called controller.update {len(r['calls'])} "
                                      "times; once per step")
        eta, nu, t, dt, b_hat = r["calls"][0]
        at = f"at t = {r['t']:.2f} s"
        assert abs(dt - H) < 1e-12, f"{at} controller.update got dt = {dt:g}; the step is h = {H:g} s"
        assert abs(t - r["t"]) < 1e-9, f"{at} controller.update got t = {t:g}; pass the time t of this step"
        if any(_close(eta, eh) and _close(nu, nh) and _close(b_hat, bh) for eh, nh, bh in (r["post"], r["pre"])):
            continue                  # the observer's estimates, after (or before) this step's update
        if _close(eta, r["eta"]) or _close(nu, r["nu"]):
            raise AssertionError(
                f"{at} the controller was given the true pose or velocity (sim.eta = {_fmt(r['eta'])}, sim.nu = "
                f"{_fmt(r['nu'])}): on the boat only the observer's estimates are known, eta_hat = "
                f"{_fmt(r['post'][0])}, nu_hat = {_fmt(r['post'][1])}")
        if r["y"] is not None and _close(eta, r["y"]):
            raise AssertionError(
                f"{at} the controller was given the raw measurement y = {_fmt(r['y'])} as its pose: pass the "
                f"observer's filtered eta_hat = {_fmt(r['post'][0])} (and nu_hat: nothing measures the velocity)")
        states = [st for st in (r["post"], r["pre"]) if _close(eta, st[0]) and _close(nu, st[1])]
        if not states:
            raise AssertionError(
                f"{at} the controller was given eta = {_fmt(eta)}, nu = {_fmt(nu)}, which is neither the observer's "
                f"estimate (eta_hat = {_fmt(r['post'][0])}, nu_hat = {_fmt(r['post'][1])}) nor the truth")
        bh = states[0][2]
        extra = ""
        if np.allclose(b_hat, 0.0) and np.abs(bh).max() > 1e-6:
            extra = " (b_hat was left out: the controller then assumes no bias at all)"
        elif _close(b_hat, -bh):
            extra = " (its sign is flipped: pass b_hat as the observer has it, the law (B.7) subtracts R^T b_hat)"
        elif _close(b_hat, answers.to_body(bh, r["eta"][2]), 1e-6) or _close(b_hat, answers.to_body(bh, states[0][0][2]), 1e-6):
            extra = " (it was turned into {b}: pass b_hat in {n}, the controller rotates it itself)"
        raise AssertionError(f"{at} the controller was given b_hat = {_fmt(b_hat)}, the observer's is {_fmt(bh)}{extra}")


@graded(points=2, timeout=20.0, function="gnc_step",
        hint="Simulator.step(tau=...) takes its direct force in {b} (forward, starboard, yaw), the bias b is a force in {n} "
             "(North, East, yaw): tau_bias = R(psi)^T b with R(psi) = [[cos, -sin, 0], [sin, cos, 0], [0, 0, 1]] at the "
             "boat's heading psi = sim.eta[2]; heading East, a North-going force pushes to port (-Y)")
def test_bias_acts_in_the_NE_frame(ns):
    """No thrust, a North-going bias: heading North, East, South or West the boat drifts North; the force is R(psi)^T b."""
    for name, psi in (("North", 0.0), ("East", PI / 2), ("South", PI), ("West", -PI / 2)):
        bias = np.array([0.3, 0.0, 0.0])
        rows = _loop(ns, eta0=(0.0, 0.0, psi), T=8.0, controller=_Fixed(), bias=bias,
                     what=f" (no thrust, heading {name}, bias 0.3 N North)")
        d = rows[-1]["eta"][:2] - rows[0]["eta"][:2]
        bearing = math.degrees(math.atan2(d[1], d[0]))
        dist = math.hypot(*d)
        assert dist > 0.25 and abs(bearing) < 15.0, (
            f"heading {name} with no thrust and a bias of 0.3 N North, the boat should drift North (MuJoCo: about "
            f"0.5-0.8 m in 8 s), but it moved {dist:.2f} m towards {bearing:+.0f} deg (0 North, 90 East)"
            + ("; the bias force is missing" if dist < 0.05 else
               "; the bias was applied in the wrong frame: Simulator.step(tau=...) is in {b}, so pass R(psi)^T b"))
    # the force of each step, as the simulator accounts it: B_e u from the thrusters + the direct force
    for name, psi in (("East", PI / 2), ("West", -PI / 2), ("South-West", -2.4)):
        rows = _loop(ns, eta0=(1.0, 2.0, psi), T=2.0, controller=_Fixed(), bias=B_THESIS,
                     what=f" (no thrust, heading {name}, the thesis' bias)")
        for r in rows[:-1]:
            direct = r["sim_tau"] - r["B"] @ r["sim_u"]
            want = answers.to_body(B_THESIS, r["eta"][2])
            if np.abs(direct - want).max() > 0.02:
                extra = ""
                if np.allclose(direct, B_THESIS, atol=1e-6):
                    extra = " That is b itself, not rotated into {b}."
                elif np.allclose(direct, answers.to_ned(B_THESIS, r["eta"][2]), atol=0.02):
                    extra = " That is R(psi) b: the transpose R(psi)^T takes an {n} force into {b}."
                elif np.allclose(direct, -want, atol=0.02):
                    extra = " The sign is flipped: the bias pushes the boat, add it as it is."
                elif np.allclose(direct, 0.0):
                    extra = " No direct force at all: the bias was not applied."
                raise AssertionError(
                    f"heading {name} (psi = {r['eta'][2]:.3f} rad) at t = {r['t']:.2f} s the direct force on the boat was "
                    f"{_fmt(direct)} in {{b}}, but the bias b = {_fmt(B_THESIS)} in {{n}} is R(psi)^T b = {_fmt(want)} "
                    f"in {{b}}.{extra}")


@graded(points=1, timeout=20.0, function="gnc_step",
        hint="tau_applied is what the thrusters gave in this step, B_e u = sim.thrust_matrix @ sim.u (= a.tau_achieved): "
             "not the commanded tau (out of reach it is not what acted), not sim.tau (it contains the bias, which the "
             "observer must estimate, not be told), and not the tau_applied that came in")
def test_observer_is_told_the_thrust_the_thrusters_gave(ns):
    """A controller that asks for more than the thrusters have: u goes through the allocation, tau_applied = B_e u."""
    want_tau = np.array([3.0, 2.5, 0.4])           # 3 N of surge: the two VSPs give 2.06 N at most
    for name, psi in (("North", 0.0), ("East", PI / 2)):
        rows = _loop(ns, eta0=(0.0, 0.0, psi), T=2.0, controller=_Fixed(want_tau), bias=B_THESIS,
                     what=f" (a controller asking for tau = {_fmt(want_tau)}, heading {name})")
        for r in rows[:-1]:
            at = f"heading {name}, at t = {r['t']:.2f} s"
            assert np.allclose(r["tau"], want_tau, atol=1e-9), (
                f"{at} gnc_step returned tau = {_fmt(r['tau'])}, but the controller asked for {_fmt(want_tau)}: return "
                "the controller's tau")
            given = r["B"] @ r["sim_u"]
            direct = r["sim_tau"] - given
            assert np.abs(direct).max() < 1.0, (
                f"{at} a direct force of {_fmt(direct)} acted on the boat besides the thrusters; only the bias "
                f"({np.hypot(*B_THESIS[:2]):.2f} N) may: the controller's tau goes to the allocator, and its commands u to "
                "sim.step(u=...)")
            assert np.abs(given).max() > 1e-3, f"{at} the thrusters gave nothing: pass the allocator's a.u to sim.step"
            assert np.allclose(r["u"], r["sim_u"], atol=1e-6), (
                f"{at} gnc_step returned u = {_fmt(r['u'])}, but the thrusters ran with {_fmt(r['sim_u'])}: return the "
                "commands you gave to sim.step")
            if not np.allclose(r["tau_applied"], given, atol=1e-6):
                extra = ""
                if np.allclose(r["tau_applied"], want_tau, atol=1e-6):
                    extra = (" That is the commanded tau, which is out of reach: the observer must be told what acted, "
                             "B_e u.")
                elif np.allclose(r["tau_applied"], r["sim_tau"], atol=1e-6):
                    extra = (" That is sim.tau, the thrust plus the bias: the observer must not be told the bias (it "
                             "estimates b_hat from the measurements).")
                elif np.allclose(r["tau_applied"], r["tau_applied_in"], atol=1e-9):
                    extra = " That is the tau_applied that came in: return this step's thrust."
                raise AssertionError(f"{at} gnc_step returned tau_applied = {_fmt(r['tau_applied'])}, but the thrusters "
                                     f"gave B_e u = {_fmt(given)}.{extra}")


# --------------------------------------------------------------------------------------------
# Exercise 2: the deviation KPIs (6.5.2)
# --------------------------------------------------------------------------------------------

def _call_kpis(ns, p, p_d, following, what=""):
    p, p_d = np.array(p, dtype=float).reshape(-1, 2), np.array(p_d, dtype=float).reshape(-1, 2)
    following = np.array(following, dtype=bool).reshape(-1)
    args = (p.copy(), p_d.copy(), following.copy())
    res = ns["deviation_kpis"](*args)
    call = f"deviation_kpis(p, p_d, following){what}"
    for a, b in zip(args, (p, p_d, following)):
        assert np.array_equal(a, b, equal_nan=a.dtype.kind == "f"), f"{call} changed its input arrays; leave them as they are"
    mean, mx = answers.parts(res, ("mean", "max"), call)
    vals = []  # not answers.number: (nan, nan) is the right answer when no sample counts
    for v, name in ((mean, "mean"), (mx, "max")):
        try:
            x = float(np.asarray(v, dtype=float).reshape(()))
        except (TypeError, ValueError):
            raise AssertionError(f"{call} should return two numbers (mean, max); its {name} is {v!r}") from None
        vals.append(x)
    return vals[0], vals[1], call


def _truth_kpis(p, p_d, following):
    p, p_d = np.asarray(p, dtype=float), np.asarray(p_d, dtype=float)
    d = np.sqrt((p_d[:, 0] - p[:, 0]) ** 2 + (p_d[:, 1] - p[:, 1]) ** 2)
    use = np.asarray(following, dtype=bool) & np.isfinite(d)
    if not use.any():
        return math.nan, math.nan
    return float(d[use].sum() / use.sum()), float(d[use].max())


def _kpis_diagnose(got, p, p_d, following) -> str:
    p, p_d = np.asarray(p, dtype=float), np.asarray(p_d, dtype=float)
    f = np.asarray(following, dtype=bool)
    d = np.hypot(*(p_d - p).T)
    fin = np.isfinite(d)
    use = f & fin
    want = _truth_kpis(p, p_d, f)
    mean, mx = got

    def same(a, b):
        return math.isfinite(a) and math.isfinite(b) and abs(a - b) <= 1e-9 * max(1.0, abs(b))

    def over(x, mask):
        return (float(x[mask].mean()), float(x[mask].max())) if mask.any() else (math.nan, math.nan)

    if not use.any():
        return " No sample counts here: return (nan, nan), as GNCLog.kpis() does (a table then shows a dash)."
    if math.isnan(mean) or math.isnan(mx):
        return (" NaN although some samples count: samples with p_d NaN (no path yet) must be left out, e.g. with "
                "np.isfinite, before averaging.")
    l1 = np.abs(p_d - p).sum(axis=1)
    hypotheses = [
        ((want[1], want[0]), " The two are swapped: return (mean, max)."),
        ((want[1], want[1]), " The first value is the largest distance: (6.5.2a) is the average, (6.5.2b) the maximum."),
        (over(d, fin), " That counts the samples where no path is followed too: only those with following True count."),
        ((float(d[use].sum() / len(d)), want[1]),
         " The sum is divided by all the samples; divide by the number of samples that count (6.5.2a's N_dat)."),
        ((float(np.sqrt(np.mean(d[use] ** 2))), want[1]),
         " That is a root mean square: (6.5.2a) averages the distances |p_d - p| themselves."),
        (over(d ** 2, use), " Those are squared distances: |p_d - p| = sqrt(dx^2 + dy^2)."),
        (over(l1, use), " |p_d - p| is the Euclidean distance sqrt(dx^2 + dy^2), not |dx| + |dy|."),
        (over(np.abs(p_d - p)[:, 0], use), " Both components count: |p_d - p| = sqrt(dx^2 + dy^2)."),
    ]
    for (hm, hx), msg in hypotheses:
        differs = [(g, h) for g, h, w in ((mean, hm, want[0]), (mx, hx, want[1])) if not same(h, w)]
        if differs and all(same(g, h) for g, h in differs):
            return msg
    return " mean = sum of |p_d - p| over the samples that count / their number; max = the largest of them."


def _check_kpis(ns, p, p_d, following, want, what):
    mean, mx, call = _call_kpis(ns, p, p_d, following)
    for got, w, name in ((mean, want[0], "mean"), (mx, want[1], "max")):
        if math.isnan(w):
            ok = math.isnan(got)
        else:
            ok = math.isfinite(got) and abs(got - w) <= 1e-9 * max(1.0, abs(w))
        assert ok, (f"{call} with {what}: the {name} should be {w:.6g}, got (mean, max) = ({mean:.6g}, {mx:.6g})."
                    + _kpis_diagnose((mean, mx), p, p_d, following))


@graded(points=2, timeout=10.0, function="deviation_kpis",
        hint="d_k = sqrt((x_d - x)^2 + (y_d - y)^2) for each sample; keep the samples with following True and d_k finite; "
             "return (their mean, their max) as two floats")
def test_deviation_kpis_by_hand(ns):
    """Distances 0, 1 and 3; a 3-4-5 triangle; a mask; a sample before the first path (p_d NaN); one sample."""
    nan = math.nan
    cases = [
        ([[0, 0], [1, 1], [2, 0]], [[0, 0], [1, 0], [2, 3]], [True, True, True], (4 / 3, 3.0),
         "distances 0, 1 and 3, all followed"),
        ([[0, 0], [5, 5]], [[3, 4], [5, 5]], [True, True], (2.5, 5.0),
         "a 3-4-5 triangle (|p_d - p| = 5, not 7 or 25) and a sample on the path"),
        ([[0, 0], [0, 0], [0, 0], [0, 0]], [[1, 0], [0, 10], [0, -3], [100, 0]], [True, False, True, False], (2.0, 3.0),
         "distances 1, 10, 3, 100 of which only the 1st and 3rd are followed"),
        ([[0, 0], [1, 1], [2, 2]], [[nan, nan], [1, 3], [6, 2]], [True, True, True], (3.0, 4.0),
         "the first sample before any path (p_d NaN): only the distances 2 and 4 count"),
        ([[10, -4]], [[10.6, -4.8]], [True], (1.0, 1.0), "one sample, 1 m off"),
        ([[-3, 2], [4, -1], [0.5, 0.5]], [[-3, 2.2], [4.3, -1.4], [0.5, 0.5]], [True, True, False], (0.35, 0.5),
         "0.2 and 0.5 m off; the third sample is not followed"),
    ]
    for p, p_d, f, want, what in cases:
        _check_kpis(ns, p, p_d, f, want, what)


@graded(points=1, timeout=10.0, function="deviation_kpis",
        hint="if no sample counts (following all False, no samples at all, or p_d NaN wherever a path is followed) "
             "return (math.nan, math.nan); np.mean of an empty array warns and np.max raises, so test for it first")
def test_deviation_kpis_when_nothing_is_followed(ns):
    """No sample followed, no samples at all, a path that never came: (nan, nan), like GNCLog.kpis()."""
    nan = math.nan
    cases = [
        ([[0, 0], [1, 1]], [[1, 0], [0, 1]], [False, False], "following False everywhere (e.g. a run in DP mode)"),
        (np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0, bool), "no samples at all"),
        ([[0, 0], [1, 1]], [[nan, nan], [nan, nan]], [True, True], "following, but p_d NaN everywhere (no path yet)"),
    ]
    for p, p_d, f, what in cases:
        _check_kpis(ns, p, p_d, f, (nan, nan), what)


@graded(points=2, timeout=30.0, function="deviation_kpis",
        hint="for a GNCLog: deviation_kpis(log.eta[:, :2], log.eta_d[:, :2], log.mode == 'path') must give "
             "log.kpis()['mean_deviation'] and ['max_deviation']; and for any mask, the mean and max over the samples "
             "with following True and p_d finite")
def test_deviation_kpis_agree_with_a_run(ns):
    """A 20 s run of the 6.5 scenario (GNCLog.kpis()), the run with its start-up left out, and random arrays and masks."""
    from cse1.systems.gnc import run_gnc
    from cse1.systems.scenarios import load

    log = run_gnc(load("gnc_crossing").replace(h=0.05), T_max=20.0)
    k = log.kpis()
    p, p_d, f = log.eta[:, :2], log.eta_d[:, :2], np.asarray(log.mode == "path")
    _check_kpis(ns, p, p_d, f, (k["mean_deviation"], k["max_deviation"]),
                "the arrays of a 20 s GNC run of gnc_crossing (GNCLog.kpis())")
    later = f & (log.t >= 10.0)
    _check_kpis(ns, p, p_d, later, _truth_kpis(p, p_d, later), "the same run from t = 10 s on (the start-up left out)")
    rng = np.random.default_rng(909)
    for j in range(150):
        n = int(rng.integers(1, 60))
        p = rng.uniform(-20, 20, (n, 2))
        p_d = p + rng.normal(0.0, 10.0 ** rng.uniform(-3, 0), (n, 2))
        if j % 3 == 0:
            p_d[rng.random(n) < 0.2] = math.nan
        f = rng.random(n) < rng.uniform(0.2, 1.0)
        _check_kpis(ns, p, p_d, f, _truth_kpis(p, p_d, f), f"random arrays of {n} samples")
