"""Command line of cse1: ``cse1 <command> ...`` (also ``python -m cse1``).

Commands: ``demo`` (the manoeuvring trials, then the autonomous transit of 6.5 through the full
GNC loop, with its report and video), ``video`` (a video of ``demo``, ``turning`` or
``zigzag``), ``grade`` (a student's notebook, or ``--folder`` into a CSV), ``run`` (an
encounter scenario with the planner and LOS, or ``--loop gnc`` through the full GNC loop),
``sweep`` (a Monte Carlo COLREGs sweep) and ``course build`` (the student notebooks). Exit 0
when a command completes, whatever the outcome (score, verdicts); 2 for bad input or what
cannot be graded. Each command is a ``_cmd_<name>(args) -> int`` registered in
:func:`build_parser`, so new commands are one subparser and one function. Options and
outputs: ``docs/cli.md``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Sequence

from cse1 import __version__
from cse1.checks import json_safe

__all__ = ["main", "build_parser", "DemoSettings", "demo_settings"]


@dataclass(frozen=True)
class DemoSettings:
    """Inputs of the demo trials.

    The zig-zag runs at the thesis' cruise speed (0.2 m/s, section 6.2.1). The turning circle
    runs faster (1.0 N forward thrust, about 0.58 m/s, 8 kn at full scale): at 0.2 m/s this hull
    slides so far out of the turn (Y_r = -7.25 against Y_v = -1.33 in Table A.2) that its
    transfer is strongly negative and the figures read oddly; see ``docs/manoeuvres.md``.

    Attributes
    ----------
    dt : float
        Physics time step [s].
    speed_command : float
        Total forward VSP thrust of the zig-zag [N] (0.15 N: about 0.2 m/s).
    turning_speed_command : float
        Total forward VSP thrust of the turning circle [N].
    turn_command : float
        Yaw moment of the turning circle [N m], to starboard.
    delta : float
        'Rudder' yaw moment of the zig-zag [N m].
    psi_switch_deg : float
        Zig-zag switching heading [deg].
    approach_time : float
        Straight run before each trial [s].
    zigzag_heading : float
        Initial heading of the zig-zag [rad] (East, so that its track lies across the page).
    """

    dt: float = 0.01
    speed_command: float = 0.15
    turning_speed_command: float = 1.0
    turn_command: float = 0.1
    delta: float = 0.3
    psi_switch_deg: float = 10.0
    approach_time: float = 10.0
    zigzag_heading: float = math.pi / 2


def demo_settings(quick: bool) -> DemoSettings:
    """The demo's settings; ``quick`` uses a coarser step and a short approach (for tests)."""
    return DemoSettings(dt=0.02, approach_time=2.0) if quick else DemoSettings()


def _run_trials(settings: DemoSettings, progress: bool, which=("turning", "zigzag")):
    """Run the demo's trials on the MuJoCo physics; returns {name: result}."""
    from cse1.physics.manoeuvres import turning_circle, zigzag
    from cse1.physics.sim import Simulator

    out = {}
    with Simulator(dt=settings.dt) as sim:
        if "turning" in which:
            out["turning"] = turning_circle(
                sim, settings.turning_speed_command, settings.turn_command,
                approach_time=settings.approach_time, progress=progress,
            )
        if "zigzag" in which:
            out["zigzag"] = zigzag(
                sim, settings.delta, settings.psi_switch_deg, settings.speed_command,
                eta0=(0.0, 0.0, settings.zigzag_heading), approach_time=settings.approach_time, progress=progress,
            )
    return out


def _trial_overlays(trial):
    """Overlays of a trial video: the approach course as a WP path, start and execute as WPs."""
    import numpy as np

    from cse1.guidance.overlays import Overlays

    res = trial.sim
    k = int(np.searchsorted(res.t, trial.t_execute))
    start, execute = res.eta[0, :2], res.eta[k, :2]
    psi0 = res.eta[k, 2]
    ahead = execute + 3.0 * np.array([np.cos(psi0), np.sin(psi0)])
    ov = Overlays(waypoints=np.vstack([start, execute, ahead]))
    return lambda t, eta: ov


