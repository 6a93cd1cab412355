"""Choose MuJoCo's OpenGL backend before MuJoCo is imported (the one place that does it).

MuJoCo reads ``MUJOCO_GL`` once, when ``mujoco`` is first imported, so ``cse1/__init__.py``
imports this module first: :func:`configure` honours a value the user set (``egl``, ``glfw``,
...), selects ``osmesa`` on Linux without a display (:func:`headless`) if the OSMesa library is
installed (:func:`osmesa_available`; without it the default stays, so the physics still works),
and keeps MuJoCo's default (GLFW) with a display. If ``mujoco`` was imported before ``cse1``,
:func:`late_osmesa` switches its renderer to OSMesa when a renderer is first made;
:func:`backend` tells which is in use, :data:`INSTALL_OSMESA` how to install it. Docs:
``docs/render.md``.
"""

from __future__ import annotations

import ctypes.util
import os
import sys

from cse1.errors import SystemDependencyError

__all__ = ["configure", "backend", "headless", "late_osmesa", "osmesa_available", "INSTALL_OSMESA"]

#: How to get OSMesa on Debian/Ubuntu (what `make` does as root).
INSTALL_OSMESA = "sudo apt-get update && sudo apt-get install -y libosmesa6"

#: True if cse1 set MUJOCO_GL itself (False: the user's value, a display, or mujoco came first).
CHOSEN_BY_CSE1 = False


def headless() -> bool:
    """True on Linux without a display server to talk to."""
    return sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def osmesa_available() -> bool:
    """True if the OSMesa shared library can be found."""
    return ctypes.util.find_library("OSMesa") is not None


def configure() -> str:
    """Set ``MUJOCO_GL`` if it is unset and MuJoCo is not imported yet; return the backend."""
    global CHOSEN_BY_CSE1
    if "MUJOCO_GL" not in os.environ and "mujoco" not in sys.modules and headless() and osmesa_available():
        os.environ["MUJOCO_GL"] = "osmesa"
        CHOSEN_BY_CSE1 = True
    try:
        import mujoco  # noqa: F401
    except Exception as exc:  # MuJoCo's GL set-up fails at import when the library is missing
        if backend() == "osmesa":
            raise SystemDependencyError(
                f"MuJoCo cannot start with MUJOCO_GL=osmesa: the OSMesa library is missing ({exc}). "
                f"Install it with: {INSTALL_OSMESA}   (or unset MUJOCO_GL to use the physics without rendering)"
            ) from exc
        raise
    return backend()


def late_osmesa() -> bool:
    """Switch MuJoCo's renderer to OSMesa after ``mujoco`` was imported without a backend.

    MuJoCo picks its GL context class once, at import. When it was imported before cse1 on a
    machine without a display (common in notebooks: ``import mujoco`` first), it picked GLFW,
    which cannot work here. If OSMesa is installed and PyOpenGL has not been bound to another
    platform yet, this points MuJoCo's renderer at its OSMesa context class and sets
    ``MUJOCO_GL=osmesa``. Returns True if the switch was made (or was not needed).
    """
    global CHOSEN_BY_CSE1
    if backend() in ("osmesa", "egl") or not headless():
        return True
    if not osmesa_available() or os.environ.get("PYOPENGL_PLATFORM", "osmesa").lower() != "osmesa":
        return False
    if "OpenGL" in sys.modules and os.environ.get("PYOPENGL_PLATFORM", "").lower() != "osmesa":
        return False  # PyOpenGL is already bound to another platform
    try:
        from mujoco.osmesa import GLContext
        from mujoco.rendering.classic import gl_context, renderer
    except Exception:
        return False
    gl_context.GLContext = GLContext
    renderer.GLContext = GLContext
    os.environ["MUJOCO_GL"] = "osmesa"
    CHOSEN_BY_CSE1 = True
    return True


def backend() -> str:
    """The OpenGL backend MuJoCo uses or will use: 'osmesa', 'egl', 'glfw', ... ('' = default)."""
    return os.environ.get("MUJOCO_GL", "").strip().lower()


configure()
