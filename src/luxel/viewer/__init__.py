"""luxel.viewer: the interactive viewer behind ``luxel view``.

Modules
-------
orbit        orbit, pan and zoom of the camera around a target
events       input events and the JSON scripts of headless runs
progressive  background rendering: passes accumulated, restarted when the view changes
preview      the raster preview while the camera moves (luxel.raster, adaptive size)
bump         the bump combo's choices, for the raster preview and the path tracer
compose      drawing a frame (render image + UI panel) with OpenGL or in software
core         ``Viewer``: state, input, panel and frames; needs no window
headless     scripted runs that write the frames as PNG (CI)
window       the GLFW window (imports glfw and moderngl only when opened)

Example (headless, no window)::

    import luxel
    from luxel.viewer import Event, Viewer

    viewer = Viewer(luxel.load(), resolution=(320, 240), background=False)
    width, height, image = viewer.frame([Event("move", x=200, y=120)])
    viewer.close()

The documentation is docs/ui.md, section "The viewer".
"""

from __future__ import annotations

from luxel.viewer.core import Settings, Viewer
from luxel.viewer.events import Event, ScriptFrame, read_script
from luxel.viewer.orbit import Orbit
from luxel.viewer.progressive import Job, Progressive, View

__all__ = [
    "Event",
    "Job",
    "Orbit",
    "Progressive",
    "ScriptFrame",
    "Settings",
    "View",
    "Viewer",
    "read_script",
]