def _write_trial_video(path, trials, *, fps, speed, view, inset, width, height, progress, still=None):
    """Render the trials one after the other into one video; optionally save a still."""
    from cse1.viz.render import VideoWriter, render_frames

    n = 0
    with VideoWriter(path, fps=fps) as w:
        for name, trial in trials.items():
            last = None
            for frame in render_frames(
                trial.sim, fps=fps, speed=speed, view=view, overlays_at=_trial_overlays(trial),
                width=width, height=height, inset=inset, progress=f"rendering {name}" if progress else None,
            ):
                w.append(frame)
                last = frame
                n += 1
            if still is not None and name == "turning" and last is not None:
                from PIL import Image

                Image.fromarray(last).save(still)
    return n


def _cmd_demo(args: argparse.Namespace) -> int:
    settings = demo_settings(args.quick)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    progress = not args.no_progress
    print(f"cse1 demo{' (quick)' if args.quick else ''}: manoeuvring trials on the MuJoCo physics, dt = {settings.dt} s")
    trials = _run_trials(settings, progress)
    turning, zz = trials["turning"], trials["zigzag"]
    print(turning.summary())
    print(zz.summary())

    from cse1.viz.plots import plot_manoeuvres, plt

    fig = plot_manoeuvres(turning, zz)
    png = out / "demo_manoeuvres.png"
    fig.savefig(png, dpi=110)
    plt.close(fig)
    figures = {
        "cse1_version": __version__,
        "settings": asdict(settings),
        "turning_circle": turning.to_dict(),
        "zigzag": zz.to_dict(),
    }
    js = out / "demo_figures.json"
    js.write_text(json.dumps(json_safe(figures), indent=2) + "\n")
    written = [png, js]
    # the main job: the autonomous transit of thesis 6.5 with the full GNC loop on MuJoCo,
    # pragmatic and optimal generators side by side
    from cse1.systems.gnc import GNCParams, run_gnc
    from cse1.systems.report import write_report

    q = args.quick
    T_max = 40.0 if q else None
    print("the full GNC loop on MuJoCo: scenario gnc_crossing (thesis 6.5), pragmatic and optimal generators")
    logs = {g: run_gnc("gnc_crossing", params=GNCParams(generator=g), T_max=T_max, progress=progress)
            for g in ("pragmatic", "optimal")}
    for lg in logs.values():
        print(lg.summary())
    files = write_report(logs, out, prefix="demo_", video=not args.no_video, still=True,
                         fps=5 if q else 15, speed=20, width=320 if q else 640, height=240 if q else 480,
                         progress=progress)
    if "video" in files:  # the main video and its still keep their familiar names
        files["video"] = files["video"].replace(out / "demo.mp4")
        files["still"] = files["still"].replace(out / "demo.png")
        print(f"rendered the video offscreen (MUJOCO_GL = {_gl_backend()})")
    written += list(files.values())
    figures["gnc_crossing"] = {g: lg.kpis() for g, lg in logs.items()}
    js.write_text(json.dumps(json_safe(figures), indent=2) + "\n")
    for f in written:
        print(f"wrote {f}")
    k = figures["gnc_crossing"]["pragmatic"]
    print(f"summary: gnc_crossing {'reached the target' if k['reached'] else 'did NOT reach the target'} at "
          f"t = {k['time']:.0f} s; deviation {1e3 * k['mean_deviation']:.0f} mm mean / {1e3 * k['max_deviation']:.0f} mm "
          f"max (thesis 65 / 210); closest TS {min(k['min_distance'], default=math.nan):.1f} m (safe "
          f"{k['safe_distance']:.1f} m); observer {100 * k['observer']['position_rms']:.1f} cm rms; "
          f"{k['realtime_factor']:.0f}x real time; files in {out}/")
    return 0


def _gl_backend() -> str:
    from cse1.viz import _gl

    return _gl.backend() or "default"


