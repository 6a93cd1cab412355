"""The water on CSEI's hull: the hydrodynamic passive-force callback of the simulator.

:func:`make_hydro_handler` builds the ``mjcb_passive`` body that makes MuJoCo's rigid body move
by (3.1.5) with App. A, exact added mass included, in still water or a current (3.1.2);
:func:`make_tau_handler` applies a direct body force alone; :class:`Installed` holds the
process-global callback only while a simulator steps, under :data:`LOCK`, and puts back the
one it displaced. Used by :class:`cse1.physics.sim.Simulator`; how and why: ``docs/physics.md``.
"""

from __future__ import annotations

import math
import threading
from typing import Callable

import mujoco
import numpy as np

from cse1.physics.current import Current
from cse1.physics.vessel import VesselParams, mass_matrix

__all__ = ["LOCK", "Installed", "hand_over", "make_hydro_handler", "make_tau_handler"]

# --------------------------------------------------------------------------------------------
# the process-global passive callback, held only while a simulator steps
# --------------------------------------------------------------------------------------------

#: Serialises the install-step-restore sections of all simulators (the callback is global).
LOCK = threading.RLock()


class Installed:
    """Context manager: ``mjcb_passive`` = ``handler`` inside, the previous callback after."""

    __slots__ = ("chain", "entered", "handler", "previous")

    def __init__(self, handler, chain: list) -> None:
        self.handler = handler
        self.chain = chain  # the handler hands foreign MjData over to chain[0]
        self.previous = None
        self.entered = False

    def __enter__(self):
        LOCK.acquire()
        try:
            self.previous = mujoco.get_mjcb_passive()
            self.chain[0] = self.previous
            mujoco.set_mjcb_passive(self.handler)
            self.entered = True
        except BaseException:
            LOCK.release()
            raise
        return self

    def __exit__(self, *exc) -> None:
        try:
            mujoco.set_mjcb_passive(self.previous)
        finally:
            self.previous = None
            self.chain[0] = None
            self.entered = False
            LOCK.release()

    def swap(self, handler) -> None:
        """Use ``handler`` from now on (at once if installed: inside a ``with`` block)."""
        with LOCK:
            self.handler = handler
            if self.entered:
                mujoco.set_mjcb_passive(handler)


def hand_over(chain: list, m, d) -> None:
    """Serve an ``MjData`` that is not the simulator's with the callback it displaced."""
    prev = chain[0]
    if prev is not None:
        prev(m, d)


