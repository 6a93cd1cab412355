"""Rendering speed: frames/s of offscreen MuJoCo rendering (OSMesa on a CPU machine).

Run:  .venv/bin/python benchmarks/render.py   (or: make bench)

Measured in one run, 640 x 480 unless --width/--height say otherwise:

* chart, bare          - the chart view (orthographic, North up) of the boat, nothing else;
* chart + overlays     - the thesis scenario picture: 14 x 14 grid of 3 m cells with obstacles,
                         target, waypoints and WP path, a 200-point planned path, a 1000-point
                         track, a target ship, the detection region and an avoidance region;
* chart + overlays + annotation - plus the 2D legend, North arrow and caption;
* chase                - the camera behind the boat;
* video frame          - what `cse1 demo` renders per frame: chart + overlays + annotation
                         + a chase inset.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from cse1.guidance.overlays import Overlays, TargetShip
from cse1.viz import _gl
from cse1.viz.render import Renderer


def scenario_overlays() -> Overlays:
    obs = np.zeros((14, 14), dtype=bool)
    obs[4:6, 7] = obs[9, 2:5] = obs[11:13, 10:12] = True
    s = np.linspace(0, 1, 200)
    path = np.column_stack([1.5 + 39 * s, 40.5 - 39 * s + 4 * np.sin(3 * s)])
    k = np.linspace(0, 1, 1000)
    track = np.column_stack([1.5 + 10 * k, 40.5 - 8 * k + np.sin(9 * k)])
    return Overlays(
        obstacles=obs, target=(40.5, 1.5), waypoints=[[1.5, 40.5], [10, 35], [20, 20], [40.5, 1.5]],
        path=path, track=track, target_ships=(TargetShip(30, 12, 3 * np.pi / 4, radius=1.5),),
        target_ship_tracks=(np.array([[36, 6], [33, 9], [30, 12]]),), detection_radius=20.0,
        avoidance_regions=(np.array([[25, 10], [28, 10], [28, 16], [25, 16]]),),
    )


def _fps(fn, seconds: float) -> float:
    fn()  # warm-up
    n, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        fn()
        n += 1
    return n / (time.perf_counter() - t0)


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--width", type=int, default=640)
    ap.add_argument("--height", type=int, default=480)
    ap.add_argument("--seconds", type=float, default=3.0, help="time per measurement (default 3 s)")
    ap.add_argument("--json", help="also write the figures to this JSON file")
    args = ap.parse_args(argv)
    ov = scenario_overlays()
    pose = (11.5, 32.5, 2.4)
    rates = {}
    with Renderer(width=args.width, height=args.height) as r, \
         Renderer(width=2 * (args.width // 6), height=2 * (args.height // 6)) as small:
        cases = {
            "chart, bare": lambda: r.render(pose, view="chart", annotate=False),
            "chart + overlays": lambda: r.render(pose, view="chart", overlays=ov, annotate=False),
            "chart + overlays + annotation": lambda: r.render(pose, view="chart", overlays=ov),
            "chase": lambda: r.render(pose, view="chase", annotate=False),
            "video frame (with chase inset)": lambda: (r.render(pose, view="chart", overlays=ov),
                                                       small.render(pose, view="chase", overlays=ov, annotate=False)),
        }
        for name, fn in cases.items():
            rates[name] = _fps(fn, args.seconds)
    print(f"cse1 render benchmark  ({args.width} x {args.height}, MUJOCO_GL = {_gl.backend() or 'default'}, "
          f"{args.seconds:g} s per case)")
    base = rates["chart, bare"]
    for name, fps in rates.items():
        print(f"  {name:<34}{fps:7.1f} frames/s   ({fps / base:5.2f} x chart, bare)")
    result = {"width": args.width, "height": args.height, "backend": _gl.backend(),
              "frames_per_s": {k: round(v, 2) for k, v in rates.items()}}
    if args.json:
        with open(args.json, "w") as f:
            json.dump(result, f, indent=2)
    return result


if __name__ == "__main__":
    main()
