"""The viewer without a window: state, input, the progressive render and each frame.

:class:`Viewer` owns everything ``luxel view`` shows and reacts to, and needs no
window: a window (:mod:`luxel.viewer.window`) or a script hands it each frame's
:class:`~luxel.viewer.events.Event` list, and :meth:`Viewer.frame` returns the frame.

Controls
    ==========================  ===================================================
    left drag                   orbit around the target (the look-at point)
    right or middle drag,       pan (target and eye move together)
    shift + left drag
    scroll                      zoom towards / away from the target
    ``r``                       back to the scene's camera
    panel                       integrator, exposure, bump method, the integrator's
                                options (from its declaration: check boxes, combos,
                                sliders), "Save image"; spp so far and samples/s
    ==========================  ===================================================

While a drag moves the camera the display shows the raster preview
(:mod:`.preview`: the scene on OpenGL, at the resolution that keeps the UI above 30
frames per second), and after it, until the path tracer's first pass of the new view
lands; when the button is released the view renders progressively. Where no GL context
can be made the preview is the path tracer's cheap one (:mod:`.progressive`: albedo,
1 spp, quarter resolution), and the panel says so. The exposure only changes the
display, never the render.

Render priority
    The background render runs on every core but at a lower scheduling priority
    (:data:`luxel.viewer.progressive.RENDER_NICE`, Linux): when the UI wants a core it
    gets it, and when it is idle the render has them all. On this project's 2-core
    machine that held the UI at 51-57 frames per second while both render threads ran,
    against 21-26 at equal priority; leaving a core to the UI instead (``threads =
    cores - 1``) gave the same frame rate at half the render's speed when the UI is
    idle (docs/ui.md, "Measured frame rate").
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterable
from dataclasses import dataclass, field
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from luxel.errors import LuxelError
from luxel.integrators import INTEGRATORS, requested_options
from luxel.integrators.options import Choice, Option
from luxel.rendering.image import Image
from luxel.scene.model import Scene
from luxel.ui import UI, DrawList, InputState
from luxel.ui.context import KEYS
from luxel.viewer.bump import LABELS, bump_choices, describe
from luxel.viewer.events import Event
from luxel.viewer.orbit import Orbit
from luxel.viewer.preview import RasterPreview, open_preview
from luxel.viewer.progressive import Progressive, Snapshot, View

__all__ = [
    "Viewer",
    "Settings",
    "default_resolution",
    "ORBIT_SPEED",
    "IMAGE_TEXTURE",
]

#: Radians of orbit per pixel of drag (a drag across 314 px turns by 180 degrees).
ORBIT_SPEED = 0.01
#: Texture id of the rendered image in the frame's draw list (font ids count from 1).
IMAGE_TEXTURE = 1 << 20
#: Passes the samples/s plot remembers.
HISTORY = 120
#: The panel: top-left corner and width in pixels.
PANEL_X, PANEL_Y, PANEL_WIDTH = 10.0, 10.0, 280.0
PANEL_TITLE = "luxel view"
#: Shortest longer side of the default frame (``default_resolution``): twice the panel.
MIN_LONG_SIDE = 640


@dataclass
class Settings:
    """What the panel edits."""

    integrator: str
    exposure: float  # stops
    bump: int = 0  # index into Viewer.bump_choices (0: as the scene says)
    #: Integrator options by name, as ``luxel.render`` takes them (``max_depth`` -1 =
    #: no limit). Shared by name between integrators, so a depth set for ``path``
    #: holds for ``randomwalk`` too; an integrator's first showing fills in its own.
    options: dict[str, Any] = field(default_factory=dict)

    @property
    def max_depth(self) -> int:
        """The depth limit, -1 = none (the integrators' ``max_depth`` option)."""
        return int(self.options.get("max_depth", -1))


class Viewer:
    """The interactive viewer's core.

    Parameters
    ----------
    scene : Scene
    resolution : (width, height), optional
        Frame and render size (default: the scene's).
    integrator : str, optional
        Starting integrator (default: the scene's).
    spp : int
        A view stops after this many samples per pixel (the sampler's ``spp``).
    exposure : float, optional
        Stops (default: the scene's).
    max_depth : int, optional
        Path length limit, 0 = none (default: the scene's, else none).
    background : bool
        Render on a worker thread; with False each frame renders one pass first, so
        frames are reproducible (tests, ``--sync``).
    threads : int, optional
        Render threads (default: all cores).
    render_nice : int, optional
        Added to the render thread's nice value (Linux; default
        :data:`luxel.viewer.progressive.RENDER_NICE`, 0 = the UI's priority).
    backend : {"auto", "gl", "software"}
        How frames are drawn: OpenGL (headless EGL, or ``ctx``), the software
        rasterizer, or OpenGL when it can be had.
    ctx : moderngl.Context, optional
        A window's context for the GL backend.
    preview : {"auto", "raster", "cpu"}
        What shows while the camera moves: the raster preview when a GL context can
        be had (on the compositor's context, else a headless EGL one), the raster
        preview or an error, or the path tracer's albedo preview.
    preview_scale : int, optional
        Fixed resolution divisor of the raster preview (default: adaptive).
    save_path : path-like
        Where "Save image" writes (PNG of the display, or EXR of the linear image).
    """

    def __init__(
        self,
        scene: Scene,
        *,
        resolution: tuple[int, int] | None = None,
        integrator: str | None = None,
        spp: int = 1024,
        exposure: float | None = None,
        max_depth: int | None = None,
        background: bool = True,
        threads: int | None = None,
        backend: str = "auto",
        ctx: Any = None,
        save_path: str | PathLike[str] = "luxel-view.png",
        preview: str = "auto",
        preview_scale: int | None = None,
        render_nice: int | None = None,
    ) -> None:
        if preview not in ("auto", "raster", "cpu"):
            raise LuxelError(f"unknown preview {preview!r} (use auto, raster or cpu)")
        if resolution is not None and tuple(resolution) != scene.camera.resolution:
            camera = scene.camera.with_resolution(resolution)
            scene = Scene(**{**scene.__dict__, "camera": camera})
        self.scene = scene
        self.width, self.height = scene.camera.resolution
        # Integrators with a pre-pass (luxel.integrators.prepare) would rebuild it at
        # every restart: the viewer offers the others.
        self.integrators = [
            n for n, m in INTEGRATORS.items() if not hasattr(m, "prepare")
        ]
        name = integrator or scene.settings.integrator
        if name not in self.integrators:
            raise LuxelError(
                f"the viewer cannot show integrator {name!r} "
                f"(use {', '.join(self.integrators)})"
            )
        self.settings = Settings(
            integrator=name,
            exposure=scene.settings.exposure if exposure is None else float(exposure),
        )
        if max_depth is not None:
            self.settings.options["max_depth"] = max_depth if max_depth > 0 else -1
        self._fill_options()
        self.save_path = Path(save_path)
        if self.save_path.suffix.lower() not in (".png", ".exr"):
            raise LuxelError("the save path must end in .png or .exr", file=save_path)
        self.orbit = Orbit(scene.camera)
        self.ui = UI()
        self.bump_choices = bump_choices(scene)
        self._bump_labels = [LABELS[c] for c in self.bump_choices]
        self._bump_note = describe(scene)
        self.compositor = _compositor(backend, self.width, self.height, ctx)
        self.preview: RasterPreview | None = None
        self.preview_note = "preview: albedo, 1/4 res (chosen)"
        if preview != "cpu":
            gl_ctx = getattr(self.compositor, "ctx", None)
            self.preview, reason = open_preview(scene, gl_ctx, scale=preview_scale)
            if self.preview is None:
                if preview == "raster":
                    self.compositor.release()
                    raise LuxelError(f"no raster preview: {reason}")
                self.preview_note = "preview: albedo, 1/4 res (no GL)"
        self.progressive = Progressive(
            scene, spp=spp, background=background, threads=threads,
            cpu_preview=self.preview is None, nice=render_nice,
        )  # fmt: skip
        self.showing = "render"  # or "raster" / "preview"
        self.status = ""
        self.history: deque[float] = deque(maxlen=HISTORY)
        self.frames = 0
        self._pos = (-1e6, -1e6)
        self._ui_down = False  # the left button went down on the panel
        self._drag: str | None = None  # "orbit" or "pan" while the camera is dragged
        self._dragged = False  # the drag has moved the camera
        self._last: Snapshot | None = None
        self._display: tuple[NDArray[np.float32], float, NDArray[np.float32]] | None = (
            None
        )

    # ---- Layout (the rows of the panel, in order) --------------------------------------

    def _rows(self) -> list[tuple[str, float]]:
        item, line = self.ui.item_height, self.ui.font.line_height
        declared = INTEGRATORS[self.settings.integrator].OPTIONS
        return [
            ("integrator", item),
            ("spp", line),
            ("rate", line),
            ("plot", 40.0),
            ("exposure", item),
            ("bump", item),
            ("bump note", line),
            # One row per option the integrator's declaration puts in the panel.
            *((o.name, item) for o in declared.in_panel()),
            ("save", item),
            ("status", line),
        ]

    @property
    def panel_rect(self) -> tuple[float, float, float, float]:
        """The panel's rectangle (x0, y0, x1, y1) in pixels."""
        s = self.ui.style
        rows = self._rows()
        h = self.ui.item_height + 2 * s.padding + sum(r[1] for r in rows)
        h += s.spacing * (len(rows) - 1)
        return (PANEL_X, PANEL_Y, PANEL_X + PANEL_WIDTH, PANEL_Y + h)

    def widget_rect(self, name: str) -> tuple[float, float, float, float]:
        """Where the panel lays out row ``name`` (see ``_rows``), as the UI does; sliders
        and combos have their frame on the left ``Style.label_fraction`` of it."""
        s = self.ui.style
        y = PANEL_Y + self.ui.item_height + s.padding
        for row, height in self._rows():
            if row == name:
                return (PANEL_X + s.padding, y, PANEL_X + PANEL_WIDTH - s.padding,
                        y + height)  # fmt: skip
            y += height + s.spacing
        raise KeyError(name)

    # ---- Input -------------------------------------------------------------------------

    def _on_panel(self) -> bool:
        popup = self.ui.popup_rect
        return _inside(self.panel_rect, self._pos) or (
            popup is not None and _inside(popup, self._pos)
        )

    def _input(self, events: Iterable[Event]) -> InputState:
        """Apply the camera part of ``events``; return the UI's part."""
        pressed = released = False
        keys: set[str] = set()
        chars = ""
        for e in events:
            if e.kind == "move":
                dx, dy = e.x - self._pos[0], e.y - self._pos[1]
                self._pos = (e.x, e.y)
                if self._drag is not None and (dx or dy):
                    self._move_camera(dx, dy)
            elif e.kind == "press":
                if e.button == "left" and self._on_panel():
                    pressed, self._ui_down = True, True
                elif self._drag is None:
                    pan = e.button != "left" or e.shift
                    self._drag, self._dragged = ("pan" if pan else "orbit"), False
                    if e.button == "left":
                        pressed = True  # a press off the panel still closes a combo
            elif e.kind == "release":
                if e.button == "left" and self._ui_down:
                    released, self._ui_down = True, False
                elif self._drag is not None:
                    self._drag = None
                    if e.button == "left":
                        released = True
            elif e.kind == "scroll":
                if not self._on_panel():
                    self.orbit.zoom(e.dy)
            elif e.kind == "key":
                if e.key in KEYS:
                    keys.add(e.key)
                elif e.key == "r":
                    self.orbit.reset()
            elif e.kind == "char":
                chars += e.text
        return InputState(
            mouse_pos=self._pos,
            mouse_down=self._ui_down,
            mouse_pressed=pressed,
            mouse_released=released,
            keys=frozenset(keys),
            chars=chars,
        )

    def _move_camera(self, dx: float, dy: float) -> None:
        if self._drag == "orbit":
            self.orbit.orbit(-dx * ORBIT_SPEED, -dy * ORBIT_SPEED)
        else:
            # World units per pixel at the target's distance, so the point under the
            # mouse at the target's depth follows the mouse.
            _, tan_y = self.scene.camera.tan_half_fov()
            scale = 2.0 * self.orbit.distance * tan_y / self.height
            self.orbit.pan(-dx * scale, dy * scale)
        self._dragged = True

    # ---- The panel ---------------------------------------------------------------------

    def _panel(self, snap: Snapshot) -> bool:
        """Draw the panel and apply its edits; True when "Save image" was clicked."""
        ui, st = self.ui, self.settings
        dim = ui.style.text_dim
        x0, y0, x1, y1 = self.panel_rect
        with ui.window(PANEL_TITLE, x0, y0, x1 - x0, y1 - y0):
            k = ui.combo("integrator", self.integrators.index(st.integrator),
                         self.integrators)  # fmt: skip
            if self.integrators[k] != st.integrator:
                st.integrator = self.integrators[k]
                self._fill_options()  # once per switch, not every frame
            ui.label(self.shown_label(snap))
            rate = self.history[-1] if self.history else 0.0
            ui.label(f"samples/s {rate / 1e6:.3f} M")
            ui.plot_lines("samples/s", list(self.history) or [0.0, 0.0], lo=0.0)
            st.exposure = ui.slider_float("exposure", st.exposure, -8.0, 8.0,
                                          fmt="{:+.2f}")  # fmt: skip
            st.bump = ui.combo("bump", st.bump, self._bump_labels)
            ui.label(self._bump_note, color=dim)
            for option in INTEGRATORS[st.integrator].OPTIONS.in_panel():
                st.options[option.name] = self._option_widget(option)
            save = ui.button("Save image")
            ui.label(self.status, color=dim)
        return save

    def _fill_options(self) -> None:
        """Give the current integrator's options their starting values where the
        panel has none yet: what ``luxel.render`` would use (the scene's options when
        it is the scene's integrator, else the declared defaults)."""
        name = self.settings.integrator
        start = INTEGRATORS[name].OPTIONS.resolve(
            requested_options(name, self.scene.settings)
        )
        for key, value in start.items():
            self.settings.options.setdefault(key, value)

    def _option_widget(self, option: Option) -> Any:
        """One row of the panel for ``option``, from its declaration: a check box
        (bool), a combo (choice) or a slider over ``option.panel``; returns the value
        it shows. A slider reaches the current value when that lies beyond its range
        (the Cornell box asks for 65 segments), so showing it never changes it."""
        ui, value = self.ui, self.settings.options[option.name]
        label = option.name.replace("_", " ")
        if option.type is bool:
            return ui.checkbox(label, bool(value))
        if isinstance(option.type, Choice):
            names = option.type.names
            return names[ui.combo(label, names.index(value), names)]
        assert option.panel is not None
        lo, hi = option.panel
        if option.is_depth_limit:  # -1 (no limit) shows as 0
            shown = ui.slider_int(label, max(value, 0), int(lo), max(int(hi), value))
            return shown if shown > 0 else -1
        hi = max(hi, value)
        if option.type is int:
            return ui.slider_int(label, value, int(lo), int(hi))
        return ui.slider_float(label, value, lo, hi, fmt="{:.3g}")

    def shown_label(self, snap: Snapshot) -> str:
        """The panel's line on what the display shows: samples so far, or which
        preview (raster, or the CPU's and why)."""
        if self.showing == "raster" and self.preview is not None:
            return self.preview.describe()
        if self.showing == "preview":
            return self.preview_note
        return f"spp {snap.spp} / {self.progressive.spp}"

    def view(self) -> View:
        """The view the panel and camera ask for now."""
        st = self.settings
        declared = INTEGRATORS[st.integrator].OPTIONS
        options = tuple((o.name, st.options[o.name]) for o in declared.in_panel())
        return View(
            self.orbit.camera(), st.integrator, options,
            preview=self._drag is not None and self._dragged,
            bump=self.bump_choices[st.bump],
        )  # fmt: skip

    # ---- Frames ------------------------------------------------------------------------

    def display_image(self, image: Snapshot | NDArray[np.float32]) -> NDArray[np.float32]:
        """A render (a snapshot's, or the raster preview's ``(h, w, 3)`` linear image)
        as the display shows it: linear, exposed, clamped, RGBA ``(h, w, 4)`` float32
        (sRGB encoding comes last, in the compositor). The frame's quad stretches it
        over the whole frame, so a preview's smaller image is magnified.

        Made again only when the image or the exposure changed, and then as a new
        array (the GL backend uploads a texture only when its array is a new one).
        """
        if isinstance(image, Snapshot):
            image = image.image
        exposure = self.settings.exposure
        if (
            self._display is not None
            and self._display[0] is image
            and (self._display[1] == exposure)
        ):
            return self._display[2]
        rgba = np.ones((*image.shape[:2], 4), np.float32)
        rgba[..., :3] = np.clip(image * np.float32(2.0**exposure), 0.0, 1.0)
        self._display = (image, exposure, rgba)
        return rgba

    def _shown_image(self, view: View, snap: Snapshot) -> NDArray[np.float32]:
        """What the display shows this frame (and ``showing`` says which): the raster
        preview while the camera moves and until the path tracer's first pass of the
        view lands; otherwise the latest pass (the CPU preview's during a drag)."""
        if self.preview is not None and (view.preview or snap.view != view):
            self.preview.set_bump(view.bump)
            self.showing = "raster"
            return self.preview.render(view.camera)
        self.showing = (
            "preview" if snap.view is not None and snap.view.preview else "render"
        )
        return snap.image

    def draw(
        self, events: Iterable[Event], *, screen: Any = None, wait_spp: int = 0
    ) -> None:
        """Handle ``events``, advance the render, and draw the frame (into ``screen``,
        a window's framebuffer, or offscreen for :meth:`frame`).

        ``wait_spp``: first wait until the view has that many samples per pixel (or
        is done), so that a scripted frame shows the same render on any machine.
        """
        state = self._input(events)
        # The camera's move first, then the pass, then the panel: its labels show the
        # pass this frame displays, and its edits restart the render at once (with
        # background=False their first pass is the next frame's).
        view = self.view()
        self.progressive.set_view(view)
        raster_only = self.preview is not None and view.preview  # no job: nothing to wait
        if self.progressive.background:
            if wait_spp and not raster_only and not self.progressive.wait(wait_spp):
                raise LuxelError(f"the render did not reach {wait_spp} spp in time")
        else:
            self.progressive.step()
            while self.progressive.snapshot().spp < wait_spp and self.progressive.step():
                pass
        snap = self.progressive.snapshot()
        if snap is not self._last and snap.view is not None and not snap.view.preview:
            self.history.append(snap.samples_per_second)
        self._last = snap
        shown = self._shown_image(view, snap)
        self.ui.begin_frame(state)
        save = self._panel(snap)
        ui_list = self.ui.end_frame()
        if save:
            self.save(snap)
        self.progressive.set_view(self.view())
        dl = DrawList(feather=0.0)
        w, h = float(self.width), float(self.height)
        dl.set_texture(IMAGE_TEXTURE)
        quad = np.array(
            [[0, 0, 0, 0, 1, 1, 1, 1], [w, 0, 1, 0, 1, 1, 1, 1],
             [w, h, 1, 1, 1, 1, 1, 1], [0, h, 0, 1, 1, 1, 1, 1]],
            np.float32,
        )  # fmt: skip
        dl.add_triangles(quad, [0, 1, 2, 0, 2, 3])
        dl.set_texture(0)
        dl.append(ui_list)
        textures = {**self.ui.textures, IMAGE_TEXTURE: self.display_image(shown)}
        self.compositor.draw(dl, textures, screen=screen)
        self.frames += 1

    def changed(self) -> bool:
        """Whether a redraw would show something new without input: a pass landed
        since the last frame (a window skips frames that would not)."""
        return self.frames == 0 or self.progressive.snapshot() is not self._last

    def frame(
        self, events: Iterable[Event] = (), *, wait_spp: int = 0
    ) -> tuple[int, int, NDArray[np.float32]]:
        """One frame: ``(width, height, image)``, the image ``(height, width, 4)``
        float32 as the display shows it (sRGB-encoded, alpha 1, row 0 at the top)."""
        self.draw(events, wait_spp=wait_spp)
        return self.width, self.height, self.compositor.read()

    def save(self, snap: Snapshot | None = None) -> Path:
        """Write the current render to ``save_path`` (PNG with the exposure applied,
        or linear EXR) and say so in the panel."""
        snap = snap or self.progressive.snapshot()
        meta = {"spp": snap.spp, "integrator": self.settings.integrator}
        Image(snap.image, meta).save(self.save_path, exposure=self.settings.exposure)
        self.status = f"saved {self.save_path.name} ({snap.spp} spp)"
        return self.save_path

    def close(self) -> None:
        """Stop the render thread and free the preview and the compositor."""
        self.progressive.close()
        if self.preview is not None:
            self.preview.release()
            self.preview = None
        self.compositor.release()


def default_resolution(scene: Scene) -> tuple[int, int]:
    """The scene's resolution, scaled up (aspect kept) until its longer side is at
    least ``MIN_LONG_SIDE`` pixels, so that the panel leaves most of the image in view
    (the Cornell box's 256 x 256 becomes 640 x 640)."""
    w, h = scene.camera.resolution
    scale = max(1.0, MIN_LONG_SIDE / max(w, h))
    return max(1, round(w * scale)), max(1, round(h * scale))


def _inside(rect: tuple[float, float, float, float], pos: tuple[float, float]) -> bool:
    return rect[0] <= pos[0] < rect[2] and rect[1] <= pos[1] < rect[3]


def _compositor(backend: str, width: int, height: int, ctx: Any) -> Any:
    from luxel.viewer.compose import GLCompositor, SoftwareCompositor

    if backend not in ("auto", "gl", "software"):
        raise LuxelError(f"unknown backend {backend!r} (use auto, gl or software)")
    if backend == "software":
        return SoftwareCompositor(width, height)
    if backend == "auto" and ctx is None:
        from luxel.ui.gl import available

        if not available():
            return SoftwareCompositor(width, height)
    return GLCompositor(width, height, ctx=ctx)
