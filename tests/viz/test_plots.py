"""NE plots of the guidance picture, scenario snapshots and time series (cse1.viz.plots).

Checked against independent truth: the grid convention (cell (i, j) spans North [i dX, (i+1) dX],
East [j dY, (j+1) dY]), geometry computed here by hand, and the pixels of the rendered figure
located through ``ax.transData`` — never against stored images.
"""

from __future__ import annotations

import math

import matplotlib
import matplotlib.pyplot as plt  # noqa: E402  (cse1.viz.plots picks Agg when headless)
import numpy as np
import pytest

from cse1.errors import Cse1Error, NonFiniteError, ParameterError, ShapeError
from cse1.guidance.overlays import Overlays, TargetShip
from cse1.physics.sim import SimResult
from cse1.viz import style
from cse1.viz.plots import (
    HULL_BEAM,
    HULL_LENGTH,
    interpolate_poses,
    legend_handles,
    plot_overlays,
    plot_scenario_snapshots,
    plot_time_series,
)


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


def _by_gid(artists, gid):
    return [a for a in artists if a.get_gid() == gid]


def _wrap(a):
    return (np.asarray(a) + math.pi) % (2 * math.pi) - math.pi


def _render(fig) -> np.ndarray:
    fig.canvas.draw()
    return np.asarray(fig.canvas.buffer_rgba()).astype(float) / 255.0


def _pixel(ax, img, x_north, y_east) -> tuple[int, int]:
    """(row, col) of the image pixel showing the {n} point (x North, y East)."""
    disp_x, disp_y = ax.transData.transform((y_east, x_north))  # chart: horizontal = East
    return int(img.shape[0] - disp_y), int(disp_x)  # image rows run top to bottom


# --------------------------------------------------------------------------------------------
# obstructed cells: the grid convention, in data and in pixels
# --------------------------------------------------------------------------------------------

# a non-square grid with dX != dY, so swapping i and j (or dX and dY) moves the cell visibly
NX, NY, DX, DY = 5, 7, 2.0, 3.0
I, J = 1, 4  # the single obstructed cell: North [2, 4] m, East [12, 15] m


def _single_cell_chart():
    obs = np.zeros((NX, NY), bool)
    obs[I, J] = True
    fig, ax = plt.subplots(figsize=(5, 5), dpi=100)
    artists = plot_overlays(ax, Overlays(obstacles=obs, cell=(DX, DY)), legend=False)
    return fig, ax, artists


def test_single_obstructed_cell_has_the_right_data_extent():
    fig, ax, artists = _single_cell_chart()
    (coll,) = _by_gid(artists, "obstacle")
    paths = coll.get_paths()
    assert len(paths) == 1
    verts = paths[0].vertices  # chart coordinates (East, North)
    assert verts[:, 0].min() == pytest.approx(J * DY) and verts[:, 0].max() == pytest.approx((J + 1) * DY)
    assert verts[:, 1].min() == pytest.approx(I * DX) and verts[:, 1].max() == pytest.approx((I + 1) * DX)
    assert coll.get_transform() == ax.transData  # the vertices are data coordinates
    np.testing.assert_allclose(coll.get_facecolor()[0], style.rgba("obstacle"))
    # the whole map is in view, North up and East right
    x0, x1 = ax.get_xlim()
    y0, y1 = ax.get_ylim()
    assert x0 <= 0 and x1 >= NY * DY and y0 <= 0 and y1 >= NX * DX
    assert ax.get_xlabel() == "East y [m]" and ax.get_ylabel() == "North x [m]"
    assert ax.get_aspect() == 1.0


