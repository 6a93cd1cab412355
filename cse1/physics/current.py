"""Ocean current: an irrotational surface current, constant or slowly varying (thesis 3.1.1).

The thesis brings currents in through the relative velocity nu_r = nu - nu_c (3.1.2), with an
irrotational current nu_c = [u_c, v_c, 0]^T in {b}. :class:`Current` gives it in {n} by its speed
V_c [m/s] and the direction beta_c [rad] it flows *towards*, from North towards East (0: the
water moves North, pi/2: East): v_c^n = V_c [cos beta_c, sin beta_c]^T, and
nu_c = R(psi)^T [v_c^n; 0] (A.5) (:meth:`Current.velocity_ne`, :meth:`Current.velocity_body`).
By default constant; with a standard deviation on the speed or the direction each is a seeded,
bounded first-order Gauss-Markov process (Fossen 2021, ch. 10), sampled exactly on a grid and
joined by a monotone C^1 cubic, so it can be evaluated at any t >= 0 (MuJoCo's RK4 stages
included) and is the same for the same fields in whatever order times are asked for. Frames:
{n} x North, y East; {b} x forward, y starboard; SI units, radians; t = 0 at
:meth:`cse1.Simulator.reset`. The model and the process: ``docs/current.md``.
"""

from __future__ import annotations

import math
import threading
from array import array
from dataclasses import dataclass, field

import numpy as np

from cse1.errors import NonFiniteParameterError, ParameterError

__all__ = ["MAX_CURRENT_SPEED", "MAX_GRID_NODES", "Current"]

#: Largest current speed accepted [m/s]: far beyond any model-basin current for a 1 m boat.
MAX_CURRENT_SPEED = 10.0

#: Most grid nodes a slowly varying current generates (32 bytes a node: at most 64 MB; 11.5 days
#: of simulated time at the default grid step of 0.5 s).
MAX_GRID_NODES = 2_000_000

#: Nodes generated per block (the random stream is drawn in blocks of this size).
_BLOCK = 1024