def _cmd_video(args: argparse.Namespace) -> int:
    from cse1.errors import ParameterError

    if Path(args.out).suffix.lower() not in (".mp4", ".gif"):
        raise ParameterError(f"--out must end in .mp4 or .gif, got {args.out!r}")
    settings = demo_settings(args.quick)
    which = ("turning", "zigzag") if args.what == "demo" else (args.what,)
    progress = not args.no_progress
    trials = _run_trials(settings, progress, which=which)
    inset = None if args.inset == "none" else args.inset
    n = _write_trial_video(
        args.out, trials, fps=args.fps, speed=args.speed, view=args.view, inset=inset,
        width=args.width, height=args.height, progress=progress,
    )
    print(f"wrote {args.out} ({n} frames at {args.fps:g} fps, {args.speed:g}x speed)")
    return 0


def _cmd_run(args: argparse.Namespace) -> int:
    from cse1.errors import ParameterError
    from cse1.systems.scenarios import available, load

    if args.list:
        for name in available():
            print(f"{name:24s} {load(name).description.splitlines()[0] if load(name).description else ''}")
        return 0
    if args.scenario is None:
        raise ParameterError("run needs a SCENARIO (a built-in name or a .toml/.json file); see cse1 run --list")
    if args.video and Path(args.video).suffix.lower() not in (".mp4", ".gif"):
        raise ParameterError(f"--video must end in .mp4 or .gif, got {args.video!r}")
    sc = load(args.scenario)
    progress = not args.no_progress
    loop = args.loop or ("gnc" if args.report else "los")
    if loop == "gnc":
        return _run_gnc(args, sc, progress)
    if args.report:
        raise ParameterError("--report needs the full GNC loop (--loop gnc); the LOS loop has --plot/--video/--json")
    if args.generator or args.current:
        raise ParameterError("--generator and --current belong to the full GNC loop (--loop gnc)")
    from cse1.systems.runner import run

    print(f"cse1 run {sc.name}: {len(sc.ships)} target ship(s), {args.vessel} vessel")
    log = run(sc, vessel=args.vessel, seed=args.seed, T_max=args.T_max, progress=progress)
    print(log.summary())
    payload = {"cse1_version": __version__, "scenario": sc.name, "vessel": args.vessel,
               "seed": sc.seed if args.seed is None else args.seed, "outcome": log.outcome.as_dict()}
    _write_run_outputs(args, log, log.overlays_at, payload, progress)
    return 0


def _write_run_outputs(args: argparse.Namespace, log, overlays_at, payload: dict, progress: bool) -> None:
    """``--plot`` (snapshots of ``log``), ``--json`` (``payload``) and ``--video`` of a run."""
    if args.plot:
        from cse1.viz.plots import plt

        fig = log.plot()
        fig.savefig(args.plot, dpi=110)
        plt.close(fig)
        print(f"wrote {args.plot}")
    if args.json:
        Path(args.json).write_text(json.dumps(json_safe(payload), indent=2) + "\n")
        print(f"wrote {args.json}")
    if args.video:
        from cse1.viz.render import VideoWriter, render_frames

        run = getattr(log, "run", log)  # a GNCLog renders through its planner-level RunLog
        n = 0
        with VideoWriter(args.video, fps=args.fps) as w:
            for frame in render_frames(run, fps=args.fps, speed=args.speed, view="chart",
                                       overlays_at=lambda t, eta: overlays_at(t), width=args.width,
                                       height=args.height, inset="chase",
                                       progress="rendering" if progress else None):
                w.append(frame)
                n += 1
        print(f"wrote {args.video} ({n} frames at {args.fps:g} fps, {args.speed:g}x speed)")


def _parse_current(text: str):
    """``SPEED,DIRECTION``: speed [m/s], direction the water flows towards [deg from North]."""
    from cse1.errors import ParameterError

    try:
        speed, direction = (float(v) for v in text.split(","))
    except ValueError:
        raise ParameterError(f"--current must be SPEED,DIRECTION (m/s, deg towards from North), got {text!r}") from None
    from cse1.physics.current import Current

    return Current(speed=speed, direction=math.radians(direction))


