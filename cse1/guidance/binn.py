"""The BINN guidance map: the shunting model of Yang & Meng on a grid (thesis 4.1.1, 4.2.1).

One neuron per grid cell; its activity x follows the shunting equation (4.1.1) with the input
(4.1.2) (+kappa at the target, -kappa at obstacles) and the lateral weights (4.1.3)-(4.1.4),
w_ij = mu / d_ij for 0 < d_ij < r0, d_ij the infinity-norm distance (4.2.4) in metres.
:class:`BINN` gives the minimisation landscape of 4.2.1 as z = -x (target the minimum, z > 0 an
obstructed cell, 4.2.6): :meth:`BINN.steady_state`, and :meth:`BINN.evolve` for a moving map.
(4.2.1) as printed is wrong (ERRATA.md); :func:`minimisation_rhs` is the corrected form. With
Table 4.2.1 (mu = 10) the loop gain B sum_j w_ij / A is 2.67 on the 3 m grid and free water
saturates; a proper landscape needs it below 1 (and B^2 sum_j w_ij < D kappa), so cse1's
default is mu = 1 (loop gain 0.27, :attr:`BINN.sound`); :meth:`BINNParams.thesis` keeps Table
4.2.1. Also :func:`weight_kernel`, :func:`external_input`, :func:`shunting_rhs`,
:func:`euler_step`. Grid: ``grid[i, j]`` centred at ((i + 1/2) dX, (j + 1/2) dY), x North,
y East; t in s; A, kappa and the weights in 1/s. Proofs and numbers: ``docs/binn.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import ndimage

from cse1 import checks
from cse1.checks import Params
from cse1.errors import ConvergenceError, InputError, NonFiniteError, ParameterError, ShapeError

__all__ = [
    "BINN",
    "BINNConvergenceError",
    "BINNParams",
    "euler_step",
    "external_input",
    "lateral_input",
    "minimisation_rhs",
    "shunting_rhs",
    "weight_kernel",
]

#: relative tolerance of the distance comparisons d < r0 (so that 2 * 1.5 m counts as 3 m)
_DIST_RTOL = 1e-9
#: largest weight kernel accepted (elements)
_MAX_KERNEL = 1_000_000


class BINNConvergenceError(ConvergenceError):
    """The steady-state iteration did not reach eps_ss within its iteration limit."""


# --------------------------------------------------------------------------------------------
# validation helpers
# --------------------------------------------------------------------------------------------


def _real(value: Any, name: str, unit: str = "-", *, positive: bool = True, zero_ok: bool = False) -> float:
    v = checks.real(value, name, unit)
    if positive and (v < 0 or (v == 0 and not zero_ok)):
        raise ParameterError(f"{name} must be {'>= 0' if zero_ok else 'positive'}, got {value!r} {unit}")
    return v


def _shape(shape: Any) -> tuple[int, int]:
    try:
        nx, ny = shape
    except (TypeError, ValueError):
        raise ShapeError(f"shape must be a pair (nx, ny) of cell counts, got {shape!r}") from None
    for name, n in (("nx", nx), ("ny", ny)):
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
            raise ShapeError(f"shape must be two positive integers (nx, ny), got {name} = {n!r} in {shape!r}")
    return int(nx), int(ny)


def _strict_below(ratio: float) -> int:
    """The largest integer n >= 0 with n < ratio (ratio within round-off of an integer counts as it)."""
    k = round(ratio)
    if abs(ratio - k) <= _DIST_RTOL * max(1.0, ratio):
        return max(k - 1, 0)
    return max(math.floor(ratio), 0)


def _at_most(ratio: float) -> int:
    """The largest integer n >= 0 with n <= ratio (within round-off)."""
    k = round(ratio)
    if abs(ratio - k) <= _DIST_RTOL * max(1.0, ratio):
        return max(k, 0)
    return max(math.floor(ratio), 0)


# --------------------------------------------------------------------------------------------
# parameters
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class BINNParams(Params):
    """Parameters of the shunting model (4.1.1) and of its steady-state criterion.

    Defaults are Table 4.2.1 except ``mu`` (see below). Units: time in s, so A, kappa and the
    weights mu/d are rates [1/s] (the thesis lists all as [-]); mu in m/s (mu/d in 1/s).

    Parameters
    ----------
    A : float
        Passive decay rate (Table 4.2.1: 10).
    B : float
        Upper bound of the activity x of (4.1.1) (Table 4.2.1: 1.0); the landscape z = -x of
        (4.2.1) is bounded below by -B.
    D : float
        Lower bound -D of x (Table 4.2.1: 1.0); z is bounded above by D.
    mu : float
        Connection weight constant of (4.1.4), w_ij = mu / d_ij with d_ij in metres.
        **Default 1.0, not Table 4.2.1's 10**: with mu = 10 on a 3 m grid the 8 neighbours give
        sum_j w_ij = 26.7 > A and the free-space activity saturates (target no longer the
        extremum in a corner, obstacles not marked z > 0). A proper landscape needs
        B sum_j w_ij < A (and B^2 sum_j w_ij < D kappa); mu = 1 gives B sum w / A = 0.27 on the
        3 m grid (``ERRATA.md``, ``docs/binn.md``). Use :meth:`thesis` for Table 4.2.1.
    kappa : float
        Magnitude of the external input (4.1.2)/(4.2.2) (Table 4.2.1: 10).
    r0 : float or None
        Radius of the receptive field (4.1.4) [m], infinity norm. ``None`` (default) means
        Table 4.2.1's r0 = 2 max(dX, dY), resolved for the grid by :meth:`radius`.
    eps_ss : float
        Steady-state criterion of 4.2.1 (Table 4.2.1: 1e-10): iterate until no activity changes
        by eps_ss or more between iterations.

    Raises
    ------
    ParameterError
        A value is not a finite number, or is not positive (mu may be 0).
    """

    A: float = 10.0
    B: float = 1.0
    D: float = 1.0
    mu: float = 1.0
    kappa: float = 10.0
    r0: float | None = None
    eps_ss: float = 1e-10

    def __post_init__(self) -> None:
        for name, unit in (("A", "1/s"), ("B", "-"), ("D", "-"), ("kappa", "1/s"), ("eps_ss", "-")):
            object.__setattr__(self, name, _real(getattr(self, name), f"BINNParams.{name}", unit))
        object.__setattr__(self, "mu", _real(self.mu, "BINNParams.mu", "m/s", zero_ok=True))
        if self.r0 is not None:
            object.__setattr__(self, "r0", _real(self.r0, "BINNParams.r0", "m"))

    @classmethod
    def thesis(cls, **overrides: float) -> BINNParams:
        """Table 4.2.1 unchanged: A = 10, B = D = 1, mu = 10, kappa = 10, r0 = 2 max(dX, dY),
        eps_ss = 1e-10 (saturates on a 3 m grid, see the class docstring)."""
        values: dict[str, Any] = {"mu": 10.0}
        values.update(overrides)
        return cls(**values)

    def radius(self, cell: tuple[float, float]) -> float:
        """r0 for a grid of cell size ``cell`` = (dX, dY) [m]: ``r0`` or 2 max(dX, dY) (Table 4.2.1)."""
        dX, dY = checks.cell_size(cell)
        return float(self.r0) if self.r0 is not None else 2.0 * max(dX, dY)


# --------------------------------------------------------------------------------------------
# the pieces of (4.1.1): weights, inputs, lateral sum, right-hand side
# --------------------------------------------------------------------------------------------


def weight_kernel(dX: float, dY: float, mu: float, r0: float) -> np.ndarray:
    """The lateral weights (4.1.3)-(4.1.4) as a kernel, with the infinity-norm distance (4.2.4).

    ``K[a + p, b + q]`` is w_ij between cell (i, j) and cell (i + p, j + q) (p along x North,
    q along y East): mu / d for 0 < d < r0 and 0 otherwise, d = max(|p| dX, |q| dY) [m].

    Parameters
    ----------
    dX, dY : float
        Cell size along x (North) and y (East) [m], > 0.
    mu : float
        Weight constant of (4.1.4) (>= 0).
    r0 : float
        Receptive-field radius [m] (> 0). d = r0 is outside (strict <, within round-off).

    Returns
    -------
    (2a + 1, 2b + 1) ndarray
        The smallest such array holding every neuron within r0: a = the largest integer with
        a dX < r0, b likewise with dY. The centre (d = 0) is 0. With dX = dY = d and r0 = 2d
        (Table 4.2.1) it is 3 x 3 with mu/d on all 8 neighbours.

    Raises
    ------
    ParameterError
        A non-positive or non-finite size, mu < 0, or a kernel of more than 1e6 elements.
    """
    dX = _real(dX, "dX", "m")
    dY = _real(dY, "dY", "m")
    mu = _real(mu, "mu", "m/s", zero_ok=True)
    r0 = _real(r0, "r0", "m")
    a, b = _strict_below(r0 / dX), _strict_below(r0 / dY)
    if (2 * a + 1) * (2 * b + 1) > _MAX_KERNEL:
        raise ParameterError(f"r0 = {r0} m spans {2 * a + 1} x {2 * b + 1} cells of {dX} x {dY} m; "
                             f"at most {_MAX_KERNEL} kernel elements (is r0 in metres?)")
    p = np.abs(np.arange(-a, a + 1))[:, None] * dX
    q = np.abs(np.arange(-b, b + 1))[None, :] * dY
    d = np.maximum(p, q)
    inside = (d > 0) & (d < r0 * (1.0 - _DIST_RTOL))
    return np.where(inside, mu / np.where(d > 0, d, 1.0), 0.0)


def external_input(obstacles: np.ndarray, target: tuple[int, int], kappa: float) -> np.ndarray:
    """The external input I of (4.1.2): +kappa at the target, -kappa at obstacles, 0 elsewhere.

    (4.2.2), the input of the minimisation form, is J = -I. Arguments are validated as in
    :meth:`BINN.steady_state` (any grid shape).
    """
    obs = _obstacles(obstacles, None)
    t = _target(target, obs)
    kappa = _real(kappa, "kappa", "1/s")
    I = np.where(obs, -kappa, 0.0)
    I[t] = kappa
    return I


class _Lateral:
    """sum_j w_ij [x_j]^+ for one grid and kernel, by sums over rectangles (fast, any kernel).

    The infinity-norm kernel is constant on rectangular rings, so it is a sum of boxes:
    K = sum_k c_k Box(a_k, b_k) - K_1 delta, where level k has distance t_k, half widths
    a_k = floor(t_k / dX), b_k = floor(t_k / dY), c_k = mu/t_k - mu/t_{k+1} and K_1 = mu/t_1 is the
    nearest weight. Each box sum is two passes of shifted in-place adds (zero outside the grid).
    """

    def __init__(self, shape: tuple[int, int], cell: tuple[float, float], mu: float, r0: float):
        dX, dY = cell
        self.shape = shape
        self.kernel = weight_kernel(dX, dY, mu, r0)
        ka, kb = (self.kernel.shape[0] - 1) // 2, (self.kernel.shape[1] - 1) // 2
        # distinct distance levels t < r0 (with round-off merging)
        cand = sorted([p * dX for p in range(1, ka + 1)] + [q * dY for q in range(1, kb + 1)])
        levels: list[float] = []
        for t in cand:
            if not levels or t > levels[-1] * (1.0 + _DIST_RTOL):
                levels.append(t)
        self.boxes: list[tuple[float, int, int]] = []
        self.centre = 0.0
        if mu > 0 and levels:
            for k, t in enumerate(levels):
                nxt = mu / levels[k + 1] if k + 1 < len(levels) else 0.0
                a_k = min(_at_most(t / dX), ka)
                b_k = min(_at_most(t / dY), kb)
                self.boxes.append((mu / t - nxt, a_k, b_k))
            self.centre = mu / levels[0]
        nx, ny = shape
        amax = max((a for _, a, _ in self.boxes), default=0)
        bmax = max((b for _, _, b in self.boxes), default=0)
        self._amax, self._bmax = amax, bmax
        self._pad = np.zeros((nx + 2 * amax, ny + 2 * bmax))
        self._rows = np.empty((nx, ny + 2 * bmax))
        self._box = np.empty((nx, ny))

    def __call__(self, x: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        nx, ny = self.shape
        out = np.zeros((nx, ny)) if out is None else out
        out.fill(0.0)
        if not self.boxes:
            return out
        A, Bm = self._amax, self._bmax
        pad, rows, box = self._pad, self._rows, self._box
        inner = pad[A:A + nx, Bm:Bm + ny]
        np.maximum(x, 0.0, out=inner)  # [x]^+
        for c, a, b in self.boxes:
            # rows[i, :] = sum_{|p| <= a} pad[A + i + p, :]
            np.copyto(rows, pad[A - a:A - a + nx])
            for p in range(-a + 1, a + 1):
                rows += pad[A + p:A + p + nx]
            np.copyto(box, rows[:, Bm - b:Bm - b + ny])
            for q in range(-b + 1, b + 1):
                box += rows[:, Bm + q:Bm + q + ny]
            if c == 1.0:
                out += box
            else:
                box *= c
                out += box
        out -= self.centre * inner
        return out


def _kernel_array(kernel: Any) -> np.ndarray:
    K = np.asarray(kernel, dtype=float)
    if K.ndim != 2 or K.shape[0] % 2 != 1 or K.shape[1] % 2 != 1:
        raise ShapeError(f"kernel must be a 2-D array of odd sizes (2a + 1, 2b + 1), got shape {K.shape}")
    if not np.all(np.isfinite(K)):
        raise NonFiniteError("kernel must be finite, found NaN or inf")
    return K


def _grid(value: Any, name: str, shape: tuple[int, ...] | None = None) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.ndim != 2:
        raise ShapeError(f"{name} must be a 2-D grid, got shape {arr.shape}")
    if shape is not None and arr.shape != shape:
        raise ShapeError(f"{name} must have shape {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise NonFiniteError(f"{name} must be finite, found NaN or inf")
    return arr


def lateral_input(x: np.ndarray, kernel: np.ndarray) -> np.ndarray:
    """sum_j w_ij [x_j]^+ of (4.1.1) for every cell (no neurons outside the grid).

    Parameters
    ----------
    x : (nx, ny) array
        Activities.
    kernel : (2a + 1, 2b + 1) array
        Weights, e.g. :func:`weight_kernel` (symmetric, so correlation = convolution).
    """
    K = _kernel_array(kernel)
    xp = np.maximum(_grid(x, "x"), 0.0)
    return ndimage.correlate(xp, K, mode="constant", cval=0.0)


def shunting_rhs(x: np.ndarray, I: np.ndarray, kernel: np.ndarray, params: BINNParams) -> np.ndarray:
    """dx/dt of the shunting model (4.1.1) for every cell.

    dx/dt = -A x + (B - x)([I]^+ + sum_j w_ij [x_j]^+) - (D + x)[I]^-.

    Parameters
    ----------
    x : (nx, ny) array
        Activities x.
    I : (nx, ny) array
        External inputs (4.1.2).
    kernel : array
        Weights (:func:`weight_kernel`).
    params : BINNParams
        A, B, D are used.
    """
    x = _grid(x, "x")
    I = _grid(I, "I", x.shape)
    S = np.maximum(I, 0.0) + lateral_input(x, kernel)
    return -params.A * x + (params.B - x) * S - (params.D + x) * np.maximum(-I, 0.0)


def minimisation_rhs(z: np.ndarray, J: np.ndarray, kernel: np.ndarray, params: BINNParams) -> np.ndarray:
    """dz/dt of the minimisation landscape, (4.2.1) corrected: the exact negation of (4.1.1).

    dz/dt = -A z - (B + z)([J]^- + sum_j w_ij [z_j]^-) + (D - z)[J]^+, with J of (4.2.2)
    (+kappa at obstacles, -kappa at the target). Equal to -shunting_rhs(-z, -J): z = -x.
    (4.2.1) as printed has (D + z) and (B - z) with [J]^+, [z_j]^+ and [J]^- — wrong, see the
    ``docs/binn.md``.
    """
    z = _grid(z, "z")
    J = _grid(J, "J", z.shape)
    S = np.maximum(-J, 0.0) + lateral_input(-z, kernel)  # [J]^- + sum w [z_j]^-
    return -params.A * z - (params.B + z) * S + (params.D - z) * np.maximum(J, 0.0)


def euler_step(x: np.ndarray, I: np.ndarray, kernel: np.ndarray, params: BINNParams, dt: float) -> np.ndarray:
    """One explicit Euler step of (4.1.1): x + dt * dx/dt (the reference of lesson 02's exercise).

    Explicit Euler is stable only for dt (A + kappa + sum w) < ~2; :meth:`BINN.evolve` uses an
    exponential scheme instead.
    """
    dt = _real(dt, "dt", "s", zero_ok=True)
    x = _grid(x, "x")
    return x + dt * shunting_rhs(x, I, kernel, params)


# --------------------------------------------------------------------------------------------
# inputs of the map
# --------------------------------------------------------------------------------------------


def _obstacles(obstacles: Any, shape: tuple[int, int] | None) -> np.ndarray:
    obs = np.asarray(obstacles)
    if obs.dtype != bool:
        raise ParameterError(f"obstacles must be a boolean array (True = obstructed), got dtype {obs.dtype}")
    if obs.ndim != 2:
        raise ShapeError(f"obstacles must be a 2-D (nx, ny) grid, got shape {obs.shape}")
    if shape is not None and obs.shape != shape:
        raise ShapeError(f"obstacles must have the BINN's shape {shape}, got {obs.shape}")
    return obs


def _target(target: Any, obs: np.ndarray) -> tuple[int, int]:
    try:
        i, j = target
    except (TypeError, ValueError):
        raise InputError(f"target must be a cell index (i, j), got {target!r}") from None
    for v in (i, j):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
            raise InputError(f"target must be a cell index (i, j) of integers, got {target!r} "
                             "(a position in metres? cell (i, j) is centred at ((i+1/2)dX, (j+1/2)dY))")
    i, j = int(i), int(j)
    nx, ny = obs.shape
    if not (0 <= i < nx and 0 <= j < ny):
        raise InputError(f"target {(i, j)} is outside the grid of shape {obs.shape} "
                         f"(valid: 0 <= i < {nx}, 0 <= j < {ny})")
    if obs[i, j]:
        raise InputError(f"target {(i, j)} is inside an obstacle (obstacles[{i}, {j}] is True)")
    return i, j


# --------------------------------------------------------------------------------------------
# the map
# --------------------------------------------------------------------------------------------


class BINN:
    """The BINN guidance map on a grid: steady state and dynamic evolution of (4.1.1).

    Parameters
    ----------
    shape : (nx, ny)
        Number of cells along x (North) and y (East).
    cell : (dX, dY)
        Cell size [m] (the thesis: 3 m, Table 6.4.1).
    params : BINNParams
        Model parameters (default :class:`BINNParams`: Table 4.2.1 with mu = 1).

    Attributes
    ----------
    kernel : ndarray
        The weights w_ij (:func:`weight_kernel`) for this grid.
    r0 : float
        Receptive-field radius used [m].
    loop_gain : float
        B sum_j w_ij / A (< 1 for a proper landscape, see ``docs/binn.md``).
    iterations : int
        Iterations of the last :meth:`steady_state` (0 before the first).
    time : float
        Time [s] evolved by :meth:`evolve` since the last steady state or reset.

    Raises
    ------
    ShapeError, ParameterError
        Bad shape or cell size, a params that is not a BINNParams, or an r0 that connects no
        neighbours (r0 <= min(dX, dY): probably given in cells, not metres).

    Examples
    --------
    >>> net = BINN((14, 14), cell=(3.0, 3.0))
    >>> obs = np.zeros((14, 14), bool); obs[5:9, 6] = True
    >>> z = net.steady_state(obs, target=(13, 0))     # minimisation landscape (4.2.1)
    >>> bool(z[13, 0] == z.min()), bool(np.all(z[obs] > 0))
    (True, True)
    """

    def __init__(self, shape: tuple[int, int], cell: tuple[float, float] = (3.0, 3.0),
                 params: BINNParams | None = None):
        self.shape = _shape(shape)
        self.cell = checks.cell_size(cell)
        if params is None:
            params = BINNParams()
        if not isinstance(params, BINNParams):
            raise ParameterError(f"params must be a BINNParams, got {type(params).__name__}")
        self.params = params
        self.r0 = params.radius(self.cell)
        self._lat = _Lateral(self.shape, self.cell, params.mu, self.r0)
        self.kernel = self._lat.kernel
        self.kernel.setflags(write=False)
        if params.mu > 0 and not np.any(self.kernel):
            raise ParameterError(f"r0 = {self.r0} m connects no neighbours on cells of {self.cell} m "
                                 "(r0 must exceed min(dX, dY); Table 4.2.1: r0 = 2 max(dX, dY), in metres)")
        self.loop_gain = params.B * float(self.kernel.sum()) / params.A
        self.iterations = 0
        self.time = 0.0
        self._x: np.ndarray | None = None

    # ---- inputs and state ----------------------------------------------------------------

    def inputs(self, obstacles: np.ndarray, target: tuple[int, int]) -> np.ndarray:
        """External inputs I of (4.1.2) on this grid (validated; J of (4.2.2) is -I)."""
        obs = _obstacles(obstacles, self.shape)
        return external_input(obs, _target(target, obs), self.params.kappa)

    @property
    def activity(self) -> np.ndarray | None:
        """The current state x of (4.1.1) (a copy), or None before the first solve/evolve."""
        return None if self._x is None else self._x.copy()

    state = activity

    @property
    def landscape(self) -> np.ndarray | None:
        """The current minimisation landscape z = -x of (4.2.1) (a copy), or None."""
        return None if self._x is None else -self._x

    @property
    def sound(self) -> bool:
        """True when B sum w < A and B^2 sum w < D kappa (a proper landscape, see docs/binn.md)."""
        p = self.params
        s = float(self.kernel.sum())
        return p.B * s < p.A and p.B**2 * s < p.D * p.kappa

    def reset(self) -> None:
        """Forget the state (the next :meth:`evolve` starts from rest, x = 0)."""
        self._x = None
        self.time = 0.0
        self.iterations = 0

    # ---- steady state --------------------------------------------------------------------

    def steady_state(self, obstacles: np.ndarray, target: tuple[int, int], *, warm_start: bool = False,
                     max_iter: int | None = None) -> np.ndarray:
        """The steady-state minimisation landscape z = -x* of (4.2.1), x* the equilibrium of (4.1.1).

        Setting dx/dt = 0 in (4.1.1) gives x = (B S - D [I]^-) / (A + S + [I]^-) with
        S = [I]^+ + sum_j w_ij [x_j]^+. This map is iterated (all cells at once) until no activity
        changes by eps_ss or more (the criterion of 4.2.1). The map is monotone, and the
        default start x0 (the local solution with S = [I]^+: free cells 0) lies below its
        image, so the iterates increase to the smallest equilibrium above x0 — the one the
        network reaches from rest. With a loop gain B sum w / A < 1 it is a contraction and the
        equilibrium is unique.

        Activity far from the target that stays below ~eps_ss is not resolved: such cells may
        stay at 0 (the "minimal differences" in free space the thesis reports). 0 is not > 0,
        so they still read as free (4.2.6).

        Parameters
        ----------
        obstacles : (nx, ny) bool array
            True = obstructed cell.
        target : (i, j)
            The target cell (integers, inside the grid, not obstructed).
        warm_start : bool
            Start from the current state instead of x0 (faster after small changes; with the
            thesis' saturating parameters the result can then depend on the history).
        max_iter : int, optional
            Iteration limit (default 20 (nx + ny) + 1000).

        Returns
        -------
        (nx, ny) ndarray
            z: target the global minimum (near -B kappa/(A + kappa)), obstacles z > 0 (for a
            sound parameter set), free cells -B < z <= 0.

        Raises
        ------
        ParameterError, ShapeError, InputError
            Non-bool or wrongly shaped obstacles; target not a cell index, outside the grid or
            inside an obstacle; a bad max_iter.
        BINNConvergenceError
            eps_ss not reached within max_iter iterations.
        """
        I = self.inputs(obstacles, target)
        nx, ny = self.shape
        if max_iter is None:
            max_iter = 20 * (nx + ny) + 1000
        if isinstance(max_iter, bool) or not isinstance(max_iter, (int, np.integer)) or max_iter < 1:
            raise ParameterError(f"max_iter must be a positive integer, got {max_iter!r}")
        p = self.params
        Ip, Im = np.maximum(I, 0.0), np.maximum(-I, 0.0)
        num0 = -p.D * Im           # B S - D [I]^-
        den0 = p.A + Im            # A + S + [I]^-
        if warm_start and self._x is not None:
            x = self._x.copy()
        else:
            x = (p.B * Ip + num0) / (den0 + Ip)
        S = np.empty(self.shape)
        num = np.empty(self.shape)
        den = np.empty(self.shape)
        x_new = np.empty(self.shape)
        eps = p.eps_ss
        delta = math.inf
        for k in range(1, int(max_iter) + 1):
            self._lat(x, out=S)
            S += Ip
            np.multiply(S, p.B, out=num)
            num += num0
            np.add(S, den0, out=den)
            np.divide(num, den, out=x_new)
            np.subtract(x_new, x, out=num)
            np.abs(num, out=num)
            delta = float(num.max())
            x, x_new = x_new, x
            if delta < eps:
                self._x = x.copy()
                self.iterations = k
                self.time = 0.0
                return -x
        self._x = x.copy()
        self.iterations = int(max_iter)
        raise BINNConvergenceError(
            f"the BINN steady state did not converge in {max_iter} iterations: the largest change "
            f"in the last one was {delta:.3g} >= eps_ss = {eps:g} (loop gain B sum w / A = "
            f"{self.loop_gain:.3g}; near or above 1 convergence is slow: raise max_iter, or lower mu)")

    # ---- dynamics ------------------------------------------------------------------------

    def default_dt(self) -> float:
        """Largest time step of :meth:`evolve` by default [s]: 0.25 / (A + sum w)."""
        return 0.25 / (self.params.A + float(self.kernel.sum()))

    def evolve(self, obstacles: np.ndarray, target: tuple[int, int], T: float, *,
               dt: float | None = None) -> np.ndarray:
        """Evolve (4.1.1) for a time T with new inputs, warm-started from the current state.

        The dynamic map of 4.2.1: obstacles (e.g. a target ship) move, the inputs change, the
        activity follows. Starts from the last state (of :meth:`steady_state` or
        :meth:`evolve`), or from rest (x = 0) after construction or :meth:`reset`.

        Scheme: exponential trapezoid. With S frozen over a step, (4.1.1) is linear in x_i,
        dx/dt = -lam (x - x_inf), lam = A + S + [I]^-, x_inf = (B S - D [I]^-)/lam, and is solved
        exactly: x <- x_inf + (x - x_inf) exp(-lam dt). A predictor step gives S at the end of
        the step; the corrector uses the mean of both S. Each step is a convex combination of
        x and x_inf, both in [-D, B], so x stays in [-D, B] for any dt; the fixed point is the
        steady state exactly; the error is second order in dt.

        Parameters
        ----------
        obstacles, target
            As in :meth:`steady_state`.
        T : float
            Time to evolve [s] (>= 0).
        dt : float, optional
            Largest step [s] (default :meth:`default_dt`); the steps are T / ceil(T / dt).

        Returns
        -------
        (nx, ny) ndarray
            The landscape z = -x at the end.
        """
        I = self.inputs(obstacles, target)
        T = _real(T, "T", "s", zero_ok=True)
        h_max = self.default_dt() if dt is None else _real(dt, "dt", "s")
        p = self.params
        x = np.zeros(self.shape) if self._x is None else self._x.copy()
        n = math.ceil(T / h_max - 1e-12) if T > 0 else 0
        if n > 1_000_000:
            raise ParameterError(f"T = {T} s is {n} steps of {h_max:.3g} s (more than 1e6); "
                                 "for the long-time limit use steady_state(..., warm_start=True)")
        if n:
            h = T / n
            Ip, Im = np.maximum(I, 0.0), np.maximum(-I, 0.0)
            S0 = np.empty(self.shape)
            S1 = np.empty(self.shape)

            def advance(x: np.ndarray, S: np.ndarray) -> np.ndarray:
                lam = p.A + S + Im
                x_inf = (p.B * S - p.D * Im) / lam
                return x_inf + (x - x_inf) * np.exp(-lam * h)

            for _ in range(n):
                self._lat(x, out=S0)
                S0 += Ip
                x_pred = advance(x, S0)
                self._lat(x_pred, out=S1)
                S1 += Ip
                S1 += S0
                S1 *= 0.5
                x = advance(x, S1)
        self._x = x
        self.time += T
        return -x.copy()