def _real(name: str, value, *, unit: str) -> float:
    """``value`` as a float (infinities allowed, NaN not), or raise naming ``Current.<name>``."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ParameterError(f"Current.{name} must be a real number [{unit}], got {value!r}")
    x = float(value)
    if math.isnan(x):
        raise NonFiniteParameterError(f"Current.{name} must not be NaN, got {value!r}")
    return x


def _bounds(name: str, value, *, unit: str) -> tuple[float, float]:
    """``value`` as (low, high) with low <= high (infinite ends allowed), or raise."""
    try:
        lo, hi = value
    except (TypeError, ValueError):
        raise ParameterError(f"Current.{name} must be a pair (low, high) [{unit}], got {value!r}") from None
    lo = _real(f"{name}[0]", lo, unit=unit)
    hi = _real(f"{name}[1]", hi, unit=unit)
    if lo > hi:
        raise ParameterError(f"Current.{name} must have low <= high, got {value!r}")
    return lo, hi


@dataclass(frozen=True)
class Current:
    """Irrotational surface current in {n}: speed V_c and direction beta_c (thesis (3.1.2)).

    Parameters
    ----------
    speed : float
        V_c [m/s], >= 0: the speed of a constant current, or the mean speed of a slowly
        varying one. Default 0: no current.
    direction : float
        beta_c [rad]: the direction the water flows *towards*, from North towards East
        (0 = towards North, pi/2 = towards East), or its mean. Any finite angle.
    speed_std : float
        sigma_V [m/s], >= 0: stationary standard deviation of the speed's Gauss-Markov
        deviation. 0 (default) = constant speed.
    direction_std : float
        sigma_beta [rad], >= 0: the same for the direction. 0 (default) = constant direction.
    time_constant : float
        T [s], > 0: correlation time of both Gauss-Markov processes (x_dot + x / T = w).
    speed_bounds : (float, float)
        [V_min, V_max] in m/s, 0 <= V_min <= speed <= V_max (V_max may be ``math.inf``): the
        varying speed is saturated to them.
    direction_bounds : (float, float)
        [beta_min, beta_max] in rad with beta_min <= direction <= beta_max (infinite ends
        allowed, the default): the varying direction is saturated to them.
    seed : int
        Seed of the random stream (>= 0). Same fields, same current.
    grid_step : float
        h [s]: spacing of the pre-generated samples, 0 < h <= T / 4.

    Notes
    -----
    A current is *varying* when ``speed_std`` or ``direction_std`` is positive; otherwise all
    the process fields are ignored (but still validated). Instances are immutable and
    hashable; the pre-generated grid of a varying current is a private cache that grows on
    demand and does not take part in comparisons.

    ``grid_step`` is the shortest time scale of the variation: a Gauss-Markov process has no
    derivative, its interpolant on the grid has dV_c/dt of RMS about sigma_V sqrt(2 / (T h)),
    and that acceleration of the water enters the physics through nu_c_dot. Choose h << T,
    but not needlessly small.

    Examples
    --------
    >>> Current(speed=0.05, direction=math.pi / 2).velocity_ne(0.0)   # 5 cm/s towards East
    array([3.061617e-18, 5.000000e-02])
    >>> gm = Current(speed=0.05, direction=0.0, speed_std=0.01, direction_std=0.2,
    ...              time_constant=60.0, speed_bounds=(0.02, 0.08), seed=3)
    >>> bool(np.all(gm.velocity_ne(123.4) == gm.velocity_ne(123.4)))
    True
    """

    speed: float = 0.0
    direction: float = 0.0
    speed_std: float = 0.0
    direction_std: float = 0.0
    time_constant: float = 60.0
    speed_bounds: tuple[float, float] = (0.0, math.inf)
    direction_bounds: tuple[float, float] = (-math.inf, math.inf)
    seed: int = 0
    grid_step: float = 0.5
    _path: _GaussMarkovPath | None = field(default=None, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        V = _real("speed", self.speed, unit="m/s")
        if not 0.0 <= V <= MAX_CURRENT_SPEED:
            raise ParameterError(f"Current.speed must be in [0, {MAX_CURRENT_SPEED:g}] m/s, got {self.speed!r}")
        beta = _real("direction", self.direction, unit="rad")
        if not math.isfinite(beta):
            raise NonFiniteParameterError(f"Current.direction must be finite, got {self.direction!r} rad")
        sv = _real("speed_std", self.speed_std, unit="m/s")
        sb = _real("direction_std", self.direction_std, unit="rad")
        for name, value, raw in (("speed_std", sv, self.speed_std), ("direction_std", sb, self.direction_std)):
            if not 0.0 <= value < math.inf:
                raise ParameterError(f"Current.{name} must be finite and >= 0, got {raw!r}")
        T = _real("time_constant", self.time_constant, unit="s")
        if not 0.0 < T < math.inf:
            raise ParameterError(f"Current.time_constant must be positive and finite, got {self.time_constant!r} s")
        vb = _bounds("speed_bounds", self.speed_bounds, unit="m/s")
        if vb[0] < 0.0:
            raise ParameterError(f"Current.speed_bounds must not be negative, got {self.speed_bounds!r} m/s")
        if not vb[0] <= V <= vb[1]:
            raise ParameterError(f"Current.speed = {self.speed!r} m/s must lie within speed_bounds {self.speed_bounds!r}")
        bb = _bounds("direction_bounds", self.direction_bounds, unit="rad")
        if not bb[0] <= beta <= bb[1]:
            raise ParameterError(
                f"Current.direction = {self.direction!r} rad must lie within direction_bounds {self.direction_bounds!r}"
            )
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or self.seed < 0:
            raise ParameterError(f"Current.seed must be a non-negative integer, got {self.seed!r}")
        h = _real("grid_step", self.grid_step, unit="s")
        if not 0.0 < h <= T / 4.0:
            raise ParameterError(
                f"Current.grid_step must be in (0, time_constant / 4] = (0, {T / 4.0:g}] s, got {self.grid_step!r}"
            )
        for name, value in (
            ("speed", V), ("direction", beta), ("speed_std", sv), ("direction_std", sb),
            ("time_constant", T), ("speed_bounds", vb), ("direction_bounds", bb),
            ("seed", int(self.seed)), ("grid_step", h),
        ):
            object.__setattr__(self, name, value)
        if self.varying:
            object.__setattr__(self, "_path", _GaussMarkovPath(self))

    # ------------------------------------------------------------------ what kind of current
    @property
    def varying(self) -> bool:
        """True if speed or direction is a Gauss-Markov process (a standard deviation > 0)."""
        return self.speed_std > 0.0 or self.direction_std > 0.0

    @property
    def is_zero(self) -> bool:
        """True for no current at all: constant with V_c = 0 (the simulator's fast path)."""
        return not self.varying and self.speed == 0.0

    # ------------------------------------------------------------------ evaluation
    def speed_direction(self, t: float = 0.0) -> tuple[float, float]:
        """(V_c [m/s], beta_c [rad]) at time ``t`` [s] >= 0."""
        t = self._check_time(t)
        if self._path is None:
            return self.speed, self.direction
        V, beta, _, _ = self._path.evaluate(t)
        return V, beta

    def velocity_ne(self, t: float = 0.0) -> np.ndarray:
        """v_c^n = V_c [cos beta_c, sin beta_c] [m/s] in {n} (x North, y East) at ``t`` [s], (2,)."""
        vn, ve, _, _ = self.sample(self._check_time(t))
        return np.array([vn, ve])

    def acceleration_ne(self, t: float = 0.0) -> np.ndarray:
        """d v_c^n / dt [m/s^2] in {n} at ``t`` [s], (2,); zeros for a constant current."""
        _, _, an, ae = self.sample(self._check_time(t))
        return np.array([an, ae])

    def velocity_body(self, t: float, psi: float) -> np.ndarray:
        """nu_c = R(psi)^T [v_c^n; 0] = [u_c, v_c, 0] [m/s, m/s, rad/s] in {b} (3.1.2), (3,)."""
        vn, ve, _, _ = self.sample(self._check_time(t))
        c, s = math.cos(psi), math.sin(psi)
        return np.array([c * vn + s * ve, -s * vn + c * ve, 0.0])

    def sample(self, t: float) -> tuple[float, float, float, float]:
        """(v_N, v_E, dv_N/dt, dv_E/dt) at ``t`` [s] as plain floats, without input checks.

        The fast form for callbacks (``t`` must be a finite float >= 0).
        """
        path = self._path
        if path is None:
            V, beta = self.speed, self.direction
            return V * math.cos(beta), V * math.sin(beta), 0.0, 0.0
        V, beta, Vd, bd = path.evaluate(t)
        c, s = math.cos(beta), math.sin(beta)
        return V * c, V * s, Vd * c - V * bd * s, Vd * s + V * bd * c

    def breakpoints(self, t_end: float) -> np.ndarray:
        """Grid times in (0, ``t_end``) where the cubic pieces join (empty if constant) [s].

        Between two of them V_c and beta_c are cubic polynomials of t; an adaptive integrator
        that stops at them never straddles a jump of the second derivative.
        """
        t_end = self._check_time(t_end)
        if self._path is None:
            return np.zeros(0)
        h = self.grid_step
        k = np.arange(1, math.ceil(t_end / h) + 1)
        t = k * h
        return t[t < t_end]

    def _check_time(self, t) -> float:
        if isinstance(t, bool) or not isinstance(t, (int, float, np.integer, np.floating)):
            raise ParameterError(f"time must be a real number of seconds, got {t!r}")
        t = float(t)
        if not math.isfinite(t) or t < 0.0:
            raise ParameterError(f"time must be finite and >= 0 s, got {t!r}")
        if self._path is not None and t / self.grid_step >= MAX_GRID_NODES - 3:
            raise ParameterError(
                f"time t = {t!r} s is beyond the horizon of a varying current "
                f"({(MAX_GRID_NODES - 3) * self.grid_step:g} s at grid_step = {self.grid_step:g} s)"
            )
        return t


class _GaussMarkovPath:
    """The pre-generated grid of a varying :class:`Current` and its cubic interpolation.

    Node k at t_k = k h holds V_k, beta_k (saturated samples of the two processes) and the
    Fritsch-Carlson slopes times h. Node values depend only on the seed and k: the noise of
    block j comes from ``SeedSequence(seed, spawn_key=(j,))`` and the state carries over.
    """

    def __init__(self, cur: Current) -> None:
        self.h = cur.grid_step
        self.inv_h = 1.0 / cur.grid_step
        self.seed = cur.seed
        self.a = math.exp(-cur.grid_step / cur.time_constant)
        self.b = math.sqrt(1.0 - self.a * self.a)
        self.mean = (cur.speed, cur.direction)
        self.std = (cur.speed_std, cur.direction_std)
        self.lo = (cur.speed_bounds[0], cur.direction_bounds[0])
        self.hi = (cur.speed_bounds[1], cur.direction_bounds[1])
        self.state = [0.0, 0.0]  # x_V, x_beta at the last generated node
        self.V = array("d", [cur.speed])
        self.B = array("d", [cur.direction])
        self.mV = array("d", [0.0])  # slopes times h; zero at t = 0 (the process starts at rest)
        self.mB = array("d", [0.0])
        self.blocks = 0
        self.lock = threading.Lock()

    def __getstate__(self):  # the lock cannot be pickled; the grid is regenerated on demand
        d = dict(self.__dict__)
        del d["lock"]
        return d

    def __setstate__(self, d) -> None:
        self.__dict__.update(d)
        self.lock = threading.Lock()

    def _extend(self, need: int) -> None:
        """Generate nodes (in whole blocks) until node ``need`` + 1 exists, slopes up to ``need``."""
        with self.lock:
            while len(self.V) < need + 2:
                rng = np.random.default_rng(np.random.SeedSequence(self.seed, spawn_key=(self.blocks,)))
                xi = rng.standard_normal((_BLOCK, 2)).tolist()
                self.blocks += 1
                a, b = self.a, self.b
                for series, j in ((self.V, 0), (self.B, 1)):
                    x, sd, mu, lo, hi = self.state[j], self.std[j], self.mean[j], self.lo[j], self.hi[j]
                    vals = []
                    for row in xi:
                        x = a * x + sd * b * row[j]
                        vals.append(min(max(mu + x, lo), hi))
                    self.state[j] = x
                    series.extend(vals)
            # Fritsch-Carlson (harmonic-mean) slopes for the interior nodes that now have both
            # neighbours; a slope is fixed once made, so the interpolant never changes.
            for y, m in ((self.V, self.mV), (self.B, self.mB)):
                for k in range(len(m), len(y) - 1):
                    d0 = y[k] - y[k - 1]
                    d1 = y[k + 1] - y[k]
                    m.append(2.0 * d0 * d1 / (d0 + d1) if d0 * d1 > 0.0 else 0.0)

    def evaluate(self, t: float) -> tuple[float, float, float, float]:
        """(V, beta, dV/dt, dbeta/dt) at ``t`` >= 0 by cubic Hermite interpolation."""
        x = t * self.inv_h
        k = int(x)
        if k + 1 >= len(self.mV):
            self._extend(k + 1)
        s = x - k
        s2 = s * s
        s3 = s2 * s
        h10 = s3 - 2.0 * s2 + s
        h01 = 3.0 * s2 - 2.0 * s3
        h11 = s3 - s2
        g00 = 6.0 * (s2 - s)  # d/ds of the basis
        g10 = 3.0 * s2 - 4.0 * s + 1.0
        g11 = 3.0 * s2 - 2.0 * s
        V, B, mV, mB = self.V, self.B, self.mV, self.mB
        v0, v1, p0, p1 = V[k], V[k + 1], mV[k], mV[k + 1]
        b0, b1, q0, q1 = B[k], B[k + 1], mB[k], mB[k + 1]
        # v0 + h01 (v1 - v0) is h00 v0 + h01 v1 (h00 = 1 - h01), exact on a flat piece; the
        # clamp removes round-off beyond the bounds (the cubic itself stays within them)
        val_v = v0 + h01 * (v1 - v0) + h10 * p0 + h11 * p1
        val_b = b0 + h01 * (b1 - b0) + h10 * q0 + h11 * q1
        lo, hi = self.lo, self.hi
        if val_v < lo[0]:
            val_v = lo[0]
        elif val_v > hi[0]:
            val_v = hi[0]
        if val_b < lo[1]:
            val_b = lo[1]
        elif val_b > hi[1]:
            val_b = hi[1]
        ih = self.inv_h
        der_v = (g00 * (v0 - v1) + g10 * p0 + g11 * p1) * ih
        der_b = (g00 * (b0 - b1) + g10 * q0 + g11 * q1) * ih
        return val_v, val_b, der_v, der_b