def _run_gnc(args: argparse.Namespace, sc, progress: bool) -> int:
    """``cse1 run --loop gnc``: the full GNC loop on MuJoCo, one run per generator."""
    from cse1.systems.gnc import GNCParams, run_gnc

    gens = ("pragmatic", "optimal") if args.generator in (None, "both") else (args.generator,)
    params = GNCParams() if not args.current else GNCParams(current=_parse_current(args.current))
    print(f"cse1 run {sc.name}: {len(sc.ships)} target ship(s), full GNC loop on MuJoCo, generator(s) {', '.join(gens)}")
    logs = {}
    for g in gens:
        logs[g] = run_gnc(sc, params=params.replace(generator=g), seed=args.seed, T_max=args.T_max, progress=progress)
        print(logs[g].summary())
    first = logs[gens[0]]
    if args.report:
        from cse1.systems.report import write_report

        files = write_report(logs, args.report, video=not args.no_video, fps=args.fps, speed=args.speed,
                             width=args.width, height=args.height, progress=progress)
        for f in files.values():
            print(f"wrote {f}")
    payload = {"cse1_version": __version__, "scenario": sc.name, "loop": "gnc",
               "seed": sc.seed if args.seed is None else args.seed,
               "runs": {g: lg.kpis() for g, lg in logs.items()}}
    _write_run_outputs(args, first, first.overlays_at, payload, progress)
    return 0


def _write_text(path, text: str) -> None:
    from cse1.errors import InputError

    try:
        Path(path).write_text(text, encoding="utf-8")
    except OSError as exc:
        raise InputError(f"cannot write {str(path)!r}: {exc.strerror or exc}") from None


def _print_report(report) -> None:
    try:
        print(report.text())
    except UnicodeEncodeError:  # a terminal that cannot show the check marks
        print(report.text(ascii=True))


def _cmd_grade(args: argparse.Namespace) -> int:
    from cse1.course.grading import grade_notebook
    from cse1.errors import Cse1Error

    parser = args.parser
    if args.timeout is not None and not args.timeout > 0:
        parser.error(f"--timeout must be > 0 seconds, got {args.timeout:g}")
    if args.folder is not None:
        if args.notebook is not None:
            parser.error("give either NOTEBOOK or --folder DIR, not both")
        if args.csv is None:
            parser.error("--folder needs --csv FILE")
        return _grade_folder(args)
    if args.notebook is None:
        parser.error("give the NOTEBOOK to grade (or --folder DIR --csv FILE)")
    if args.csv is not None:
        parser.error("--csv goes with --folder")
    try:
        report = grade_notebook(args.notebook, args.lesson, timeout_total=args.timeout, module=args.tests)
    except Cse1Error as exc:
        if args.json:  # Gradescope still shows the student why
            _write_text(args.json, json.dumps({"score": 0.0, "output": f"could not grade: {exc}", "tests": []},
                                              indent=2) + "\n")
        raise
    _print_report(report)
    if args.json:
        _write_text(args.json, json.dumps(report.to_gradescope(), indent=2, ensure_ascii=False) + "\n")
        print(f"wrote {args.json}")
    return 0


def _grade_folder(args: argparse.Namespace) -> int:
    import csv
    import io

    from cse1.course.grading import grade_notebook
    from cse1.errors import Cse1Error, InputError

    folder = Path(args.folder)
    if not folder.is_dir():
        raise InputError(f"no folder {str(folder)!r} to grade")
    notebooks = sorted(p for p in folder.glob("*.ipynb") if p.is_file())
    if not notebooks:
        raise InputError(f"no notebooks (*.ipynb) in {str(folder)!r}")
    reports, failures = [], []
    for nb in notebooks:
        try:
            r = grade_notebook(nb, args.lesson, timeout_total=args.timeout, module=args.tests)
        except Cse1Error as exc:
            failures.append((nb, str(exc)))
            print(f"{nb.name}: not graded: {exc}", file=sys.stderr)
            continue
        reports.append(r)
        print(f"{nb.name}: lesson {r.lesson}, {r.score:g}/{r.max_score:g} points")
    names: list[str] = []
    for r in reports:
        names += [t.name for t in r.tests if t.name not in names]
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["notebook", "lesson", "score", "max_score", *names])
    rows = {nb.name: None for nb in notebooks}
    for r in reports:
        scores = {t.name: f"{t.score:g}" for t in r.tests}
        rows[Path(r.notebook).name] = [Path(r.notebook).name, r.lesson, f"{r.score:g}", f"{r.max_score:g}",
                                       *[scores.get(n, "") for n in names]]
    for nb, _ in failures:
        rows[nb.name] = [nb.name, "", "0", "", *["" for _ in names]]
    for row in rows.values():
        w.writerow(row)
    _write_text(args.csv, buf.getvalue())
    written = [args.csv]
    if args.json:
        doc = {"reports": [r.to_dict() for r in reports],
               "not_graded": [{"notebook": nb.name, "error": msg} for nb, msg in failures]}
        _write_text(args.json, json.dumps(doc, indent=2, ensure_ascii=False) + "\n")
        written.append(args.json)
    print(f"graded {len(reports)} of {len(notebooks)} notebooks")
    for f in written:
        print(f"wrote {f}")
    return 2 if failures else 0


