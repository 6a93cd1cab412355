"""The planner evaluation of the thesis (6.4): Table 6.4.2 and Figs. 6.4.2/6.4.3 reproduced.

:func:`evaluation_kpis` runs the four strategies of :data:`COMBINATIONS` (straight-line or
kinematic primitives, Euclidean or neural heuristic) of :func:`cse1.guidance.hybrid_astar.plan`
on the evaluation map (:func:`cse1.systems.scenarios.evaluation_map`); :func:`format_kpi_table`
prints them beside :data:`THESIS_TABLE_6_4_2`; :func:`plot_search_tree` and
:func:`plot_evaluation` draw the search trees. Docs: ``docs/hybrid_astar.md``.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from cse1 import checks
from cse1.errors import ParameterError
from cse1.guidance.binn import BINN
from cse1.guidance.hybrid_astar import (
    HybridAStarParams,
    PlanResult,
    plan,
    primitive_collides,
    primitive_point,
)

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = ["THESIS_TABLE_6_4_2", "COMBINATIONS", "evaluation_kpis", "format_kpi_table", "plot_search_tree",
           "plot_evaluation", "TREE_RGBA", "CUT_RGBA"]

#: Table 6.4.2 as printed: (primitives, heuristic) -> (path length m, time s, turns rad).
THESIS_TABLE_6_4_2: dict[tuple[str, str], tuple[float, float, float]] = {
    ("straight", "euclidean"): (81.50, 2.59e-5, 5.58),
    ("straight", "neural"): (81.50, 3.55e-5, 5.58),
    ("kinematic", "euclidean"): (61.62, 6.34e-5, 5.42),
    ("kinematic", "neural"): (60.07, 3.29e-4, 5.35),
}


#: The four combinations of Table 6.4.2, in its column order.
COMBINATIONS: tuple[tuple[str, str], ...] = (
    ("straight", "euclidean"),
    ("straight", "neural"),
    ("kinematic", "euclidean"),
    ("kinematic", "neural"),
)


def _binn_activity(occupancy: np.ndarray, cell, goal) -> np.ndarray | None:
    """Steady state of the BINN (:class:`cse1.guidance.binn.BINN`, its default parameters) for the map."""
    dX, dY = cell
    target = (int(goal[0] // dX), int(goal[1] // dY))
    return np.asarray(BINN(occupancy.shape, cell=cell).steady_state(occupancy, target), dtype=float)


def evaluation_kpis(
    activity: ArrayLike | None = None, params: HybridAStarParams | None = None, *, repeats: int = 5,
    **overrides: Any
) -> dict[tuple[str, str], PlanResult | None]:
    """KPIs of the four strategies on the reconstructed evaluation map, like Table 6.4.2.

    Parameters
    ----------
    activity : (14, 14) array, optional
        Neural activity of the map for the neural heuristic; None: the steady state of
        :class:`cse1.guidance.binn.BINN` with its default parameters, if ``cse1.guidance.binn`` exists (else the
        neural entries are None).
    params : HybridAStarParams, optional
    repeats : int
        Each search is run this many times; the result with the shortest computation time is
        kept (elapsed time, 4.2.6, is noisy at the scale of a millisecond).
    **overrides
        Fields of :class:`HybridAStarParams` to change.

    Returns
    -------
    dict
        (primitives, heuristic) -> PlanResult (or None for "neural" without a landscape), in
        the column order of Table 6.4.2. :func:`format_kpi_table` prints it.
    """
    from cse1.systems.scenarios import evaluation_map

    occ, cell, start, goal = evaluation_map()
    repeats = checks.integer(repeats, "repeats", 1)
    z = _binn_activity(occ, cell, goal) if activity is None else np.asarray(activity, dtype=float)
    out: dict[tuple[str, str], PlanResult | None] = {}
    for prim, heur in COMBINATIONS:
        if heur == "neural" and z is None:
            out[(prim, heur)] = None
            continue
        best_res = None
        for _ in range(repeats):
            res = plan(occ, cell, start, goal, prim, heur, activity=z if heur == "neural" else None,
                       params=params, **overrides)
            if best_res is None or res.computation_time < best_res.computation_time:
                best_res = res
        out[(prim, heur)] = best_res
    return out


def format_kpi_table(results: dict[tuple[str, str], PlanResult | None], *, thesis: bool = True) -> str:
    """A Markdown table of the KPIs (4.2.6) like Table 6.4.2, with the printed values beside.

    Parameters
    ----------
    results : dict
        As returned by :func:`evaluation_kpis`.
    thesis : bool
        Add the values of Table 6.4.2 as printed (a different, unpublished map; for scale).
    """
    keys = [k for k in COMBINATIONS if k in results] + [k for k in results if k not in COMBINATIONS]
    head = "| KPI | unit | " + " | ".join(f"{p} / {h}" for p, h in keys) + " |"
    sep = "|---|---|" + "---|" * len(keys)
    rows = [head, sep]

    def cell_of(k, attr, fmt):
        r = results[k]
        if r is None:
            return "n/a (no landscape)"
        if not r.found and attr != "expanded":
            return f"not found ({r.reason})"
        return format(getattr(r, attr), fmt)

    for label, unit, attr, fmt in (
        ("Path length", "m", "path_length", ".2f"),
        ("Computation time", "s", "computation_time", ".3g"),
        ("Accumulated turns", "rad", "accumulated_turns", ".2f"),
        ("Nodes expanded", "-", "expanded", "d"),
    ):
        rows.append(f"| {label} | {unit} | " + " | ".join(cell_of(k, attr, fmt) for k in keys) + " |")
    if thesis:
        for idx, (label, unit, fmt) in enumerate(
            (("Table 6.4.2: path length", "m", ".2f"), ("Table 6.4.2: time", "s", ".3g"),
             ("Table 6.4.2: turns", "rad", ".2f"))
        ):
            vals = [format(THESIS_TABLE_6_4_2[k][idx], fmt) if k in THESIS_TABLE_6_4_2 else "" for k in keys]
            rows.append(f"| {label} | {unit} | " + " | ".join(vals) + " |")
    return "\n".join(rows)


#: Colour of the search-tree edges (not a legend element of cse1.viz.style: a light neutral).
TREE_RGBA = (0.45, 0.50, 0.58, 0.55)
#: Colour of path primitives that cut an obstructed cell (possible with collision="thesis").
CUT_RGBA = (0.90, 0.05, 0.05, 1.0)


def plot_search_tree(
    ax: Axes, result: PlanResult, occupancy: ArrayLike, cell: ArrayLike, *, title: str | None = None,
    legend: bool = True
) -> list:
    """Draw a search tree and its path on a North-up chart, like Figs. 6.4.2/6.4.3.

    Parameters
    ----------
    ax : matplotlib Axes
        Gets the chart layout of :func:`cse1.viz.plots.plot_overlays` (East right, North up).
    result : PlanResult
    occupancy : (nx, ny) bool array, cell : (dX, dY)
        The map the search ran on (drawn with :func:`cse1.viz.plots.plot_overlays`, with the
        target, the waypoints and the WP path of the result, and the own ship at the start).
    title : str, optional
        Axes title; default: strategy and KPIs.
    legend : bool
        Add a legend (the shared legend of :mod:`cse1.viz.style` plus "search tree").

    Returns
    -------
    list of matplotlib artists
        As :func:`cse1.viz.plots.plot_overlays`, plus the tree (gid ``"search_tree"``, a
        LineCollection of every primitive that entered OPEN, arcs drawn as arcs) and the path
        along the primitives in bold (gid ``"path"``).
    """
    from matplotlib.collections import LineCollection
    from matplotlib.lines import Line2D

    from cse1.guidance.overlays import Overlays
    from cse1.viz import plots, style

    if not isinstance(result, PlanResult):
        raise ParameterError(f"result must be a PlanResult, got {type(result).__name__}")
    occ = checks.occupancy_grid(occupancy)
    ov = Overlays(obstacles=occ, cell=checks.cell_size(cell), target=result.goal,
                  waypoints=result.waypoints if result.found else None)
    artists = plots.plot_overlays(ax, ov, own_pose=result.start, legend=False)
    lines = [p[:, ::-1] for p in result.tree_polylines()]
    coll = LineCollection(lines, colors=[TREE_RGBA], linewidths=0.6, zorder=1.9)
    coll.set_gid("search_tree")
    ax.add_collection(coll, autolim=True)
    artists.append(coll)
    cuts = 0
    if result.found and result.primitives.shape[0]:
        pts = result.sample_path(0.05)
        (ln,) = ax.plot(pts[:, 1], pts[:, 0], color=style.rgba("path"), linewidth=2.6, zorder=2.5)
        ln.set_gid("path")
        artists.append(ln)
        # primitives of the path that the exact check rejects (only with collision="thesis")
        tol, dc = result.params.contact_tol, checks.cell_size(cell)
        for prim in result.primitives:
            x0, y0, psi0, kappa, length = (float(v) for v in prim)
            if primitive_collides(occ, dc, x0, y0, psi0, kappa, length, tol):
                seg = np.array([primitive_point(x0, y0, psi0, kappa, s)
                                for s in np.linspace(0.0, length, max(1, math.ceil(length / 0.05)) + 1)])
                (bad,) = ax.plot(seg[:, 1], seg[:, 0], color=CUT_RGBA, linewidth=3.2, zorder=2.6)
                bad.set_gid("collision")
                artists.append(bad)
                cuts += 1
    if title is None:
        title = f"{result.primitives_kind}, {result.heuristic}: "
        if result.found:
            title += (f"{result.path_length:.1f} m, {result.accumulated_turns:.2f} rad, "
                      f"{result.expanded} expanded, {1e3 * result.computation_time:.1f} ms")
        else:
            title += f"not found ({result.reason}), {result.expanded} expanded"
    ax.set_title(title, fontsize=8)
    if legend:
        names = ["obstacle", "target", "own_ship"] + (["waypoint", "wp_path", "path"] if result.found else [])
        handles = plots.legend_handles(names)
        handles.append(Line2D([], [], color=TREE_RGBA, linewidth=0.8, label="search tree"))
        if cuts:
            handles.append(Line2D([], [], color=CUT_RGBA, linewidth=2.5, label="cuts an obstructed cell"))
        ax.legend(handles=handles, fontsize=6, loc="upper right", framealpha=0.85)
    return artists


def plot_evaluation(
    results: dict[tuple[str, str], PlanResult | None] | None = None, *, thesis_check: bool = True
) -> tuple[Figure, Figure]:
    """Figures like 6.4.2 (straight-line) and 6.4.3 (kinematics-based) on the evaluation map.

    Parameters
    ----------
    results : dict, optional
        As returned by :func:`evaluation_kpis` (computed if None).
    thesis_check : bool
        Add to the straight-line figure a panel (c): the Euclidean search with the thesis'
        Bresenham-style check (``collision="thesis"``), path primitives that cut an obstructed
        cell in red (the failure of Fig. 6.4.2b).

    Returns
    -------
    (Figure, Figure)
        Each with (a) the Euclidean and (b) the neural heuristic's search tree and path; a
        missing neural result leaves its panel with a note.
    """
    import matplotlib.pyplot as plt

    from cse1.systems.scenarios import evaluation_map
    from cse1.viz import plots  # noqa: F401  (picks the Agg backend when headless, before any figure)

    if results is None:
        results = evaluation_kpis(repeats=1)
    occ, cell, start, goal = evaluation_map()
    figs = []
    for prim, name in (("straight", "Fig. 6.4.2"), ("kinematic", "Fig. 6.4.3")):
        panels = [("euclidean", "a", results.get((prim, "euclidean"))), ("neural", "b", results.get((prim, "neural")))]
        if prim == "straight" and thesis_check:
            any_res = next((r for r in results.values() if r is not None), None)
            params = any_res.params if any_res is not None else None
            res_c = plan(occ, cell, start, goal, "straight", "euclidean", params=params, collision="thesis")
            panels.append(("euclidean, thesis' check", "c", res_c))
        fig, axes = plt.subplots(1, len(panels), figsize=(5.5 * len(panels), 5.6), layout="constrained")
        for ax, (heur, tag, res) in zip(axes, panels):
            if res is None:
                ax.text(0.5, 0.5, "no neural landscape\n(cse1.guidance.binn not available)", ha="center",
                        va="center", transform=ax.transAxes)
                ax.set_axis_off()
                continue
            plot_search_tree(ax, res, occ, cell, legend=True)
            extra = " [collision='thesis']" if res.params.collision == "thesis" else ""
            ax.set_title(f"({tag}) " + ax.get_title() + extra, fontsize=8)
        what = "straight-line" if prim == "straight" else "kinematics-based"
        fig.suptitle(f"Hybrid A* search trees, {what} primitives (like {name}; reconstructed map)", fontsize=10)
        figs.append(fig)
    return figs[0], figs[1]