def test_single_obstructed_cell_lands_on_the_right_pixels():
    fig, ax, _ = _single_cell_chart()
    img = _render(fig)
    r, g, b, a = style.rgba("obstacle")
    expected = a * np.array([r, g, b]) + (1 - a) * 1.0  # over the white axes background
    is_obstacle = np.all(np.abs(img[:, :, :3] - expected) < 0.03, axis=2)
    # only inside the axes (antialiased tick labels have greys like the obstacle's)
    x0, y0, x1, y1 = ax.get_window_extent().extents
    inside = np.zeros_like(is_obstacle)
    inside[int(img.shape[0] - y1) + 2 : int(img.shape[0] - y0) - 2, int(x0) + 2 : int(x1) - 2] = True
    rows, cols = np.nonzero(is_obstacle & inside)
    assert rows.size > 100
    # the obstacle pixels fill exactly the cell's rectangle (to a pixel)
    top, left = _pixel(ax, img, (I + 1) * DX, J * DY)
    bottom, right = _pixel(ax, img, I * DX, (J + 1) * DY)
    assert abs(rows.min() - top) <= 1 and abs(rows.max() - bottom) <= 1
    assert abs(cols.min() - left) <= 1 and abs(cols.max() - right) <= 1
    # the centre has the obstacle colour; the mirrored cell (j, i) and the transposed-size cell do not
    rc, cc = _pixel(ax, img, (I + 0.5) * DX, (J + 0.5) * DY)
    assert is_obstacle[rc - 2 : rc + 3, cc - 2 : cc + 3].mean() > 0.5
    for x, y in (((J + 0.5) * DX, (I + 0.5) * DY), ((I + 0.5) * DY, (J + 0.5) * DX)):
        rm, cm = _pixel(ax, img, x, y)
        assert not is_obstacle[rm - 2 : rm + 3, cm - 2 : cm + 3].any()
    # North up: a point further North is higher in the image (smaller row); East is right
    assert _pixel(ax, img, 8.0, 5.0)[0] < _pixel(ax, img, 2.0, 5.0)[0]
    assert _pixel(ax, img, 5.0, 15.0)[1] > _pixel(ax, img, 5.0, 3.0)[1]


def test_obstacle_runs_cover_exactly_the_obstructed_cells():
    rng = np.random.default_rng(3)
    obs = rng.random((9, 13)) < 0.4
    fig, ax = plt.subplots()
    (coll,) = _by_gid(plot_overlays(ax, Overlays(obstacles=obs, cell=(1.5, 0.5)), legend=False), "obstacle")
    covered = np.zeros_like(obs, dtype=int)
    for path in coll.get_paths():
        v = path.vertices
        j0, j1 = np.rint([v[:, 0].min() / 0.5, v[:, 0].max() / 0.5]).astype(int)
        i0, i1 = np.rint([v[:, 1].min() / 1.5, v[:, 1].max() / 1.5]).astype(int)
        covered[i0:i1, j0:j1] += 1
    np.testing.assert_array_equal(covered, obs.astype(int))  # every obstructed cell once, no other


def test_large_grid_is_one_collection_of_merged_runs():
    # what keeps a 256 x 256 map fast (no wall-clock assert: busy machines): one PolyCollection,
    # a polygon per run of obstructed cells along a row, not an artist per cell
    obs = np.random.default_rng(0).random((256, 256)) < 0.5
    fig, ax = plt.subplots()
    plot_overlays(ax, Overlays(obstacles=obs, cell=(1.0, 1.0)))  # with a legend
    fig.canvas.draw()
    runs = int(np.sum(obs[:, 0]) + np.sum(obs[:, 1:] & ~obs[:, :-1]))
    assert len(ax.collections) == 1 and len(ax.patches) == 0
    assert len(ax.collections[0].get_paths()) == runs < obs.sum()
    plt.close(fig)


# --------------------------------------------------------------------------------------------
# target ships, detection region, legend
# --------------------------------------------------------------------------------------------


def test_target_ship_heading_east_has_its_bow_to_the_east():
    fig, ax = plt.subplots(figsize=(4, 4), dpi=100)
    ts = TargetShip(x=10.0, y=20.0, psi=math.pi / 2, radius=2.0)
    artists = plot_overlays(ax, Overlays(target_ships=(ts,)), legend=False)
    (hull,) = _by_gid(artists, "target_ship")
    ne = hull.get_xy()  # chart coordinates (East, North)
    bow = ne[np.argmax(ne[:, 0])]  # the easternmost vertex
    assert bow == pytest.approx([20.0 + ts.radius, 10.0])  # a bow tip, East of the centre, on the circle
    assert np.sum(np.isclose(ne[:, 0], bow[0])) == np.sum(np.all(np.isclose(ne, bow), axis=1))  # one point
    assert ne[:, 0].min() == pytest.approx(20.0 - ts.radius)  # stern West
    assert np.ptp(ne[:, 1]) == pytest.approx(2 * ts.radius * HULL_BEAM / HULL_LENGTH)  # beam North-South
    (circle,) = _by_gid(artists, "target_ship_radius")
    assert circle.center == pytest.approx((20.0, 10.0)) and circle.radius == pytest.approx(2.0)
    assert circle.get_linestyle() == "--"
    (arrow,) = _by_gid(artists, "target_ship_heading")
    fig.canvas.draw()
    centre_px = ax.transData.transform((20.0, 10.0))
    path = arrow.get_path()  # FancyArrowPatch.get_path: data coordinates
    tip = path.vertices[path.codes != path.CLOSEPOLY]  # (a CLOSEPOLY vertex is arbitrary)
    far = tip[np.argmax(np.hypot(*(tip - (20.0, 10.0)).T))]
    assert far[0] > 20.0 + ts.radius and far[1] == pytest.approx(10.0, abs=0.3)  # the arrow points East
    assert centre_px[0] < ax.transData.transform(far)[0]  # and right on the screen
    np.testing.assert_allclose(hull.get_edgecolor(), style.rgba("target_ship"))
    x0, x1 = ax.get_xlim()  # the view shows the TS (patches alone do not autoscale in matplotlib)
    y0, y1 = ax.get_ylim()
    assert x0 < 18.0 and x1 > 22.0 and y0 < 8.0 and y1 > 12.0


