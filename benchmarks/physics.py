"""Physics speed: steps/s with the hydrodynamic callback vs a bare mj_step of the same model.

Run:  .venv/bin/python benchmarks/physics.py   (or: make bench)

All rates are measured in this one run, on the same model (CSEI, RK4, dt = 0.01 s):

* bare      - ``mujoco.mj_step`` with no callback (a rigid body in vacuum);
* callback  - ``mujoco.mj_step`` with cse1's hydrodynamics installed (the physics cost);
* numpy cb  - the same physics written the obvious way, with the App. A matrices of
              :mod:`cse1.physics.vessel` and ``numpy.linalg.solve`` per call (for comparison);
* Simulator - ``cse1.Simulator.step(tau, u)``, the public API with its input checks;
* current   - ``mujoco.mj_step`` with the hydrodynamics in a constant ocean current
              (:class:`cse1.physics.current.Current`), and in a slowly varying (Gauss-Markov) one.

The ratios are bare / other (how many times slower than a bare step).
"""

from __future__ import annotations

import argparse
import json
import platform
import time

import mujoco
import numpy as np

import cse1
from cse1.physics.current import Current
from cse1.physics.vessel import (
    added_mass_matrix,
    coriolis_added_mass,
    coriolis_matrix,
    damping_matrix,
    mass_matrix,
    rotation,
)


def _rate(fn, n: int, repeats: int = 5) -> float:
    """Best of ``repeats`` runs of ``n`` calls (steps/s)."""
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn(n)
        best = min(best, time.perf_counter() - t0)
    return n / best


def _numpy_callback(sim: cse1.Simulator):
    """A straightforward numpy implementation of the same hydrodynamic force."""
    p = sim.params
    M, MA = mass_matrix(p), added_mass_matrix(p)
    b_e = sim.thrust_matrix
    lo, hi = sim.model.actuator_ctrlrange[:, 0], sim.model.actuator_ctrlrange[:, 1]
    address = sim.data._address

    def cb(m, d):
        if d._address != address:
            return
        R = rotation(d.qpos[2])
        nu = R.T @ d.qvel
        tau = b_e @ np.clip(d.ctrl, lo, hi) + R.T @ d.qfrc_applied
        nu_dot = np.linalg.solve(M, tau - coriolis_matrix(nu, p) @ nu - damping_matrix(nu, p) @ nu)
        tau_h = -MA @ nu_dot - coriolis_added_mass(nu, p) @ nu - damping_matrix(nu, p) @ nu
        d.qfrc_passive[:] += R @ tau_h

    return cb


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=20000, help="steps per timing run (default 20000)")
    ap.add_argument("--json", help="also write the figures to this JSON file")
    args = ap.parse_args(argv)
    n = args.steps

    nu0 = (0.3, 0.05, 0.1)
    bare = cse1.Simulator(hydrodynamics=False)
    hydro = cse1.Simulator()
    api = cse1.Simulator()
    numpy_sim = cse1.Simulator(hydrodynamics=False)
    in_current = cse1.Simulator(current=Current(speed=0.05, direction=1.0))
    in_gm = cse1.Simulator(current=Current(speed=0.05, direction=1.0, speed_std=0.01, direction_std=0.2))
    for s in (bare, hydro, api, numpy_sim, in_current, in_gm):
        s.reset(nu=nu0)
    u = np.array([0.5, 0.1, 0.5, -0.1, 0.3])
    for s in (bare, hydro, numpy_sim, in_current, in_gm):
        s.data.ctrl[:] = u

    def run_bare(k):
        m, d, step = bare.model, bare.data, mujoco.mj_step
        for _ in range(k):
            step(m, d)

    def run_cb(k):
        m, d, step = hydro.model, hydro.data, mujoco.mj_step
        with hydro.hydrodynamics_installed():
            for _ in range(k):
                step(m, d)

    def raw(sim):
        def run(k):
            m, d, step = sim.model, sim.data, mujoco.mj_step
            with sim.hydrodynamics_installed():
                for _ in range(k):
                    step(m, d)
        return run

    np_cb = _numpy_callback(numpy_sim)

    def run_numpy(k):
        m, d, step = numpy_sim.model, numpy_sim.data, mujoco.mj_step
        prev = mujoco.get_mjcb_passive()
        mujoco.set_mjcb_passive(np_cb)
        try:
            for _ in range(k):
                step(m, d)
        finally:
            mujoco.set_mjcb_passive(prev)

    tau = (0.2, 0.0, 0.05)

    def run_api(k):
        step = api.step
        for _ in range(k):
            step(tau=tau, u=u)

    # interleave the measurements so that machine load affects all alike
    rates = {"bare": 0.0, "callback": 0.0, "numpy_callback": 0.0, "simulator_step": 0.0,
             "callback_current": 0.0, "callback_varying_current": 0.0}
    fns = {"bare": run_bare, "callback": run_cb, "numpy_callback": run_numpy, "simulator_step": run_api,
           "callback_current": raw(in_current), "callback_varying_current": raw(in_gm)}
    for fn in fns.values():  # warm-up
        fn(200)
    for _ in range(3):
        for key, fn in fns.items():
            rates[key] = max(rates[key], _rate(fn, n if key != "numpy_callback" else n // 4, repeats=1))

    result = {
        "machine": f"{platform.machine()} {platform.processor() or ''}".strip(),
        "python": platform.python_version(),
        "mujoco": mujoco.__version__,
        "integrator": "RK4",
        "dt": hydro.dt,
        "steps_per_s": {k: round(v) for k, v in rates.items()},
        "slowdown_vs_bare": {k: round(rates["bare"] / v, 2) for k, v in rates.items() if k != "bare"},
    }
    print(f"cse1 physics benchmark  (MuJoCo {mujoco.__version__}, RK4, dt = {hydro.dt} s, best of 3 x {n} steps)")
    print(f"  bare mj_step                  {rates['bare']:10.0f} steps/s")
    for key, label in (
        ("callback", "mj_step + cse1 hydrodynamics"),
        ("numpy_callback", "mj_step + plain numpy callback"),
        ("simulator_step", "cse1.Simulator.step(tau, u)"),
        ("callback_current", "mj_step + hydro, current"),
        ("callback_varying_current", "mj_step + hydro, GM current"),
    ):
        r = rates[key]
        print(f"  {label:<30}{r:10.0f} steps/s   = 1/{rates['bare'] / r:.1f} of bare")
    print(f"  target: hydrodynamic step >= 1/15 of bare -> "
          f"{'met' if rates['bare'] / rates['callback'] <= 15 else 'NOT met'} "
          f"(callback 1/{rates['bare'] / rates['callback']:.1f}, "
          f"API 1/{rates['bare'] / rates['simulator_step']:.1f})")
    print(f"  real time factor of the API at dt = {hydro.dt} s: {rates['simulator_step'] * hydro.dt:.0f}x")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(result, f, indent=2)
    return result


if __name__ == "__main__":
    main()
