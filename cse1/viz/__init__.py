"""Drawing: North-up charts (:mod:`~cse1.viz.plots`), MuJoCo renders and videos
(:mod:`~cse1.viz.render`, OSMesa/EGL chosen by :mod:`~cse1.viz._gl`) and the colours they share
(:mod:`~cse1.viz.style`). Draws any layer's data; imports no :mod:`cse1.systems`
(``docs/architecture.md``).
"""

from cse1._lazy import attach

__getattr__, __dir__ = attach(__name__, ("plots", "render", "style"))
