"""The window of ``luxel view``: GLFW for the window and input, moderngl for drawing.

A GLFW window with an OpenGL 3.3 core context; its callbacks turn GLFW's input into
:class:`~luxel.viewer.events.Event` lists, one per frame, and the viewer draws each
frame straight into the window's framebuffer (no read-back); the raster preview draws
on the same context, offscreen (:mod:`luxel.viewer.preview`). Both libraries are imported
here only, when a window is asked for, so luxel installs and runs without them
(``pip install "luxel[gl]"`` brings both).

Keys: ``q`` closes the window (as does its close button); the rest are the viewer's
(:mod:`luxel.viewer.core`).
"""

from __future__ import annotations

import importlib
from typing import Any

from luxel.errors import LuxelError
from luxel.scene.model import Scene
from luxel.viewer.events import Event

__all__ = ["require", "run_window", "INSTALL_HINT"]

INSTALL_HINT = "pip install 'luxel[gl]'"

_BUTTONS = {0: "left", 1: "right", 2: "middle"}  # GLFW_MOUSE_BUTTON_1..3


def require(*modules: str) -> list[Any]:
    """Import ``modules`` or raise one :class:`LuxelError` naming what to install."""
    found, missing = [], []
    for name in modules:
        try:
            found.append(importlib.import_module(name))
        except ImportError:
            missing.append(name)
    if missing:
        raise LuxelError(
            f"luxel view needs {' and '.join(missing)}, which "
            f"{'is' if len(missing) == 1 else 'are'} not installed ({INSTALL_HINT})"
        )
    return found


def _keys(glfw: Any) -> dict[int, str]:
    return {
        glfw.KEY_ENTER: "enter",
        glfw.KEY_KP_ENTER: "enter",
        glfw.KEY_ESCAPE: "escape",
        glfw.KEY_BACKSPACE: "backspace",
        glfw.KEY_TAB: "tab",
        glfw.KEY_R: "r",
        glfw.KEY_Q: "q",
    }


def run_window(scene: Scene, *, title: str = "luxel view", **options: Any) -> int:
    """Open a window on ``scene`` and run until it is closed; returns 0.

    ``options`` go to :class:`~luxel.viewer.core.Viewer` (``resolution`` is the
    window's size in screen coordinates; on a high-density display the frame is the
    framebuffer's size).
    """
    glfw, moderngl = require("glfw", "moderngl")
    from luxel.viewer.core import Viewer

    if not glfw.init():
        raise LuxelError("GLFW could not start (is there a display?)")
    try:
        glfw.window_hint(glfw.CONTEXT_VERSION_MAJOR, 3)
        glfw.window_hint(glfw.CONTEXT_VERSION_MINOR, 3)
        glfw.window_hint(glfw.OPENGL_PROFILE, glfw.OPENGL_CORE_PROFILE)
        glfw.window_hint(glfw.OPENGL_FORWARD_COMPAT, True)
        glfw.window_hint(glfw.RESIZABLE, False)
        w, h = options.pop("resolution", None) or scene.camera.resolution
        window = glfw.create_window(w, h, title, None, None)
        if not window:
            raise LuxelError("GLFW could not open a window with OpenGL 3.3")
        glfw.make_context_current(window)
        glfw.swap_interval(1)
        ctx = moderngl.create_context(require=330)
        fw, fh = glfw.get_framebuffer_size(window)
        sx, sy = fw / w, fh / h  # cursor positions are in screen coordinates
        viewer = Viewer(scene, resolution=(fw, fh), backend="gl", ctx=ctx, **options)
        pending: list[Event] = []
        keys = _keys(glfw)

        def on_move(_win, x, y):
            pending.append(Event("move", x=x * sx, y=y * sy))

        def on_button(_win, button, action, mods):
            if button in _BUTTONS:
                kind = "press" if action == glfw.PRESS else "release"
                shift = bool(mods & glfw.MOD_SHIFT)
                pending.append(Event(kind, button=_BUTTONS[button], shift=shift))

        def on_scroll(_win, _dx, dy):
            pending.append(Event("scroll", dy=dy))

        def on_key(_win, key, _scancode, action, _mods):
            if action in (glfw.PRESS, glfw.REPEAT) and key in keys:
                if keys[key] == "q":
                    glfw.set_window_should_close(window, True)
                else:
                    pending.append(Event("key", key=keys[key]))

        def on_char(_win, codepoint):
            pending.append(Event("char", text=chr(codepoint)))

        glfw.set_cursor_pos_callback(window, on_move)
        glfw.set_mouse_button_callback(window, on_button)
        glfw.set_scroll_callback(window, on_scroll)
        glfw.set_key_callback(window, on_key)
        glfw.set_char_callback(window, on_char)
        try:
            while not glfw.window_should_close(window):
                # Sleep until input or about 60 Hz: redraws the progressive image while
                # it refines, without spinning a core the renderer wants.
                glfw.wait_events_timeout(1.0 / 60.0)
                events, pending[:] = list(pending), []
                # Without input or a new pass the frame would be the last one again:
                # skip it, and leave the CPU to the renderer.
                if events or viewer.changed():
                    viewer.draw(events, screen=ctx.screen)
                    glfw.swap_buffers(window)
        finally:
            viewer.close()
            glfw.destroy_window(window)
    finally:
        glfw.terminate()
    return 0