def test_target_ship_heading_north_and_south_west():
    fig, ax = plt.subplots()
    for psi, direction in ((0.0, (1.0, 0.0)), (-3 * math.pi / 4, (-math.sqrt(0.5), -math.sqrt(0.5)))):
        ts = TargetShip(x=0.0, y=0.0, psi=psi, radius=1.0)
        (hull,) = _by_gid(plot_overlays(ax, Overlays(target_ships=(ts,)), legend=False), "target_ship")
        ne = hull.get_xy()[:, ::-1]  # (North, East)
        along = ne @ np.array(direction)  # how far forward along the expected heading
        bow = ne[np.argmax(along)]
        assert bow == pytest.approx(direction)  # the foremost point is the bow tip, 1 radius ahead
        assert np.sum(np.isclose(along, along.max())) == 2  # (the outline is closed: tip listed twice)


def test_detection_circle_has_its_radius_around_the_own_ship():
    fig, ax = plt.subplots()
    own = np.array([5.0, -3.0, 0.4])
    artists = plot_overlays(ax, Overlays(detection_radius=20.0), own_pose=own)
    (disk,) = _by_gid(artists, "detection_region")
    assert disk.get_transform().contains_branch(ax.transData)  # drawn in data coordinates
    theta = np.linspace(0, 2 * np.pi, 50)  # the unit circle, mapped by the patch into data coordinates
    pts = disk.get_patch_transform().transform(np.column_stack([np.cos(theta), np.sin(theta)]))
    np.testing.assert_allclose(np.hypot(pts[:, 0] - own[1], pts[:, 1] - own[0]), 20.0, rtol=1e-12)
    assert disk.center == pytest.approx((own[1], own[0]))  # (East, North)
    np.testing.assert_allclose(disk.get_facecolor(), style.rgba("detection_region"))
    (hull,) = _by_gid(artists, "own_ship")  # the own ship outline at its pose, CSEI's length
    ne = hull.get_xy()
    assert np.hypot(*(ne[0] - (own[1], own[0]))) == pytest.approx(HULL_LENGTH / 2)
    # without an own pose there is no R_d to draw
    assert not _by_gid(plot_overlays(ax, Overlays(detection_radius=20.0)), "detection_region")


def test_all_elements_drawn_with_style_colours_and_legend_of_the_present_ones():
    fig, ax = plt.subplots()
    ov = Overlays(
        target=(40.5, 1.5),
        waypoints=[[0.0, 0.0], [10.0, 5.0], [20.0, 5.0]],
        path=[[0.0, 0.0], [5.0, 3.0], [10.0, 5.0]],
        track=[[0.0, 0.0], [1.0, 0.2]],
        avoidance_regions=([[0, 0], [1, 0], [0, 1]],),
    )
    artists = plot_overlays(ax, ov)
    (target,) = _by_gid(artists, "target")
    assert target.get_marker() == style.LEGEND["target"].marker
    assert (target.get_xdata()[0], target.get_ydata()[0]) == (1.5, 40.5)  # (East, North)
    (wp_path,) = _by_gid(artists, "wp_path")
    assert wp_path.get_linestyle() == "--"
    np.testing.assert_allclose(wp_path.get_ydata(), [0.0, 10.0, 20.0])
    (wps,) = _by_gid(artists, "waypoint")
    assert wps.get_marker() == "o"
    for name in ("target", "wp_path", "waypoint", "path", "track"):
        (a,) = _by_gid(artists, name)
        assert matplotlib.colors.to_rgba(a.get_color()) == pytest.approx(style.rgba(name))
    (region,) = _by_gid(artists, "avoidance_region")
    np.testing.assert_allclose(region.get_facecolor(), style.rgba("avoidance_region"))
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    drawn = ("target", "waypoint", "wp_path", "path", "track", "avoidance_region")
    want = {style.LEGEND[n].label for n in drawn}
    assert set(labels) == want and len(labels) == len(want)  # no entries of absent elements
    fig2, ax2 = plt.subplots()
    assert plot_overlays(ax2, Overlays()) == [] and ax2.get_legend() is None


