"""One legend for every picture: colours and markers shared by the NE plots and the 3D overlays.

The thesis' NE plots (legend in Fig. 6.4.1) distinguish the detection region, the target, the
waypoints and the WP path, the vessel tracks and the avoidance region; the same elements are
drawn with the same colours in :mod:`cse1.viz.plots` (matplotlib) and :mod:`cse1.viz.render` (MuJoCo
scene overlays), so a video and a plot of the same run read alike.

Colours are RGBA tuples in [0, 1]; matplotlib takes them directly, MuJoCo geoms take them as
``rgba``.
"""

from __future__ import annotations

from dataclasses import dataclass

from cse1.errors import ParameterError

__all__ = ["Element", "LEGEND", "rgba", "hex_color"]


@dataclass(frozen=True)
class Element:
    """How one kind of thing is drawn."""

    label: str
    rgba: tuple[float, float, float, float]
    marker: str = ""  # matplotlib marker, "" for none
    linestyle: str = "-"  # matplotlib line style, "" for none


#: The legend, keyed by element name.
LEGEND: dict[str, Element] = {
    "own_ship": Element("own ship (OS)", (0.12, 0.35, 0.75, 1.0)),
    "track": Element("vessel track", (0.12, 0.35, 0.75, 1.0), linestyle="-"),
    "target_ship": Element("target ship (TS)", (0.85, 0.15, 0.12, 1.0)),
    "target_ship_track": Element("TS track", (0.85, 0.15, 0.12, 1.0), linestyle="--"),
    "obstacle": Element("obstructed cell", (0.22, 0.22, 0.24, 1.0)),
    "target": Element("target", (0.10, 0.65, 0.20, 1.0), marker="*", linestyle=""),
    "waypoint": Element("waypoints (WP)", (0.95, 0.55, 0.05, 1.0), marker="o", linestyle=""),
    "wp_path": Element("WP path", (0.95, 0.55, 0.05, 1.0), linestyle="--"),
    "path": Element("planned path", (0.70, 0.10, 0.65, 1.0), linestyle="-"),
    "detection_region": Element("detection region R_d", (0.30, 0.65, 0.95, 0.18), linestyle=":"),
    "avoidance_region": Element("avoidance region", (0.95, 0.80, 0.15, 0.35)),
}


def rgba(name: str) -> tuple[float, float, float, float]:
    """RGBA of a legend element (KeyError names the known ones)."""
    try:
        return LEGEND[name].rgba
    except (KeyError, TypeError):
        raise ParameterError(f"no legend element {name!r}; known: {sorted(LEGEND)}") from None


def hex_color(name: str) -> str:
    """'#rrggbb' of a legend element (alpha dropped)."""
    r, g, b, _ = rgba(name)
    return "#{:02x}{:02x}{:02x}".format(round(r * 255), round(g * 255), round(b * 255))
