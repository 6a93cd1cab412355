"""The GNC report: figures like the thesis' 6.5, a KPI table, and the video (``cse1 run --report``).

* :func:`plot_paths` — the NE chart of Fig. 6.5.3: map, TS track, each generator's path (the
  desired position p_d it was asked to follow) and the OS track, with a zoomed inset;
* :func:`plot_observer` — Fig. 6.5.1: measurements, estimates and truth of x, y, psi; estimated
  and true u, v, r; b_hat against the bias b;
* :func:`plot_control` — Fig. 6.5.2: commanded and achieved tau against the thrusters' reach,
  and the path parameter s' (2.2.4) with the planner's mode;
* :func:`kpi_table` — Table 6.5.2 side by side for each generator (and the thesis' values),
  plus the planner outcome, observer errors, thruster usage and speed, as Markdown;
* :func:`write_report` — all of them, ``kpis.json`` and ``video.mp4`` into one directory.

Plots are North up, East right; time series against t [s].
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from cse1.checks import json_safe
from cse1.errors import InputError, ParameterError
from cse1.systems.gnc import THESIS_TABLE_6_5_2, GNCLog
from cse1.viz import style

__all__ = ["kpi_table", "plot_control", "plot_observer", "plot_paths", "write_report"]

_GEN_COLOURS = {"pragmatic": (0.70, 0.10, 0.65, 1.0), "optimal": (0.10, 0.55, 0.45, 1.0),
                "slsqp": (0.55, 0.35, 0.10, 1.0)}


def _logs(logs) -> dict[str, GNCLog]:
    if isinstance(logs, GNCLog):
        return {logs.generator: logs}
    if not isinstance(logs, dict) or not logs or not all(isinstance(v, GNCLog) for v in logs.values()):
        raise ParameterError(f"logs must be a GNCLog or a non-empty dict of them, got {type(logs).__name__}")
    return logs


def plot_paths(logs, *, zoom: tuple | None = None):
    """The NE chart of Fig. 6.5.3 for one or several runs of the same scenario.

    Parameters
    ----------
    logs : GNCLog or dict {name: GNCLog}
    zoom : (x0, x1, y0, y1) [m], optional
        Region of the inset (North x0..x1, East y0..y1); default: 6 x 6 m around the point of
        the largest deviation of the first run after its first 30 s (the start-up).
    """
    from cse1.guidance.overlays import Overlays
    from cse1.viz.plots import plot_overlays, plt

    logs = _logs(logs)
    first = next(iter(logs.values()))
    sc = first.scenario
    fig, (ax, ins) = plt.subplots(1, 2, figsize=(12.5, 6.6), layout="constrained", width_ratios=(1.6, 1.0))
    ts_tracks = tuple(first.ts[:, m, :2] for m in range(first.ts.shape[1]))
    plot_overlays(ax, Overlays(obstacles=sc.obstacles, cell=sc.cell, target=sc.goal, target_ship_tracks=ts_tracks),
                  legend=False)
    nx, ny = sc.obstacles.shape
    X, Y = nx * sc.cell[0], ny * sc.cell[1]
    ax.plot([0, Y, Y, 0, 0], [0, 0, X, X, 0], "-", color="0.35", lw=0.8, label="workspace")  # its edge
    for m in range(first.ts.shape[1]):
        ax.plot(first.ts[0, m, 1], first.ts[0, m, 0], "o", color=style.rgba("target_ship"), ms=5)
    ax.plot(sc.start[1], sc.start[0], "s", color="k", ms=5, label="start")
    handles = []
    insets = []
    for name, log in logs.items():
        col = _GEN_COLOURS.get(name, style.rgba("path"))
        pd = np.where((log.mode == "path")[:, None], log.eta_d[:, :2], np.nan)
        h1, = ax.plot(pd[:, 1], pd[:, 0], "-", color=col, lw=1.6, label=f"path ({name})")
        h2, = ax.plot(log.eta[:, 1], log.eta[:, 0], "--", color=col, lw=1.0, alpha=0.9, label=f"OS track ({name})")
        handles += [h1, h2]
        insets.append((pd, log.eta, col))
    ax.set_title(f"{sc.name}: Bézier paths and OS tracks (cf. Fig. 6.5.3)", fontsize=10)
    if zoom is None:
        dev = np.where(first.t >= min(30.0, 0.5 * float(first.t[-1])), first.deviation(), np.nan)
        k = int(np.nanargmax(dev)) if np.isfinite(dev).any() else 0
        cx, cy = first.eta[k, 0], first.eta[k, 1]
        zoom = (cx - 3.0, cx + 3.0, cy - 3.0, cy + 3.0)
    for pd, eta, col in insets:
        ins.plot(pd[:, 1], pd[:, 0], "-", color=col, lw=1.4)
        ins.plot(eta[:, 1], eta[:, 0], "--", color=col, lw=1.0)
    ins.set_xlim(zoom[2], zoom[3])
    ins.set_ylim(zoom[0], zoom[1])
    ins.set_aspect("equal")
    ins.set_xlabel("East y [m]")
    ins.set_ylabel("North x [m]")
    ins.grid(True, alpha=0.3)
    ins.set_title(f"zoom: where the {next(iter(logs))} run deviates most (after 30 s)", fontsize=9)
    ax.indicate_inset_zoom(ins, edgecolor="0.4")
    ax.legend(handles=handles, loc="upper right", fontsize=8)
    return fig


def plot_observer(log: GNCLog):
    """Fig. 6.5.1: x, y, psi (measured, estimated, true); u, v, r (estimated, true); b_hat vs b."""
    from cse1.viz.plots import plt

    if not isinstance(log, GNCLog):
        raise ParameterError(f"log must be a GNCLog, got {type(log).__name__}")
    t = log.t
    fig, axes = plt.subplots(3, 3, figsize=(12, 7.5), layout="constrained", sharex=True)
    meas = np.isfinite(log.y[:, 0])
    step = max(1, int(meas.sum() // 1500))
    im = np.flatnonzero(meas)[::step]
    true_c, est_c, meas_c = "k", style.rgba("own_ship"), (0.6, 0.6, 0.6, 0.6)
    labels = (("x", "m"), ("y", "m"), ("psi", "deg"))
    for j, (lab, unit) in enumerate(labels):
        ax = axes[j, 0]
        if j == 2:
            yv = np.degrees(np.unwrap(log.eta[:, 2]))
            ym = yv[im] + np.degrees((log.y[im, 2] - log.eta[im, 2] + math.pi) % (2 * math.pi) - math.pi)
            ye = yv + np.degrees((log.eta_hat[:, 2] - log.eta[:, 2] + math.pi) % (2 * math.pi) - math.pi)
            ax.plot(t[im], ym, ".", ms=1.5, color=meas_c, label="measured")
            ax.plot(t, ye, color=est_c, lw=1.2, label="estimate")
            ax.plot(t, yv, color=true_c, lw=0.8, ls="--", label="true")
        else:
            ax.plot(t[im], log.y[im, j], ".", ms=1.5, color=meas_c, label="measured")
            ax.plot(t, log.eta_hat[:, j], color=est_c, lw=1.2, label="estimate")
            ax.plot(t, log.eta[:, j], color=true_c, lw=0.8, ls="--", label="true")
        ax.set_ylabel(f"{lab} [{unit}]")
    for j, (lab, unit) in enumerate((("u", "m/s"), ("v", "m/s"), ("r", "deg/s"))):
        ax = axes[j, 1]
        f = np.degrees if j == 2 else (lambda a: a)
        ax.plot(t, f(log.nu_hat[:, j]), color=est_c, lw=1.0, label="estimate")
        ax.plot(t, f(log.nu[:, j]), color=true_c, lw=0.8, ls="--", label="true")
        ax.set_ylabel(f"{lab} [{unit}]")
    b = np.asarray(log.params.bias)
    for j, (lab, unit) in enumerate((("b_1 (North)", "N"), ("b_2 (East)", "N"), ("b_3", "N m"))):
        ax = axes[j, 2]
        ax.plot(t, log.b_hat[:, j], color=est_c, lw=1.2, label="estimate b_hat")
        ax.axhline(b[j], color=true_c, lw=0.8, ls="--", label="bias b")
        ax.set_ylabel(f"{lab} [{unit}]")
    for ax in axes.flat:
        ax.grid(True, alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("time t [s]")
    axes[0, 0].set_title("pose (a)", fontsize=10)
    axes[0, 1].set_title("velocity (b)", fontsize=10)
    extra = " + current (in b_hat)" if log.params.current is not None else ""
    axes[0, 2].set_title("bias (c)" + extra, fontsize=10)
    axes[0, 0].legend(fontsize=7, loc="best")
    axes[0, 2].legend(fontsize=7, loc="best")
    fig.suptitle(f"{log.scenario.name} [{log.generator}]: observer (cf. Fig. 6.5.1)", fontsize=11)
    return fig


def plot_control(log: GNCLog):
    """Fig. 6.5.2: commanded and achieved tau with the thrusters' reach; s' and the mode."""
    from cse1.viz.plots import plt

    if not isinstance(log, GNCLog):
        raise ParameterError(f"log must be a GNCLog, got {type(log).__name__}")
    t = log.t
    fig, axes = plt.subplots(4, 1, figsize=(9, 8.5), layout="constrained", sharex=True)
    lim_c = (0.95, 0.55, 0.05, 1.0)
    for j, (lab, unit) in enumerate((("X", "N"), ("Y", "N"), ("N", "N m"))):
        ax = axes[j]
        ax.step(t, log.tau[:, j], where="post", color=style.rgba("own_ship"), lw=1.0, label="commanded")
        ax.step(t, log.tau_achieved[:, j], where="post", color="k", lw=0.6, ls="--", label="achieved")
        for sgn in (1, -1):
            ax.axhline(sgn * log.tau_max[j], color=lim_c, lw=1.0)
        ax.set_ylabel(f"{lab} [{unit}]")
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=7, loc="upper right")
    axes[0].set_title("commanded control forces and moment; orange: the thrusters' reach per axis", fontsize=10)
    ax = axes[3]
    s_prime = np.where(np.isfinite(log.s), log.s - np.floor(log.s), np.nan)
    ax.plot(t, s_prime, color=style.rgba("own_ship"), lw=1.0)
    ax.set_ylabel("s' [-]")
    ax.set_ylim(-0.05, 1.05)
    ax.grid(True, alpha=0.3)
    modes = {"dp": (0.85, 0.15, 0.12, 0.15), "evade": (0.95, 0.80, 0.15, 0.25)}
    for m, col in modes.items():
        on = log.mode == m
        if on.any():
            ax.fill_between(t, 0, 1, where=on, color=col, step="post", label=m, transform=ax.get_xaxis_transform())
    for tp, _, _ in log.paths[1:]:
        ax.axvline(tp, color="0.6", lw=0.6, ls=":")
    ax.set_title("path parameter s' (2.2.4); dotted: a new path (replan)", fontsize=10)
    ax.set_xlabel("time t [s]")
    fig.suptitle(f"{log.scenario.name} [{log.generator}]: control (cf. Fig. 6.5.2)", fontsize=11)
    return fig


# rows: (key, label, unit, scale, format)
_ROWS = (
    ("path_length", "Path length", "m", 1.0, "{:.1f}"),
    ("generator_time", "Computation time", "s", 1.0, "{:.1e}"),
    ("max_curvature", "Max curvature", "1/m", 1.0, "{:.2f}"),
    ("mean_deviation", "Average deviation (6.5.2a)", "m", 1.0, "{:.3f}"),
    ("max_deviation", "Max deviation (6.5.2b)", "m", 1.0, "{:.3f}"),
)


def _fmt(v, f="{:.3g}") -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "—"
    return f.format(v)


def kpi_table(logs) -> str:
    """A Markdown report: Table 6.5.2 for each run (with the thesis' values where it has them),
    then outcome, observer, thrusters and speed."""
    logs = _logs(logs)
    ks = {n: lg.kpis() for n, lg in logs.items()}
    names = list(ks)
    thesis_cols = [n for n in ("pragmatic", "optimal") if n in names]
    head = "| KPI | unit | " + " | ".join(names) + "".join(f" | thesis {n}" for n in thesis_cols) + " |"
    sep = "|---|---|" + "---|" * (len(names) + len(thesis_cols))
    lines = [f"# GNC run: {next(iter(logs.values())).scenario.name}", "",
             "## Table 6.5.2 (path generators)", "", head, sep]
    for key, label, unit, scale, f in _ROWS:
        row = [_fmt(ks[n][key] * scale, f) for n in names]
        row += [_fmt(THESIS_TABLE_6_5_2[key][0 if n == "pragmatic" else 1], f) for n in thesis_cols]
        lines.append(f"| {label} | {unit} | " + " | ".join(row) + " |")
    lines += ["", "Computation time: one call of the generator (eta_d and its s-derivatives to third order"
              " at one s), timed on the run's s values. Deviation: |p_d - p| while following a path.", "",
              "## Outcome, observer, thrusters, speed", "", "| figure | unit | " + " | ".join(names) + " |",
              "|---|---|" + "---|" * len(names)]

    def row(label, unit, fn):
        lines.append(f"| {label} | {unit} | " + " | ".join(fn(ks[n]) for n in names) + " |")

    row("target reached", "-", lambda k: "yes" if k["reached"] else "NO")
    row("time", "s", lambda k: _fmt(k["time"], "{:.1f}"))
    row("OS track length", "m", lambda k: _fmt(k["track_length"], "{:.1f}"))
    for m, s in enumerate(next(iter(logs.values())).scenario.ships):
        row(f"min distance to TS {m} ({s.name}); safe {_fmt(ks[names[0]]['safe_distance'], '{:.2f}')}", "m",
            lambda k, m=m: _fmt(k["min_distance"][m], "{:.2f}"))
    row("collisions", "-", lambda k: str(len(k["collisions"])))
    row("min clearance to a static obstacle", "m", lambda k: _fmt(k["min_obstacle_clearance"], "{:.2f}"))
    row("replans / paths generated", "-", lambda k: f"{k['replans']} / {k['paths']}")
    row("DP / evading", "s", lambda k: f"{k['dp_time']:.1f} / {k['evade_time']:.1f}")
    row("observer position error (rms)", "m", lambda k: _fmt(k["observer"]["position_rms"], "{:.3f}"))
    row("observer heading error (rms)", "deg", lambda k: _fmt(math.degrees(k["observer"]["heading_rms"]), "{:.2f}"))
    row("observer u, v, r error (rms)", "m/s, m/s, rad/s",
        lambda k: ", ".join(f"{v:.3f}" for v in k["observer"]["velocity_rms"]))
    row("b_hat at the end", "N, N, N m", lambda k: ", ".join(f"{v:.3f}" for v in k["observer"]["bias_final"]))
    row("tau out of the thrusters' reach", "% of steps", lambda k: f"{100 * k['thrusters']['infeasible_fraction']:.2f}")
    row("actuator at its limit", "% of steps", lambda k: f"{100 * k['thrusters']['saturated_fraction']:.2f}")
    row("mean abs(u) / u_max (VSP1 x, y, VSP2 x, y, BT)", "-",
        lambda k: ", ".join(f"{v:.2f}" for v in k["thrusters"]["mean_command"]))
    row("path (re)build time (mean)", "ms", lambda k: _fmt(1e3 * k["path_build_time"], "{:.1f}"))
    for b in next(iter(ks.values()))["block_time_per_step"]:
        row(f"time per step: {b}", "us", lambda k, b=b: f"{1e6 * k['block_time_per_step'][b]:.0f}")
    row("simulated / wall time", "x", lambda k: _fmt(k["realtime_factor"], "{:.1f}"))
    return "\n".join(lines) + "\n"


def write_report(logs, out_dir, *, prefix: str = "", video: bool = True, still: bool = False, fps: float = 20.0,
                 speed: float = 10.0, width: int = 640, height: int = 480,
                 progress: bool = False) -> dict[str, Path]:
    """Write the report of one or several GNC runs of a scenario into ``out_dir``.

    Files (each name preceded by ``prefix``): ``ne.png`` (Fig. 6.5.3), ``observer.png`` (6.5.1)
    and ``control.png`` (6.5.2) of the first run, ``kpis.md`` (:func:`kpi_table`),
    ``kpis.json`` (every run's :meth:`GNCLog.kpis` and the thesis' Table 6.5.2), and
    ``video.mp4`` of the first run (offscreen MuJoCo via OSMesa, ``speed`` times real time;
    ``still=True`` also saves its middle frame as ``still.png``). Returns {kind: path}.
    """
    from cse1.viz.plots import plt

    logs = _logs(logs)
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"cannot create the report directory {str(out)!r}: {exc.strerror or exc}") from None
    first = next(iter(logs.values()))
    files: dict[str, Path] = {}
    for kind, make in (("ne", lambda: plot_paths(logs)), ("observer", lambda: plot_observer(first)),
                       ("control", lambda: plot_control(first))):
        fig = make()
        p = out / f"{prefix}{kind}.png"
        fig.savefig(p, dpi=110)
        plt.close(fig)
        files[kind] = p
    md = out / f"{prefix}kpis.md"
    md.write_text(kpi_table(logs), encoding="utf-8")
    files["kpis_md"] = md
    js = out / f"{prefix}kpis.json"
    js.write_text(json.dumps(json_safe({"scenario": first.scenario.name,
                                      "runs": {n: lg.kpis() for n, lg in logs.items()},
                                      "thesis_table_6_5_2": {k: {"pragmatic": v[0], "optimal": v[1]}
                                                             for k, v in THESIS_TABLE_6_5_2.items()}}),
                             indent=2) + "\n", encoding="utf-8")
    files["kpis_json"] = js
    if video:
        from cse1.viz.render import VideoWriter, frame_times, render_frames

        vp = out / f"{prefix}video.mp4"
        middle = len(frame_times(float(first.t[0]), float(first.t[-1]), fps, speed)) // 2
        n = 0
        with VideoWriter(vp, fps=fps) as w:
            for frame in render_frames(first.run, fps=fps, speed=speed, view="chart",
                                       overlays_at=lambda t, eta: first.overlays_at(t), width=width,
                                       height=height, inset="chase", progress="rendering" if progress else None):
                w.append(frame)
                if still and n == middle:
                    from PIL import Image

                    sp = out / f"{prefix}still.png"
                    Image.fromarray(frame).save(sp)
                    files["still"] = sp
                n += 1
        files["video"] = vp
    return files