def test_legend_handles_use_the_shared_legend():
    names = ["target", "obstacle", "wp_path", "target_ship"]
    handles = legend_handles(names)
    assert [h.get_label() for h in handles] == [style.LEGEND[n].label for n in names]
    assert handles[0].get_marker() == "*" and handles[0].get_linestyle() == "None"
    assert matplotlib.colors.to_rgba(handles[0].get_color()) == pytest.approx(style.rgba("target"))
    np.testing.assert_allclose(handles[1].get_facecolor(), style.rgba("obstacle"))
    assert handles[2].get_linestyle() == "--"
    assert len(legend_handles(list(style.LEGEND))) == len(style.LEGEND)
    assert len(legend_handles("track")) == 1
    with pytest.raises(ParameterError, match="no legend element 'nope'"):
        legend_handles(["track", "nope"])
    with pytest.raises(ParameterError, match="must be strings, got 3"):
        legend_handles([3])
    with pytest.raises(ParameterError, match="iterable"):
        legend_handles(5)


# --------------------------------------------------------------------------------------------
# snapshots
# --------------------------------------------------------------------------------------------


def _crossing_track():
    """x = t, y = 2 t, psi = 3 + 0.1 t (crosses +pi at t = 1.416), given wrapped to [-pi, pi)."""
    t = np.arange(0.0, 11.0)
    psi = 3.0 + 0.1 * t
    return t, np.column_stack([t, 2 * t, _wrap(psi)]), psi


def test_interpolate_poses_goes_the_short_way_across_pi():
    t, eta, psi_true = _crossing_track()
    tq = np.array([0.0, 1.5, 1.9, 4.25, 10.0])
    got = interpolate_poses(t, eta, tq)
    np.testing.assert_allclose(got[:, 0], tq)
    np.testing.assert_allclose(got[:, 1], 2 * tq)
    np.testing.assert_allclose(np.cos(got[:, 2]), np.cos(3.0 + 0.1 * tq), atol=1e-12)
    np.testing.assert_allclose(np.sin(got[:, 2]), np.sin(3.0 + 0.1 * tq), atol=1e-12)
    assert np.all((got[:, 2] >= -math.pi) & (got[:, 2] < math.pi))
    # a continuous (unwrapped) heading gives the same
    continuous = np.column_stack([eta[:, :2], psi_true])
    np.testing.assert_allclose(interpolate_poses(t, continuous, tq), got, atol=1e-12)
    assert interpolate_poses(t, eta, 1.5).shape == (1, 3)
    with pytest.raises(ParameterError, match=r"time 11\.0 s is outside"):
        interpolate_poses(t, eta, [1.0, 11.0])


def test_snapshots_draw_the_os_at_the_interpolated_pose_with_shared_limits():
    t, eta, _ = _crossing_track()
    calls = []

    def overlays_at(tk):
        calls.append(tk)
        return Overlays(target=(10.0, 20.0), target_ships=(TargetShip(x=5.0, y=tk, psi=math.pi / 2),),
                        detection_radius=3.0)

    snaps = [0.0, 1.5, 6.25, 10.0]
    fig = plot_scenario_snapshots(t, eta, overlays_at, snaps, ncols=2)
    assert calls == snaps
    axes = fig.axes
    assert len(axes) == 4
    assert [ax.get_title() for ax in axes] == ["t = 0 s", "t = 1.5 s", "t = 6.25 s", "t = 10 s"]
    assert len({ax.get_xlim() for ax in axes}) == 1 and len({ax.get_ylim() for ax in axes}) == 1
    x0, x1 = axes[0].get_xlim()
    y0, y1 = axes[0].get_ylim()
    assert x0 <= 0 and x1 >= 20 and y0 <= 0 and y1 >= 10  # the whole track is in every panel
    for ax, tk in zip(axes, snaps):
        (hull,) = [p for p in ax.patches if p.get_gid() == "own_ship"]
        ne = hull.get_xy()
        bow_e, bow_n = ne[0]
        heading = math.atan2(bow_e - 2 * tk, bow_n - tk)  # bow direction from the interpolated centre
        assert math.cos(heading - (3.0 + 0.1 * tk)) == pytest.approx(1.0, abs=1e-12)
        assert np.hypot(bow_e - 2 * tk, bow_n - tk) == pytest.approx(HULL_LENGTH / 2)
        (track,) = [ln for ln in ax.lines if ln.get_gid() == "track"]
        assert track.get_ydata()[-1] == pytest.approx(tk) and track.get_xdata()[-1] == pytest.approx(2 * tk)
        assert np.all(np.asarray(track.get_ydata()) <= tk + 1e-12)  # only the past
        (ts_hull,) = [p for p in ax.patches if p.get_gid() == "target_ship"]
        assert ts_hull.get_xy()[:, 1].mean() == pytest.approx(5.0, abs=0.1)  # the TS at that time
        (disk,) = [p for p in ax.patches if p.get_gid() == "detection_region"]
        assert disk.center == pytest.approx((2 * tk, tk)) and disk.radius == 3.0
    labels = {t.get_text() for t in fig.legends[0].get_texts()}
    assert style.LEGEND["own_ship"].label in labels and style.LEGEND["target"].label in labels
    assert style.LEGEND["obstacle"].label not in labels


