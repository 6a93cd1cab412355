"""A simple surge-speed and heading autopilot, and waypoint following on the MuJoCo physics.

:class:`HeadingSpeedAutopilot` (gains :class:`AutopilotGains`) is the "simple heading/speed
autopilot" the early lessons need before the thesis' backstepping controller (5.3) and thrust
allocation (App. C): a PID on heading and a PI on surge speed, plus sway damping, turned into
thruster commands by a fixed split (the yaw moment as the couple of
:func:`cse1.physics.manoeuvres.thruster_command`, no net side force), scaled back to the thrust
limits. The hull is directionally unstable on a straight course, so the heading loop must be
stiff (the defaults are, tested). :func:`follow_waypoints` (log :class:`WaypointRun`) steers
along the segments with a lookahead law in the spirit of LOS (5.4.1)-(5.4.2), switching at the
circle of acceptance (5.4.3) (r = 0.5 m, Table 6.4.1) or when the waypoint is passed. Frames:
{n} x North, y East, psi from North towards East. Docs: ``docs/colregs.md`` (section 6).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from cse1.checks import Params, as_points
from cse1.errors import ParameterError
from cse1.physics.frames import wrap_angle
from cse1.physics.sim import SimResult, Simulator

__all__ = ["AutopilotGains", "HeadingSpeedAutopilot", "follow_waypoints", "WaypointRun", "wrap_angle"]


@dataclass(frozen=True)
class AutopilotGains(Params):
    """Gains of the heading PID and the surge-speed PI.

    Parameters
    ----------
    kp_psi : float  [N m / rad]
    ki_psi : float  [N m / (rad s)]
    kd_psi : float  [N m s / rad] (acts on the measured yaw rate r)
    kp_u : float    [N s / m]
    ki_u : float    [N / m]
    kp_v : float    [N s / m]
        Sway-velocity damping: a side force Y = -kp_v v with no yaw moment (BT and VSPs
        together). CSEI is fully actuated; without it the hull drifts sideways in turns
        (the large Y_r of Table A.2), so the course differs from the heading. 0 turns it off.
    """

    kp_psi: float = 3.0
    ki_psi: float = 0.05
    kd_psi: float = 6.0
    kp_u: float = 6.0
    ki_u: float = 1.5
    kp_v: float = 8.0

    def __post_init__(self) -> None:
        for name in ("kp_psi", "ki_psi", "kd_psi", "kp_u", "ki_u", "kp_v"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
                raise ParameterError(f"AutopilotGains.{name} must be a non-negative number, got {v!r}")


@dataclass
class HeadingSpeedAutopilot:
    """Heading PID + surge-speed PI for CSEI, returning thruster commands u_e.

    Parameters
    ----------
    sim : Simulator
        Gives the thrust matrix (moment arms) and the thrust limits.
    gains : AutopilotGains
    """

    sim: Simulator
    gains: AutopilotGains = field(default_factory=AutopilotGains)

    def __post_init__(self) -> None:
        B = self.sim.thrust_matrix
        self._arm = float(B[2, 4] - 0.5 * (B[2, 1] + B[2, 3]))  # N per unit couple force
        # pure side force: BT a Y, each VSP b Y sideways, a + 2 b = 1, no yaw moment
        l_bt, l_vsp = float(B[2, 4]), 0.5 * float(B[2, 1] + B[2, 3])
        self._sway_bt = -l_vsp / (l_bt - l_vsp)
        self._sway_vsp = 0.5 * (1.0 - self._sway_bt)
        self._i_psi = 0.0
        self._i_u = 0.0

    def reset(self) -> None:
        self._i_psi = self._i_u = 0.0

    def __call__(self, eta, nu, psi_d: float, u_d: float, dt: float) -> np.ndarray:
        """Thruster commands u_e [N] for a heading ``psi_d`` [rad] and surge speed ``u_d`` [m/s]."""
        g, lim = self.gains, self.sim.limits
        e_psi = float(wrap_angle(eta[2] - psi_d))
        e_u = float(nu[0] - u_d)
        N = -g.kp_psi * e_psi - g.ki_psi * self._i_psi - g.kd_psi * float(nu[2])
        X = -g.kp_u * e_u - g.ki_u * self._i_u
        Y = -g.kp_v * float(nu[1])
        # split into the couple F (BT +F, each VSP -F/2 sideways), VSP forward thrust X/2 each,
        # and the side force Y (BT a Y, each VSP b Y); the yaw couple has priority
        F = N / self._arm
        F = max(-lim.bt_max, min(lim.bt_max, F))
        if Y != 0.0:
            room_bt = lim.bt_max - abs(F)
            Y = max(-room_bt / self._sway_bt, min(room_bt / self._sway_bt, Y))
        bt = F + self._sway_bt * Y
        half_side = 0.5 * F - self._sway_vsp * Y  # each VSP's side force is -half_side
        if abs(half_side) > lim.vsp_max:
            half_side = math.copysign(lim.vsp_max, half_side)
        x_room = math.sqrt(max(lim.vsp_max**2 - half_side**2, 0.0))
        x_half = max(-x_room, min(x_room, 0.5 * X))
        saturated_yaw = abs(F * self._arm - N) > 1e-12
        saturated_u = abs(2 * x_half - X) > 1e-12
        # integrate only while not saturated (anti wind-up)
        if not saturated_yaw:
            self._i_psi += e_psi * dt
        if not saturated_u:
            self._i_u += e_u * dt
        return np.array([x_half, -half_side, x_half, -half_side, bt])


@dataclass
class WaypointRun:
    """Result of :func:`follow_waypoints`: the run, which waypoints were reached and when."""

    result: SimResult
    waypoints: np.ndarray
    reached: list[float]  # times at which each waypoint was reached [s]
    finished: bool


def follow_waypoints(
    sim: Simulator,
    waypoints: ArrayLike,
    speed: float = 0.2,
    acceptance: float = 0.5,
    T_max: float = 600.0,
    gains: AutopilotGains | None = None,
    progress: bool = False,
    lookahead: float = 3.0,
) -> WaypointRun:
    """Drive the simulator from its current state through ``waypoints`` (N, 2) [m] in {n}.

    Steers along the straight segments between waypoints with lookahead steering (the heading
    points at a spot ``lookahead`` [m] ahead on the segment, cf. (5.4.1)–(5.4.2); the first
    segment starts at the boat's position). A waypoint counts as reached inside the circle of
    acceptance (5.4.3) of radius ``acceptance`` [m], or once the boat is past it along its
    segment (so a boat that misses the circle does not orbit it). The speed is reduced while
    the heading is far from the desired one. Stops at the last waypoint or after ``T_max`` s.
    """
    wps = as_points(waypoints, "waypoints")
    for name, v in (("speed", speed), ("acceptance", acceptance), ("T_max", T_max), ("lookahead", lookahead)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise ParameterError(f"{name} must be positive, got {v!r}")
    if not isinstance(sim, Simulator):
        raise ParameterError(f"sim must be a cse1.Simulator, got {type(sim).__name__}")
    ap = HeadingSpeedAutopilot(sim, gains or AutopilotGains())
    k = 0
    # skip waypoints the boat is already at (e.g. the start position)
    while k < len(wps) and np.hypot(*(wps[k] - sim.eta[:2])) < acceptance:
        k += 1
    reached: list[float] = [sim.time] * k
    origin = sim.eta[:2].copy()
    state = {"k": k, "from": origin}

    def u_fn(t, eta, nu):
        kk = state["k"]
        while kk < len(wps):
            p0 = state["from"]
            p1 = wps[kk]
            dx, dy = p1[0] - p0[0], p1[1] - p0[1]
            seg = math.hypot(dx, dy)
            along = ((eta[0] - p0[0]) * dx + (eta[1] - p0[1]) * dy) / seg if seg > 1e-9 else 0.0
            # reached: inside the circle of acceptance (5.4.3), or past the waypoint along the
            # segment (so a boat that misses the circle does not orbit it)
            if math.hypot(p1[0] - eta[0], p1[1] - eta[1]) < acceptance or along >= seg:
                reached.append(t)
                state["from"] = p1
                kk += 1
            else:
                break
        state["k"] = kk
        if kk >= len(wps):
            return ap(eta, nu, eta[2], 0.0, sim.dt)
        p0, p1 = state["from"], wps[kk]
        alpha = math.atan2(p1[1] - p0[1], p1[0] - p0[0])  # path-tangential angle (NE: atan2(dy_E, dx_N))
        e = -(eta[0] - p0[0]) * math.sin(alpha) + (eta[1] - p0[1]) * math.cos(alpha)  # cross-track
        psi_d = alpha + math.atan(-e / lookahead)  # lookahead steering, cf. (5.4.1)-(5.4.2)
        err = float(wrap_angle(psi_d - eta[2]))
        u_d = speed * max(0.25, math.cos(err))  # slow down while turning onto the segment
        return ap(eta, nu, psi_d, u_d, sim.dt)

    # run in chunks so that the run stops soon after the last waypoint
    parts = []
    t_end = sim.time + T_max
    while sim.time < t_end - 1e-9 and state["k"] < len(wps):
        parts.append(sim.run(u_fn=u_fn, T=min(5.0, t_end - sim.time), progress=False))
        if progress:
            print(f"\r  following waypoints: {state['k']}/{len(wps)} reached, t = {sim.time:6.1f} s", end="")
    if progress:
        print()
    if not parts:
        parts.append(sim.run(T=0.0))
    res = SimResult(
        t=np.concatenate([p.t[:-1] for p in parts[:-1]] + [parts[-1].t]),
        eta=np.concatenate([p.eta[:-1] for p in parts[:-1]] + [parts[-1].eta]),
        nu=np.concatenate([p.nu[:-1] for p in parts[:-1]] + [parts[-1].nu]),
        tau=np.concatenate([p.tau[:-1] for p in parts[:-1]] + [parts[-1].tau]),
        u=np.concatenate([p.u[:-1] for p in parts[:-1]] + [parts[-1].u]),
    )
    return WaypointRun(result=res, waypoints=wps, reached=reached, finished=state["k"] >= len(wps))
