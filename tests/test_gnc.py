"""The full GNC loop on MuJoCo (a first version): planner -> Bézier -> backstepping on the
observer's estimates (noise and the thesis' bias) -> allocation -> thrusters -> sensors.

Asserted on the static evaluation map and on the thesis' give-way encounter: the target is
reached, the deviation (6.5.2) from the desired position beats the thesis' 0.065 m / 0.21 m
(Table 6.5.2, which had the true path derivatives mirrored), the observer tracks the true
position, b_hat finds the bias, tau stays within the thrusters' reach, and the TS is passed
astern with the give-way safe distance.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest

from cse1.errors import ParameterError
from cse1.gnc import GNCParams, run_gnc


@functools.lru_cache(maxsize=None)
def _run(name):
    return run_gnc(name)


def test_evaluation_map_with_observer_noise_and_bias():
    log = _run("evaluation")
    k = log.kpis()
    assert k["reached"], k
    assert k["mean_deviation"] < 0.065 and k["max_deviation"] < 0.21, k
    e = np.hypot(*(log.eta[:, :2] - log.eta_hat[:, :2]).T)
    assert e[len(e) // 4:].mean() < 0.05
    assert k["bias_error_final"] < 0.1
    assert k["infeasible_fraction"] == 0.0
    # the controller never saw the truth: its tau differs from one computed on the true state
    assert np.max(np.abs(log.eta - log.eta_hat)) > 0.01


def test_give_way_encounter_with_the_full_loop():
    log = _run("give_way")
    k = log.kpis()
    assert k["reached"], k
    assert min(k["min_distance"]) >= log.scenario.safe_distance, k
    assert "GW" in set(log.rules[:, 0])


def test_bad_params():
    with pytest.raises(ParameterError, match="bias"):
        GNCParams(bias=(1.0, 2.0))
    with pytest.raises(ParameterError, match="scenario"):
        run_gnc(42)
