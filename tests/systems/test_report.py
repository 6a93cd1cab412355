"""The GNC report (cse1.systems.report) and ``cse1 run --loop gnc / --report``: every file is written
and says what the runs measured; bad command lines fail with a clear message."""

from __future__ import annotations

import functools
import json

import numpy as np
import pytest

from cse1.cli import main
from cse1.errors import ParameterError
from cse1.systems.gnc import GNCParams, compare_generators
from cse1.systems.report import kpi_table, plot_control, plot_observer, plot_paths, write_report

PNG = b"\x89PNG\r\n\x1a\n"


@functools.lru_cache(maxsize=None)
def _short():
    """The first 30 s of gnc_crossing with both generators."""
    return compare_generators("gnc_crossing", ("pragmatic", "optimal"), params=GNCParams(), T_max=30.0)


def test_write_report_files_and_their_content(tmp_path):
    logs = _short()
    files = write_report(logs, tmp_path / "rep", video=True, still=True, fps=2, speed=10, width=160, height=120)
    assert set(files) == {"ne", "observer", "control", "kpis_md", "kpis_json", "video", "still"}
    for kind in ("ne", "observer", "control", "still"):
        assert files[kind].read_bytes()[:8] == PNG
    from cse1.viz.render import frame_times, video_frame_count

    assert video_frame_count(files["video"]) == len(frame_times(0.0, 30.0, 2, 10)) == 7
    data = json.loads(files["kpis_json"].read_text())
    assert data["scenario"] == "gnc_crossing" and set(data["runs"]) == {"pragmatic", "optimal"}
    for g, lg in logs.items():
        k = lg.kpis()
        assert data["runs"][g]["mean_deviation"] == pytest.approx(k["mean_deviation"])
        assert data["runs"][g]["path_length"] == pytest.approx(k["path_length"])
        assert data["runs"][g]["time"] == pytest.approx(30.0)
    assert data["thesis_table_6_5_2"]["path_length"] == {"pragmatic": 59.4, "optimal": 59.3}
    md = files["kpis_md"].read_text()
    assert md == kpi_table(logs)


def test_kpi_table_rows_are_the_measured_values():
    logs = _short()
    md = kpi_table(logs)
    lines = md.splitlines()
    head = next(x for x in lines if x.startswith("| KPI |"))
    assert head == "| KPI | unit | pragmatic | optimal | thesis pragmatic | thesis optimal |"
    row = next(x for x in lines if x.startswith("| Average deviation"))
    cells = [c.strip() for c in row.strip("|").split("|")]
    p, o = (lg.kpis()["mean_deviation"] for lg in logs.values())
    assert cells[2] == f"{p:.3f}" and cells[3] == f"{o:.3f}" and cells[4] == "0.065"
    assert any(x.startswith("| target reached | - | NO | NO |") for x in lines)  # 30 s is too short
    assert any("min distance to TS 0 (GW)" in x for x in lines)
    for b in ("observer", "planner", "generator", "controller", "allocation", "physics"):
        assert any(x.startswith(f"| time per step: {b} |") for x in lines)


def test_figures_show_the_logged_signals():
    from cse1.viz.plots import plt

    logs = _short()
    lg = logs["pragmatic"]
    fig = plot_observer(lg)
    axes = fig.axes
    assert len(axes) == 9
    # panel (x): the estimate line is eta_hat[:, 0] against t
    est = [ln for ln in axes[0].get_lines() if ln.get_label() == "estimate"][0]
    np.testing.assert_allclose(est.get_xdata(), lg.t)
    np.testing.assert_allclose(est.get_ydata(), lg.eta_hat[:, 0])
    # panel (b_1): the dashed bias line sits at b = 0.3 N
    bias = [ln for ln in axes[2].get_lines() if ln.get_label() == "bias b"][0]
    assert np.allclose(bias.get_ydata(), 0.3)
    plt.close(fig)
    fig = plot_control(lg)
    lim = [ln for ln in fig.axes[0].get_lines() if np.allclose(ln.get_ydata(), lg.tau_max[0])]
    assert lim, "no line at the thrusters' surge reach"
    assert lg.tau_max[0] == pytest.approx(2.06)
    plt.close(fig)
    fig = plot_paths(logs)
    ax = fig.axes[0]
    assert ax.get_xlabel() == "East y [m]" and ax.get_ylabel() == "North x [m]"  # North up, East right
    track = [ln for ln in ax.get_lines() if ln.get_label() == "OS track (optimal)"][0]
    np.testing.assert_allclose(track.get_xdata(), logs["optimal"].eta[:, 1])
    np.testing.assert_allclose(track.get_ydata(), logs["optimal"].eta[:, 0])
    plt.close(fig)
    with pytest.raises(ParameterError, match="GNCLog"):
        plot_observer("not a log")
    with pytest.raises(ParameterError, match="logs"):
        kpi_table({})


def test_cli_run_gnc_report(tmp_path, capsys):
    rep = tmp_path / "r"
    assert main(["run", "gnc_crossing", "--report", str(rep), "--T-max", "5", "--generator", "pragmatic",
                 "--no-video", "--no-progress", "--json", str(tmp_path / "k.json")]) == 0
    out = capsys.readouterr().out
    assert "full GNC loop on MuJoCo" in out and "GNC 'gnc_crossing' (pragmatic generator)" in out
    for name in ("ne.png", "observer.png", "control.png", "kpis.md", "kpis.json"):
        assert (rep / name).is_file() and str(rep / name) in out
    assert not (rep / "video.mp4").exists()
    data = json.loads((tmp_path / "k.json").read_text())
    assert data["loop"] == "gnc" and list(data["runs"]) == ["pragmatic"]


def test_cli_run_gnc_with_a_current(tmp_path, capsys):
    js = tmp_path / "k.json"
    gif = tmp_path / "v.gif"
    assert main(["run", "evaluation", "--loop", "gnc", "--generator", "pragmatic", "--current", "0.03,90",
                 "--T-max", "3", "--no-progress", "--json", str(js), "--video", str(gif), "--fps", "2",
                 "--speed", "1.5", "--width", "160", "--height", "120"]) == 0
    assert json.loads(js.read_text())["runs"]["pragmatic"]["time"] == pytest.approx(3.0)
    from cse1.viz.render import video_frame_count

    assert video_frame_count(gif) == 5  # t = 0, 0.75, ..., 3 s
    from cse1.cli import _parse_current

    c = _parse_current("0.03,90")
    np.testing.assert_allclose(c.velocity_ne(), (0.0, 0.03), atol=1e-15)  # flowing East


@pytest.mark.parametrize("argv,msg", [
    (["run", "head_on", "--loop", "los", "--report", "x"], "--report needs the full GNC loop"),
    (["run", "head_on", "--generator", "optimal"], "--generator and --current belong"),
    (["run", "head_on", "--loop", "gnc", "--current", "fast"], "--current must be SPEED,DIRECTION"),
    (["run", "head_on", "--loop", "gnc", "--current=-1,0"], "speed"),
])
def test_cli_run_gnc_bad_input(argv, msg, capsys):
    assert main(argv) == 2
    assert msg in capsys.readouterr().err


def test_kpi_table_is_well_formed_markdown():
    md = kpi_table(_short())
    for line in md.splitlines():
        if line.startswith("|"):
            # every table row has as many cells as its table's header
            assert line.endswith("|"), line
    blocks = [b for b in md.split("\n\n") if b.startswith("|")]
    for b in blocks:
        rows = b.splitlines()
        n = rows[0].count("|")
        assert all(r.count("|") == n for r in rows), b