def make_hydro_handler(
    qpos: np.ndarray,
    qvel: np.ndarray,
    ctrl: np.ndarray,
    qfrc_applied: np.ndarray,
    qfrc_passive: np.ndarray,
    xfrc_hull: np.ndarray,
    xipos_hull: np.ndarray,
    xpos_hull: np.ndarray,
    dofs: tuple[int, int, int],
    act_ids: tuple[int, ...],
    b_e: np.ndarray,
    clamp: np.ndarray,
    tau_user: list,
    p: VesselParams,
    address: int,
    chain: list,
    current: Current | None = None,
) -> Callable[[object, object], None]:
    """Build the per-simulator callback body: scalar maths on precomputed constants.

    It reads only views of the simulator's own ``MjData`` (captured here, so no lookup or
    allocation beyond a few small lists happens in the hot path) and adds R(psi) tau_h to
    ``qfrc_passive`` (docs/physics.md). Called for any other ``MjData`` (a
    thread stepping another model meanwhile), it hands over to the callback it displaced.

    In a current (docs/physics.md, "Ocean currents") the maths runs on the relative velocity
    nu_r = nu - nu_c: it solves (2) of docs/physics.md for nu_r_dot* and adds
    tau_h = tau - M_A nu_r_dot* - C_A(nu_r) nu_r - D(nu_r) nu_r. A varying current is evaluated
    at ``d.time``, which MuJoCo's RK4 sets to each stage's time (t, t + h/2, t + h/2, t + h).
    Without one (None, or speed 0) nu_c = 0 and every operation reduces to the one of (3.1.5)
    (x - 0.0 = x), so the physics is bit-for-bit that of still water.
    """
    ix, iy, ipsi = dofs
    M = mass_matrix(p)
    Minv = np.linalg.inv(M)
    m11 = float(M[0, 0])
    i11 = 1.0 / m11
    i22, i23, i32, i33 = (float(Minv[1, 1]), float(Minv[1, 2]), float(Minv[2, 1]), float(Minv[2, 2]))
    a11, a22, a23, a32, a33 = -p.X_udot, -p.Y_vdot, -p.Y_rdot, -p.N_vdot, -p.N_rdot
    m22 = float(M[1, 1])
    m23 = float(M[1, 2])
    Xud, Yvd, Yrd = p.X_udot, p.Y_vdot, p.Y_rdot
    # M_RB of (A.1), for the force M_RB R^T dv_c^n/dt of a current that varies in {n}
    mass, mxg = p.m, p.m * p.x_g
    Xu, Xuu, Xuuu = p.X_u, p.X_uu, p.X_uuu
    Yv, Yvv, Yrv, Yvvv = p.Y_v, p.Y_vv, p.Y_rv, p.Y_vvv
    Yr, Yvr, Yrr, Yrrr = p.Y_r, p.Y_vr, p.Y_rr, p.Y_rrr
    Nv, Nvv, Nrv, Nvvv = p.N_v, p.N_vv, p.N_rv, p.N_vvv
    Nr, Nvr, Nrr, Nrrr = p.N_r, p.N_vr, p.N_rr, p.N_rrr
    bX = [float(x) for x in b_e[0]]
    bY = [float(x) for x in b_e[1]]
    bN = [float(x) for x in b_e[2]]
    lo = [float(x) for x in clamp[:, 0]]
    hi = [float(x) for x in clamp[:, 1]]
    acts = tuple(zip(act_ids, bX, bY, bN, lo, hi))
    cos, sin, fabs = math.cos, math.sin, math.fabs
    if current is None or current.is_zero:
        varying, sample, cvn, cve = False, None, 0.0, 0.0
    else:
        varying = current.varying
        sample = current.sample
        cvn, cve, _, _ = current.sample(0.0)

    def handler(m, d) -> None:
        if d._address != address:
            return hand_over(chain, m, d)
        psi = qpos[ipsi]
        c = cos(psi)
        s = sin(psi)
        qv = qvel.tolist()
        xd = qv[ix]
        yd = qv[iy]
        r = qv[ipsi]
        u = c * xd + s * yd
        v = -s * xd + c * yd
        # the current in {b} (3.1.2); "+ 0.0" turns a -0.0 into 0.0 so that u - uc is u exactly
        if varying:
            vn, ve, an, ae = sample(d.time)
        else:
            vn, ve = cvn, cve
        uc = c * vn + s * ve + 0.0
        vc = -s * vn + c * ve + 0.0
        ur = u - uc
        vr = v - vc
        tX, tY, tN = tau_user
        X, Y, N = tX, tY, tN
        cl = ctrl.tolist()
        for k, fx, fy, fn, lo_k, hi_k in acts:
            f = cl[k]
            if f < lo_k:
                f = lo_k
            elif f > hi_k:
                f = hi_k
            if f:
                X += fx * f
                Y += fy * f
                N += fn * f
        qa = qfrc_applied.tolist()
        ax, ay = qa[ix], qa[iy]
        if ax or ay:
            X += c * ax + s * ay
            Y += -s * ax + c * ay
        N += qa[ipsi]
        xf = xfrc_hull.tolist()
        if xf[0] or xf[1] or xf[5]:
            fn_, fe = xf[0], -xf[1]
            ci, co = xipos_hull.tolist(), xpos_hull.tolist()
            rn, re = ci[0] - co[0], co[1] - ci[1]
            X += c * fn_ + s * fe
            Y += -s * fn_ + c * fe
            N += -xf[5] + rn * fe - re * fn_
        # D(nu_r) nu_r, (A.3)-(A.4)
        au = fabs(ur)
        av = fabs(vr)
        ar = fabs(r)
        d11 = -Xu - Xuu * au - Xuuu * ur * ur
        d22 = -Yv - Yvv * av - Yrv * ar - Yvvv * vr * vr
        d23 = -Yr - Yvr * av - Yrr * ar - Yrrr * r * r
        d32 = -Nv - Nvv * av - Nrv * ar - Nvvv * vr * vr
        d33 = -Nr - Nvr * av - Nrr * ar - Nrrr * r * r
        Du = d11 * ur
        Dv = d22 * vr + d23 * r
        Dr = d32 * vr + d33 * r
        # C(nu_r) nu_r, (A.2)
        c13 = -(m23 * r + m22 * vr)
        c23 = m11 * ur
        Cu = c13 * r
        Cv = c23 * r
        Cr = -c13 * ur - c23 * vr
        # relative acceleration from (2): M nu_r_dot = tau - M_RB R^T dv_c/dt - C(nu_r) nu_r - D(nu_r) nu_r
        n1 = X - Cu - Du
        n2 = Y - Cv - Dv
        n3 = N - Cr - Dr
        if varying:
            fa = c * an + s * ae + 0.0  # R^T dv_c^n/dt in {b}
            fb = -s * an + c * ae + 0.0
            n1 -= mass * fa
            n2 -= mass * fb
            n3 -= mxg * fb
        ud = i11 * n1
        vd = i22 * n2 + i23 * n3
        rd = i32 * n2 + i33 * n3
        # C_A(nu_r) nu_r
        c13a = Yrd * r + Yvd * vr
        c23a = -Xud * ur
        CAu = c13a * r
        CAv = c23a * r
        CAr = -c13a * ur - c23a * vr
        # tau_h = tau - M_A nu_r_dot - C_A(nu_r) nu_r - D(nu_r) nu_r in {b}, then R(psi) (.)
        hx = tX - a11 * ud - CAu - Du
        hy = tY - (a22 * vd + a23 * rd) - CAv - Dv
        hn = tN - (a32 * vd + a33 * rd) - CAr - Dr
        qfrc_passive[ix] += c * hx - s * hy
        qfrc_passive[iy] += s * hx + c * hy
        qfrc_passive[ipsi] += hn

    return handler


def make_tau_handler(qpos, qfrc_passive, dofs, tau_user: list, address: int, chain: list):
    """Callback of a simulator without hydrodynamics: only R(psi) tau, tau held in {b}."""
    ix, iy, ipsi = dofs
    cos, sin = math.cos, math.sin

    def handler(m, d) -> None:
        if d._address != address:
            return hand_over(chain, m, d)
        psi = qpos[ipsi]
        c, s = cos(psi), sin(psi)
        X, Y, N = tau_user
        qfrc_passive[ix] += c * X - s * Y
        qfrc_passive[iy] += s * X + c * Y
        qfrc_passive[ipsi] += N

    return handler
