"""The full GNC loop on the MuJoCo physics (thesis 2.2, 6.5).

One way, each block at its own rate::

    world (TS) -> planner (BINN, COLREGs regions, hybrid A*; every update_interval)
               -> Bézier path (rebuilt when the planner replans)
               -> backstepping on the observer's estimates (100 Hz)
               -> allocation -> MuJoCo thrusters (+ the bias and a current, if any)
               -> GNSS/compass measurements -> passive observer -> (back to the controller
                  and the planner)

The controller sees only the observer's estimates (eta_hat, nu_hat, b_hat); the planner sees
eta_hat and the TS. Modes of the planner (:mod:`cse1.planner`): "path" follows the Bézier path
through the plan's remaining WPs; "dp" holds the boat on its path (v_d = 0: the update law
stops s at the closest point and the controller holds it there); "evade" follows a straight
path along the evasion heading; "done" holds position at the target.

Status: a first version (the autonomous-boat issue): the loop, its log and the KPIs; the report
command, current disturbances and the lessons come next.
"""

from __future__ import annotations

import math
import sys
import time as _time
from dataclasses import dataclass, field

import numpy as np

from . import checks
from .allocation import Allocator
from .backstepping import BacksteppingGains, DesignModel, ManeuveringController
from .bezier import BezierParams, BezierPath
from .colregs import ColregsParams
from .errors import Cse1Error, ParameterError
from .observer import GNSSCompass, ObserverGains, PassiveObserver
from .pathfollow import PathFollowParams, speed_function
from .planner import PlannerParams, RecedingHorizonPlanner

__all__ = ["GNCParams", "GNCLog", "run_gnc"]


@dataclass(frozen=True)
class GNCParams:
    """Settings of :func:`run_gnc` (defaults: the thesis' 6.5 set-up where it gives one).

    Parameters
    ----------
    bias : (3,), default (0.3, 0.1, 0.02)  [N, N, N m] in {n}
        Constant bias force on the boat (3.2.1; 6.5.1).
    sigma_position, sigma_heading : float
        Measurement noise (6.5.1: 0.2 m, 0.5 deg).
    measurement_rate : float, default 100  [Hz]
    update_interval : float, default 0.5  [s]
        Planner period.
    follow : PathFollowParams
        Speed, ramp, gains and path-generator settings.
    observer : ObserverGains
    planner : PlannerParams or None
        Default: from the scenario (speed, acceptance, detection radius).
    """

    bias: tuple = (0.3, 0.1, 0.02)
    sigma_position: float = 0.2
    sigma_heading: float = math.radians(0.5)
    measurement_rate: float = 100.0
    update_interval: float = 0.5
    follow: PathFollowParams = field(default_factory=PathFollowParams)
    observer: ObserverGains = field(default_factory=ObserverGains)
    planner: PlannerParams | None = None

    def __post_init__(self) -> None:
        b = np.asarray(self.bias, dtype=float)
        if b.shape != (3,) or not np.all(np.isfinite(b)):
            raise ParameterError(f"GNCParams.bias must be 3 finite numbers, got {self.bias!r}")
        object.__setattr__(self, "bias", tuple(float(v) for v in b))
        object.__setattr__(self, "update_interval", checks.positive(self.update_interval, "update_interval", "s"))