def test_snapshot_default_layout_and_single_panel():
    t, eta, _ = _crossing_track()
    fig = plot_scenario_snapshots(t, eta, lambda tk: Overlays(), [2.0, 3.0, 4.0, 5.0, 6.0])
    assert len(fig.axes) == 5  # rows of 3, the unused sixth panel removed
    assert len({ax.get_subplotspec().colspan.start for ax in fig.axes}) == 3
    fig = plot_scenario_snapshots(t, eta, lambda tk: Overlays(), [5.0])
    assert len(fig.axes) == 1


# --------------------------------------------------------------------------------------------
# time series
# --------------------------------------------------------------------------------------------


def _result():
    t = np.linspace(0.0, 10.0, 21)
    psi = _wrap(3.0 + 0.2 * t)  # wrapped: jumps at +pi
    eta = np.column_stack([np.sin(t), 0.5 * t, psi])
    nu = np.column_stack([0.3 + 0 * t, 0.01 * t, 0.2 + 0 * t])
    tau = np.column_stack([np.ones_like(t), -0.1 * t, np.where(t < 5, 0.05, -0.05)])
    return SimResult(t=t, eta=eta, nu=nu, tau=tau)


def test_time_series_lines_carry_the_data_in_degrees_and_units():
    res = _result()
    fig = plot_time_series(res)
    by_label = {ax.get_ylabel(): ax for ax in fig.axes}
    assert set(by_label) == {
        "North x [m]", "East y [m]", "heading ψ [deg]",
        "surge u [m/s]", "sway v [m/s]", "yaw rate r [deg/s]",
        "surge force X [N]", "sway force Y [N]", "yaw moment N [N m]",
    }

    def data(label):
        (line,) = by_label[label].get_lines()
        np.testing.assert_allclose(line.get_xdata(), res.t)
        return np.asarray(line.get_ydata())

    np.testing.assert_allclose(data("heading ψ [deg]"), np.degrees(3.0 + 0.2 * res.t), atol=1e-9)  # no jumps
    assert np.all(np.abs(np.diff(data("heading ψ [deg]"))) < 10)
    np.testing.assert_allclose(data("yaw rate r [deg/s]"), np.degrees(0.2))
    np.testing.assert_allclose(data("North x [m]"), res.eta[:, 0])
    np.testing.assert_allclose(data("East y [m]"), res.eta[:, 1])
    np.testing.assert_allclose(data("sway v [m/s]"), res.nu[:, 1])
    np.testing.assert_allclose(data("yaw moment N [N m]"), res.tau[:, 2])
    assert by_label["yaw moment N [N m]"].get_lines()[0].get_drawstyle() == "steps-post"
    assert all(ax.get_xlabel() == "time t [s]" for ax in fig.axes if ax.get_subplotspec().is_last_row())
    fig = plot_time_series(res, what="nu")
    labels = sorted(ax.get_ylabel() for ax in fig.axes)
    assert labels == ["surge u [m/s]", "sway v [m/s]", "yaw rate r [deg/s]"]
    fig = plot_time_series(res, what=("tau", "eta"))
    assert fig.axes[0].get_ylabel() == "surge force X [N]"  # columns in the order asked


# --------------------------------------------------------------------------------------------
# bad input
# --------------------------------------------------------------------------------------------


