"""Every encounter scenario of 6.4 through the full GNC loop on MuJoCo (observer on noisy
measurements with the 6.5.1 bias, Bézier paths, backstepping, allocation).

The same pass criteria as the LOS runs of tests/systems/test_runner.py — reached, no collision, the
scenario's safe distance, never trapped, the rule and the manoeuvre COLREGs asks for — plus
the path-following KPIs of Table 6.5.2 and the observer's accuracy, now that the controller
only sees estimates.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from cse1.physics.frames import wrap_angle
from cse1.systems.gnc import run_gnc

ENCOUNTERS = ("head_on", "give_way", "overtaking_port", "overtaking_starboard", "stand_on",
              "random_head_on", "random_give_way", "crossing_and_head_on")


@pytest.mark.parametrize("name", ENCOUNTERS)
def test_encounter_with_the_full_loop(name):
    log = run_gnc(name)
    k = log.kpis()
    sc = log.scenario
    assert k["reached"], log.summary()
    assert k["collisions"] == [] and not k["trapped"], log.summary()
    assert min(k["min_distance"]) >= sc.safe_distance, log.summary()
    if not name.startswith("random"):  # a random walk may change what the TS is to the OS
        for m, rule in enumerate(sc.expected):
            assert rule in set(log.rules[:, m]), (m, rule, set(log.rules[:, m]))
    assert k["mean_deviation"] < 0.065 and k["max_deviation"] < 0.21, log.summary()
    assert k["observer"]["position_rms"] < 0.05, k["observer"]
    assert k["thrusters"]["infeasible_fraction"] < 0.01, k["thrusters"]
    run = log.run
    if name in ("head_on", "crossing_and_head_on"):  # Rule 14: port to port
        cpa = run.closest_approach(0)
        assert cpa["ts_side"] == "port" and cpa["os_side"] == "port", cpa
    elif name == "give_way":  # Rule 15: only astern of the TS
        xs = [x for _, x in run.track_crossings(0, within=math.inf)]
        assert all(x < 0 for x in xs), xs
    elif name.startswith("overtaking"):  # Rule 13: keeps clear on one side and ends ahead
        side = "port" if name.endswith("port") else "starboard"
        assert run.closest_approach(0)["ts_side"] == side
        assert run.relative(0)[-1, 0] > 0
    elif name == "stand_on":  # Rule 17: keeps its course at first, acts only when close
        k_so = int(np.flatnonzero(log.rules[:, 0] == "SO")[0])
        acts = np.flatnonzero((log.mode == "dp") | (log.mode == "evade"))
        assert acts.size and acts[0] > k_so + int(10 / sc.h)
        dpsi = wrap_angle(log.eta[k_so:acts[0], 2] - log.eta[k_so, 2])
        assert np.max(np.abs(dpsi)) < math.radians(10), "the stand-on OS changed course before acting"