@dataclass(frozen=True, eq=False)
class GNCLog:
    """A GNC run: true and estimated states, references, commands, modes, and KPIs."""

    scenario: object
    t: np.ndarray
    eta: np.ndarray
    nu: np.ndarray
    eta_hat: np.ndarray
    nu_hat: np.ndarray
    b_hat: np.ndarray
    p_d: np.ndarray
    tau: np.ndarray
    tau_achieved: np.ndarray
    u: np.ndarray
    mode: np.ndarray
    ts: np.ndarray
    rules: np.ndarray
    paths: tuple
    reached: bool
    wall_time: float
    block_time: dict
    scenario_bias: tuple = (0.3, 0.1, 0.02)

    def kpis(self) -> dict:
        """Deviation (6.5.2) from the desired position, observer errors, thruster use, CPA."""
        follow = self.mode == "path"
        dev = np.hypot(*(self.eta[:, :2] - self.p_d).T)
        e_eta = np.hypot(*(self.eta[:, :2] - self.eta_hat[:, :2]).T)
        b = np.asarray(self.scenario_bias)
        d_ts = (np.hypot(self.ts[:, :, 0] - self.eta[:, None, 0], self.ts[:, :, 1] - self.eta[:, None, 1])
                if self.ts.size else np.zeros((len(self.t), 0)))
        return {
            "reached": bool(self.reached),
            "time": float(self.t[-1]),
            "mean_deviation": float(dev[follow].mean()) if follow.any() else math.nan,
            "max_deviation": float(dev[follow].max()) if follow.any() else math.nan,
            "observer_position_error_mean": float(e_eta[len(e_eta) // 4:].mean()),
            "bias_error_final": float(np.linalg.norm(self.b_hat[-1, :2] - b[:2])),
            "infeasible_fraction": float(np.mean(np.any(np.abs(self.tau - self.tau_achieved) > 1e-6, axis=1))),
            "min_distance": [float(v) for v in d_ts.min(axis=0)] if d_ts.size else [],
            "replans": len(self.paths),
            "wall_time": float(self.wall_time),
        }


def run_gnc(scenario, *, params: GNCParams | None = None, seed: int | None = None, T_max: float | None = None,
            progress: bool = False) -> GNCLog:
    """Run a scenario with the full GNC loop on MuJoCo (see the module docstring)."""
    from .scenarios import Scenario, load
    from .sim import Simulator

    wall0 = _time.perf_counter()
    if isinstance(scenario, str):
        scenario = load(scenario)
    if not isinstance(scenario, Scenario):
        raise ParameterError(f"scenario must be a Scenario or a name, got {type(scenario).__name__}")
    G = GNCParams() if params is None else params
    if seed is not None:
        scenario = scenario.replace(seed=seed)
    F = G.follow
    h = F.dt
    # the planner forwards every remaining WP: the path generator uses them all (bisector
    # headings need the WP after next, Fig. 7.2.1)
    planner_params = G.planner or PlannerParams(speed=scenario.speed, acceptance=scenario.acceptance, forward=10_000,
                                                colregs=ColregsParams(detection_radius=scenario.detection_radius))
    world = scenario.world()
    rhp = RecedingHorizonPlanner(scenario.obstacles, scenario.cell, scenario.goal, planner_params)
    sim = Simulator(dt=h)
    sim.reset(eta=scenario.start)
    alloc = Allocator(limits=sim.limits, params=F.allocation)
    sens = GNSSCompass(G.sigma_position, G.sigma_heading, G.measurement_rate, seed=scenario.seed)
    obs = PassiveObserver(gains=G.observer, eta0=scenario.start)
    bias = np.array(G.bias)
    model = DesignModel.from_vessel(U=F.design_speed)
    T_end = scenario.T_max if T_max is None else checks.positive(T_max, "T_max", "s")
    every = max(1, round(G.update_interval / h))
    n_max = int(math.ceil(T_end / h)) + 1
    n_ts = len(scenario.ships)
    logs = {k: [] for k in ("t", "eta", "nu", "eta_hat", "nu_hat", "b_hat", "p_d", "tau", "tau_a", "u", "mode", "ts",
                            "rules")}
    paths = []
    ctl = None
    out = None
    tau_applied = np.zeros(3)
    times = {"planner": 0.0, "generator": 0.0, "controller": 0.0, "allocation": 0.0, "physics": 0.0, "observer": 0.0}

    def new_controller(path: BezierPath, speed_fn, s0=0.0):
        return ManeuveringController(path, speed_fn, model=model, gains=F.gains, s0=s0, s_max=path.s_max)

    def hold_speed(s, t):
        return 0.0, 0.0, 0.0

    t_start_path = 0.0
    reached = False
    ctl_mode = ""  # what the current controller was built for: "path", "evade" or "dp"
    try:
        for k in range(n_max):
            t = k * h
            eta, nu = sim.eta, sim.nu
            c0 = _time.perf_counter()
            y = sens.measure(t, eta)
            obs.update(y, tau_applied, h)
            eh, nh, bh = obs.eta_hat.copy(), obs.nu_hat.copy(), obs.b_hat.copy()
            c1 = _time.perf_counter()
            times["observer"] += c1 - c0
            ships = world.target_ships()
            if k % every == 0:
                c, s_ = math.cos(eh[2]), math.sin(eh[2])
                v_ne = (c * nh[0] - s_ * nh[1], s_ * nh[0] + c * nh[1])
                out = rhp.update(t, eh, v_ne, ships, world.velocities())
                times["planner"] += _time.perf_counter() - c1
                c2 = _time.perf_counter()
                if out.mode == "path" and (ctl is None or out.replanned and "kept" not in out.reason
                                           or ctl_mode != "path"):
                    wps = np.vstack([eh[:2][None, :], out.waypoints])
                    try:
                        path = BezierPath.from_waypoints(wps, float(eh[2]), F.bezier, on_infeasible="relax")
                    except Cse1Error:  # degenerate (e.g. a WP on top of the boat): keep the old path
                        path = None
                    if path is not None:
                        t_start_path = t
                        Fp = PathFollowParams(speed=F.speed, ramp_time=0.0 if paths else F.ramp_time, dt=h,
                                              gains=F.gains, bezier=F.bezier, allocation=F.allocation,
                                              arrival=F.arrival)
                        ctl = new_controller(path, speed_function(path, Fp))
                        ctl_mode = "path"
                        paths.append((t, path))
                elif out.mode == "evade" and out.heading is not None and ctl_mode != "evade":
                    p0 = eh[:2]
                    p1 = p0 + 6.0 * np.array([math.cos(out.heading), math.sin(out.heading)])
                    path = BezierPath.from_waypoints(np.vstack([p0, p1]), float(eh[2]), F.bezier, on_infeasible="relax")
                    Fp = PathFollowParams(speed=F.speed, ramp_time=0.0, dt=h, gains=F.gains, bezier=F.bezier,
                                          allocation=F.allocation, arrival=1.0)
                    ctl = new_controller(path, speed_function(path, Fp))
                    ctl_mode = "evade"
                    paths.append((t, path))
                elif out.mode in ("dp", "done") and ctl is not None and ctl_mode != "dp":
                    ctl = new_controller(ctl.path, hold_speed, s0=ctl.s)
                    ctl_mode = "dp"
                times["generator"] += _time.perf_counter() - c2
            if out.mode == "done":
                reached = True
            c3 = _time.perf_counter()
            if ctl is None:
                tau = np.zeros(3)
            else:
                tau = ctl.update(eh, nh, t - t_start_path, h, bh)
            c4 = _time.perf_counter()
            a = alloc(tau)
            c5 = _time.perf_counter()
            times["controller"] += c4 - c3
            times["allocation"] += c5 - c4
            p_d = ctl.path.eta_d(ctl.s)[:2] if ctl is not None else eta[:2]
            for key, v in (("t", t), ("eta", eta), ("nu", nu), ("eta_hat", eh), ("nu_hat", nh), ("b_hat", bh),
                           ("p_d", p_d), ("tau", tau), ("tau_a", a.tau_achieved), ("u", a.u), ("mode", out.mode),
                           ("ts", [(s.x, s.y, s.psi) for s in ships]),
                           ("rules", [r.value for r in out.rules] if out.rules else ["none"] * n_ts)):
                logs[key].append(v)
            if reached:
                break
            cb, sb = math.cos(eta[2]), math.sin(eta[2])
            tau_bias = np.array([cb * bias[0] + sb * bias[1], -sb * bias[0] + cb * bias[1], bias[2]])
            sim.step(tau=tau_bias, u=a.u)
            tau_applied = sim.thrust_matrix @ a.u
            world.step(h)
            times["physics"] += _time.perf_counter() - c5
            if progress and k % 2000 == 0:
                print(f"\r  GNC {scenario.name}: t = {t:6.1f} s, mode {out.mode:5s}, paths {len(paths)}",
                      end="", file=sys.stderr, flush=True)
    finally:
        sim.close()
    if progress:
        print(file=sys.stderr)
    n = len(logs["t"])
    arr = {k: np.array(v) for k, v in logs.items()}
    return GNCLog(
        scenario=scenario, t=arr["t"], eta=arr["eta"], nu=arr["nu"], eta_hat=arr["eta_hat"], nu_hat=arr["nu_hat"],
        b_hat=arr["b_hat"], p_d=arr["p_d"], tau=arr["tau"], tau_achieved=arr["tau_a"], u=arr["u"],
        mode=arr["mode"].astype(str), ts=arr["ts"].reshape(n, n_ts, 3), rules=arr["rules"].astype(str).reshape(n, n_ts),
        paths=tuple(paths), reached=reached, wall_time=_time.perf_counter() - wall0,
        block_time={k: v / max(n, 1) for k, v in times.items()}, scenario_bias=G.bias,
    )