def test_bad_inputs_raise_cse1_errors_naming_the_value():
    fig, ax = plt.subplots()
    with pytest.raises(ParameterError, match="ax must be a matplotlib Axes, got NoneType"):
        plot_overlays(None, Overlays())
    with pytest.raises(ParameterError, match="overlays must be a cse1.guidance.overlays.Overlays, got dict"):
        plot_overlays(ax, {"target": (1, 2)})
    with pytest.raises(ShapeError, match=r"own_pose must have shape \(3,\).*got \(4,\)"):
        plot_overlays(ax, Overlays(), own_pose=[1, 2, 3, 4])
    with pytest.raises(NonFiniteError, match="own_pose must be finite"):
        plot_overlays(ax, Overlays(), own_pose=[1, np.nan, 0])
    with pytest.raises(ParameterError, match="own_pose must be numbers"):
        plot_overlays(ax, Overlays(), own_pose="north")
    with pytest.raises(ParameterError, match="legend must be .* got 'somewhere'"):
        plot_overlays(ax, Overlays(), legend="somewhere")

    t, eta, _ = _crossing_track()
    ok = lambda tk: Overlays()  # noqa: E731
    with pytest.raises(ShapeError, match=r"eta must have shape \(n, 3\)"):
        plot_scenario_snapshots(t, eta[:, :2], ok, [1.0])
    with pytest.raises(ShapeError, match=r"times must have shape \(11,\) like eta, got \(10,\)"):
        plot_scenario_snapshots(t[:-1], eta, ok, [1.0])
    t_bad = t.copy()
    t_bad[3] = t_bad[2]
    with pytest.raises(ParameterError, match=r"strictly increasing.*times\[3\] = 2\.0"):
        plot_scenario_snapshots(t_bad, eta, ok, [1.0])
    with pytest.raises(ParameterError, match=r"time 12\.0 s is outside the samples \[0\.0, 10\.0\]"):
        plot_scenario_snapshots(t, eta, ok, [1.0, 12.0])
    with pytest.raises(ParameterError, match="overlays_at must be a callable"):
        plot_scenario_snapshots(t, eta, Overlays(), [1.0])
    with pytest.raises(ParameterError, match=r"overlays_at\(1\.0\) must return an Overlays, got NoneType"):
        plot_scenario_snapshots(t, eta, lambda tk: None, [1.0])
    with pytest.raises(ParameterError, match="ncols must be a positive integer, got 0"):
        plot_scenario_snapshots(t, eta, ok, [1.0], ncols=0)
    with pytest.raises(ShapeError, match="snapshot_times must be a non-empty"):
        plot_scenario_snapshots(t, eta, ok, [])
    with pytest.raises(NonFiniteError, match="eta must be finite"):
        plot_scenario_snapshots(t, np.where(eta == eta[2, 1], np.inf, eta), ok, [1.0])
    with pytest.raises(ParameterError, match="eta must be numbers"):
        interpolate_poses(t, [["a", "b", "c"]] * 11, 1.0)

    res = _result()
    with pytest.raises(ParameterError, match=r"unknown time series 'pose'.*\('eta', 'nu', 'tau'\)"):
        plot_time_series(res, what=("eta", "pose"))
    with pytest.raises(ParameterError, match="at least one"):
        plot_time_series(res, what=())
    with pytest.raises(ParameterError, match="names a group twice"):
        plot_time_series(res, what=("nu", "nu"))
    with pytest.raises(ParameterError, match="unknown time series 3"):
        plot_time_series(res, what=[3])
    with pytest.raises(ParameterError, match="result must be a cse1.physics.sim.SimResult, got tuple"):
        plot_time_series((res.t, res.eta))
    bad = SimResult(t=res.t, eta=res.eta[:-1], nu=res.nu, tau=res.tau)
    with pytest.raises(ShapeError, match=r"result.eta must have shape \(21, 3\) like result.t, got \(20, "):
        plot_time_series(bad)
    with pytest.raises(ShapeError, match=r"result.tau"):
        plot_time_series(SimResult(t=res.t, eta=res.eta, nu=res.nu, tau=res.tau[:, :2]))
    # tau is not checked when it is not plotted
    plot_time_series(SimResult(t=res.t, eta=res.eta, nu=res.nu, tau=np.zeros(0)), what="eta")
    # all of the above are catchable as the library's base error and as ValueError
    assert issubclass(ParameterError, Cse1Error) and issubclass(ShapeError, ValueError)