def _sweep_spec(args: argparse.Namespace):
    """The SweepSpec of ``cse1 sweep``: a spec file with the options on top, or the options alone."""
    from cse1.errors import ParameterError
    from cse1.systems.sweep import SweepSpec, load_spec

    given = [o for o, v in (("--suite", args.suite), ("--random", args.random), ("--spec", args.spec)) if v is not None]
    if len(given) != 1:
        raise ParameterError("sweep needs exactly one of --suite NAME, --random N, --spec FILE"
                             + (f", got {' and '.join(given)}" if given else ""))
    table = {k: v for k, v in (("seed", args.seed), ("vessel", args.vessel), ("T_max", args.T_max),
                               ("wall_timeout", args.timeout)) if v is not None}
    if args.ships is not None:
        table["ships"] = int(args.ships) if args.ships.isdigit() else args.ships
    if args.spec is not None:
        base = load_spec(args.spec).as_dict()
        if "ships" in table and base["source"] != "random":
            raise ParameterError(f"--ships goes with a random sweep; {args.spec} runs a suite")
        return SweepSpec.from_dict({"sweep": {**base, **table}}, source=f"{args.spec} with the options")
    if args.suite is not None:
        table.update(source="suite", suite=args.suite)
    else:
        table.update(source="random", n=args.random)
    spec = SweepSpec.from_dict({"sweep": table}, source="options")
    name = (f"{spec.suite}_{spec.vessel}" if spec.source == "suite"
            else f"random{spec.n}_s{spec.seed or 0}_ships{spec.ships}_{spec.vessel}")
    return spec.replace(name=name)


def _cmd_sweep(args: argparse.Namespace) -> int:
    from cse1.errors import ParameterError
    from cse1.systems.sweep import sweep

    spec = _sweep_spec(args)
    if args.workers is not None and args.workers < 1:
        raise ParameterError(f"--workers must be >= 1, got {args.workers}")
    if args.workers is not None and args.dask:
        raise ParameterError("give --workers (local pool) or --dask ADDRESS, not both")
    out = Path(args.out) if args.out else Path("out") / f"sweep_{spec.name}"
    result = sweep(spec, out, workers=args.workers, dask=args.dask, progress=not args.no_progress)
    print(result.report.summary())
    print(f"{result.ran} runs now, {result.skipped} already done; report in {out / 'report.md'}"
          + (f"; {len(result.report.failing)} failing run(s) replayable from {out / 'failures'}/"
             if result.report.failing else ""))
    return 0


