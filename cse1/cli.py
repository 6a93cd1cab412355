"""Command line of cse1: ``cse1 <command> ...`` (also ``python -m cse1``).

Commands
--------
demo
    Turning circle and zig-zag on the MuJoCo physics: prints their characteristic figures,
    writes ``DIR/demo_manoeuvres.png`` and ``DIR/demo_figures.json``.

Each command is a ``_cmd_<name>(args) -> int`` registered in :func:`build_parser`, so new
commands are one subparser and one function.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Sequence

from . import __version__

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


def _finite_or_none(obj):
    """JSON has no NaN: replace non-finite floats by None, recursively."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _finite_or_none(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite_or_none(v) for v in obj]
    return obj


def _cmd_demo(args: argparse.Namespace) -> int:
    from .manoeuvres import turning_circle, zigzag
    from .sim import Simulator

    settings = demo_settings(args.quick)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    progress = not args.no_progress
    print(f"cse1 demo{' (quick)' if args.quick else ''}: manoeuvring trials on the MuJoCo physics, dt = {settings.dt} s")
    with Simulator(dt=settings.dt) as sim:
        turning = turning_circle(
            sim, settings.turning_speed_command, settings.turn_command,
            approach_time=settings.approach_time, progress=progress,
        )
        print(turning.summary())
        zz = zigzag(
            sim, settings.delta, settings.psi_switch_deg, settings.speed_command,
            eta0=(0.0, 0.0, settings.zigzag_heading), approach_time=settings.approach_time, progress=progress,
        )
        print(zz.summary())

    from .plots import plot_manoeuvres, plt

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
    js.write_text(json.dumps(_finite_or_none(figures), indent=2) + "\n")
    print(f"wrote {png}")
    print(f"wrote {js}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with one subparser per command."""
    parser = argparse.ArgumentParser(prog="cse1", description="CyberShip Enterprise I sandbox on MuJoCo")
    parser.add_argument("--version", action="version", version=f"cse1 {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True

    demo = sub.add_parser("demo", help="turning circle and zig-zag: figures, plot and JSON")
    demo.add_argument("--out", default="out", metavar="DIR", help="output directory (default: out)")
    demo.add_argument("--quick", action="store_true", help="short version (coarser step, short approach)")
    demo.add_argument("--no-progress", action="store_true", help="no progress lines on stderr")
    demo.set_defaults(func=_cmd_demo)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status (0 = success).

    Errors of cse1 (bad input, diverged simulation) are printed as one line on stderr with
    status 2; argparse errors exit with status 2 as usual.
    """
    from .errors import Cse1Error

    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args))
    except Cse1Error as exc:
        print(f"cse1 {args.command}: error: {exc}", file=sys.stderr)
        return 2