def _cmd_course_build(args: argparse.Namespace) -> int:
    from cse1.course import builder as course

    paths = course.build(solutions=args.solutions, lessons=args.lessons, check=args.check)
    for p in paths:
        print(f"{'up to date' if args.check else 'wrote'} {p}")
    if args.check:
        print(f"checked {len(paths)} student notebook{'s' if len(paths) != 1 else ''}: all up to date")
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with one subparser per command."""
    parser = argparse.ArgumentParser(prog="cse1", description="CyberShip Enterprise I sandbox on MuJoCo")
    parser.add_argument("--version", action="version", version=f"cse1 {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    _add_demo(sub)
    _add_video(sub)
    _add_grade(sub)
    _add_run(sub)
    _add_sweep(sub)
    _add_course(sub)
    return parser


def _add_demo(sub) -> None:
    """``cse1 demo``: the trials, the main job and their figures."""
    demo = sub.add_parser("demo", help="turning circle and zig-zag: figures, plot and JSON")
    demo.add_argument("--out", default="out", metavar="DIR", help="output directory (default: out)")
    demo.add_argument("--quick", action="store_true", help="short version (coarser step, short approach)")
    demo.add_argument("--no-progress", action="store_true", help="no progress lines on stderr")
    demo.add_argument("--no-video", action="store_true", help="skip the rendered video and still")
    demo.set_defaults(func=_cmd_demo)


def _add_video(sub) -> None:
    """``cse1 video``: a manoeuvre rendered offscreen."""
    video = sub.add_parser("video", help="render a video of a manoeuvre offscreen (MP4 or GIF)")
    video.add_argument("what", choices=("demo", "turning", "zigzag"), help="what to show")
    video.add_argument("--out", required=True, metavar="FILE", help="output file, .mp4 or .gif")
    video.add_argument("--fps", type=float, default=30.0, help="frames per second (default 30)")
    video.add_argument("--speed", type=float, default=2.0, help="simulated seconds per video second (default 2)")
    video.add_argument("--view", choices=("chart", "chase", "top"), default="chart", help="camera (default chart)")
    video.add_argument("--inset", choices=("chase", "top", "none"), default="chase", help="picture-in-picture")
    video.add_argument("--width", type=int, default=640, help="frame width [px]")
    video.add_argument("--height", type=int, default=480, help="frame height [px]")
    video.add_argument("--quick", action="store_true", help="short trials (coarser step, short approach)")
    video.add_argument("--no-progress", action="store_true", help="no progress lines on stderr")
    video.set_defaults(func=_cmd_video)


def _add_grade(sub) -> None:
    """``cse1 grade``: grade a notebook or a folder of them."""
    grade = sub.add_parser("grade", help="grade a student's notebook (or a folder of them)")
    grade.add_argument("notebook", nargs="?", metavar="NOTEBOOK", help="the notebook (.ipynb) to grade")
    grade.add_argument("--folder", metavar="DIR", help="grade every *.ipynb in DIR (needs --csv)")
    grade.add_argument("--lesson", metavar="NN", help="lesson id (default: from the file name, NN_name.ipynb)")
    grade.add_argument("--json", metavar="FILE", help="write Gradescope results.json (with --folder: all reports)")
    grade.add_argument("--csv", metavar="FILE", help="with --folder: write one row per notebook")
    grade.add_argument("--timeout", type=float, default=300.0, metavar="S",
                       help="time limit of grading one notebook [s] (default 300)")
    grade.add_argument("--tests", metavar="FILE.py",
                       help="graded tests module to use instead of the lesson's (for writing and testing tests)")
    grade.set_defaults(func=_cmd_grade, parser=grade)


def _add_run(sub) -> None:
    """``cse1 run``: one scenario, on the LOS or the full GNC loop."""
    rn = sub.add_parser("run", help="run an encounter scenario (planner, COLREGs, LOS) and report the outcome")
    rn.add_argument("scenario", nargs="?", metavar="SCENARIO", help="built-in name or a .toml/.json file")
    rn.add_argument("--list", action="store_true", help="list the built-in scenarios")
    rn.add_argument("--vessel", choices=("mujoco", "kinematic"), default="mujoco", help="vessel model (default mujoco)")
    rn.add_argument("--seed", type=int, default=None, help="seed of the random TS motion (default: the scenario's)")
    rn.add_argument("--T-max", dest="T_max", type=float, default=None, metavar="S", help="longest simulated time [s]")
    rn.add_argument("--plot", metavar="FILE", help="write snapshots (PNG/PDF/SVG)")
    rn.add_argument("--video", metavar="FILE", help="write a video (.mp4 or .gif)")
    rn.add_argument("--json", metavar="FILE", help="write the outcome figures as JSON")
    rn.add_argument("--fps", type=float, default=30.0, help="video frames per second (default 30)")
    rn.add_argument("--speed", type=float, default=10.0, help="simulated seconds per video second (default 10)")
    rn.add_argument("--width", type=int, default=640, help="video frame width [px]")
    rn.add_argument("--height", type=int, default=480, help="video frame height [px]")
    rn.add_argument("--loop", choices=("los", "gnc"), default=None,
                    help="los: planner + LOS autopilot (default); gnc: the full GNC loop on MuJoCo (observer, "
                         "Bézier, backstepping, allocation; the default with --report)")
    rn.add_argument("--generator", choices=("pragmatic", "optimal", "slsqp", "both"), default=None,
                    help="path generator(s) of the GNC loop (default both = pragmatic and optimal side by side)")
    rn.add_argument("--current", metavar="SPEED,DIR", default=None,
                    help="GNC loop: a constant current, speed [m/s] and direction it flows towards [deg from North]")
    rn.add_argument("--report", metavar="DIR", default=None,
                    help="GNC loop: write the report (ne.png, observer.png, control.png, kpis.md, kpis.json, video.mp4)")
    rn.add_argument("--no-video", action="store_true", help="with --report: skip the video")
    rn.add_argument("--no-progress", action="store_true", help="no progress lines on stderr")
    rn.set_defaults(func=_cmd_run)


def _add_sweep(sub) -> None:
    """``cse1 sweep``: a Monte Carlo COLREGs sweep."""
    sw = sub.add_parser("sweep", help="a Monte Carlo COLREGs sweep: many encounters, judged by the rules, in parallel")
    src = sw.add_argument_group("what to run (exactly one)")
    src.add_argument("--suite", metavar="NAME", help="a scenario suite (cse1.systems.suites: thesis, imazu, congested)")
    src.add_argument("--random", type=int, metavar="N", help="N random encounters (docs/sweeps.md)")
    src.add_argument("--spec", metavar="FILE", help="a sweep spec file (.toml/.json, one [sweep] table)")
    sw.add_argument("--seed", type=int, default=None, help="root seed of the random encounters (default 0)")
    sw.add_argument("--ships", default=None, metavar="1|2|3|1-3", help="TS per random encounter (default 1)")
    sw.add_argument("--vessel", choices=("kinematic", "mujoco", "gnc"), default=None,
                    help="kinematic / mujoco: planner + LOS on that vessel; gnc: the full GNC loop (default kinematic)")
    sw.add_argument("--out", metavar="DIR", default=None, help="output directory (default out/sweep_<name>)")
    sw.add_argument("--workers", type=int, default=None, metavar="N", help="local worker processes (default: all cores)")
    sw.add_argument("--dask", metavar="ADDRESS", default=None, help="run on this Dask scheduler instead")
    sw.add_argument("--timeout", type=float, default=None, metavar="S",
                    help="wall seconds per run (default 300 kinematic, 1800 mujoco/gnc)")
    sw.add_argument("--T-max", dest="T_max", type=float, default=None, metavar="S", help="simulated seconds per run")
    sw.add_argument("--no-progress", action="store_true", help="no progress bar")
    sw.set_defaults(func=_cmd_sweep)


def _add_course(sub) -> None:
    """``cse1 course build``: student notebooks from the solutions."""
    crs = sub.add_parser("course", help="course machinery (student notebooks from the solutions)")
    crs_sub = crs.add_subparsers(dest="course_command", metavar="ACTION")
    crs_sub.required = True
    cbuild = crs_sub.add_parser("build", help="generate lessons/NN_*.ipynb from course/solutions/")
    cbuild.add_argument("--check", action="store_true", help="only check that the student notebooks are up to date")
    cbuild.add_argument("--solutions", metavar="DIR", help="solution notebooks (default: course/solutions)")
    cbuild.add_argument("--lessons", metavar="DIR", help="student notebooks (default: lessons)")
    cbuild.set_defaults(func=_cmd_course_build)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status (0 = success).

    Errors of cse1 (bad input, diverged simulation) are printed as one line on stderr with
    status 2; argparse errors exit with status 2 as usual.
    """
    from cse1.errors import Cse1Error

    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args))
    except Cse1Error as exc:
        print(f"cse1 {args.command}: error: {exc}", file=sys.stderr)
        return 2
