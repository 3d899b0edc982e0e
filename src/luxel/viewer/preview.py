"""The raster preview: what the viewer shows while the camera moves.

:class:`RasterPreview` draws the scene with luxel's OpenGL pipeline
(:mod:`luxel.raster`: Lambert + normalised Blinn-Phong, the scene's lights as point
samples, every bump method in GLSL, the path tracer's camera) on the UI thread, on
the compositor's own context where it has one (a window's, or the headless EGL one)
and otherwise on a headless EGL context of its own. The scene is prepared and uploaded
once per bump choice; each camera change only redraws it
(:class:`luxel.raster.renderer.Rasterizer`) and reads back the image, which the
viewer shows in place of the render (textured over the whole frame, so a smaller
image is simply magnified, nearest texel).

Resolution
    On a GPU a frame takes well under a millisecond; on llvmpipe (Mesa's CPU driver)
    the Cornell box costs about 0.7 us per pixel on 2 cores (640 x 480 shaded: 210 ms,
    measured). The preview therefore draws at ``1/scale`` of the view's resolution,
    ``scale`` chosen after every frame so that the predicted frame time (its measured
    cost per pixel, a running mean) fits ``budget_ms``: full resolution on a GPU,
    about 1/4 on this 2-core machine, keeping the UI above 30 frames per second while
    the camera moves. ``scale=`` fixes it instead (tests).

Where no GL context can be made (no moderngl, no EGL) :func:`open_preview` returns
None and the reason, and the viewer falls back to the path tracer's cheap preview
(albedo, 1 spp, quarter resolution), saying so in its panel.
"""

from __future__ import annotations

import logging
import math
import time
from typing import Any

import numpy as np
from numpy.typing import NDArray

from luxel.cameras import PerspectiveCamera
from luxel.errors import LuxelError
from luxel.scene.model import Scene
from luxel.viewer.bump import SCENE, apply_to_scene

__all__ = ["RasterPreview", "open_preview", "BUDGET_MS", "MAX_SCALE"]

log = logging.getLogger(__name__)

#: Milliseconds a preview frame may take: a 30 fps frame is 33 ms, of which the panel
#: and the compositor take about 12 on llvmpipe (docs/ui.md, "Measured frame rate").
BUDGET_MS = 15.0
#: The coarsest preview: 1/8 of the view's resolution.
MAX_SCALE = 8
#: Weight of the newest frame in the running mean of the cost per pixel.
_SMOOTHING = 0.3


class RasterPreview:
    """Draws ``scene`` from any camera with the raster pipeline.

    Parameters
    ----------
    scene : Scene
    ctx : moderngl.Context
        Kept open (the caller owns it).
    info : luxel.raster.GLInfo
        Of ``ctx`` (:func:`luxel.raster.context.context_info`).
    budget_ms : float
        Target milliseconds per preview frame (chooses the scale; see the module).
    scale : int, optional
        Fixed resolution divisor instead of the adaptive one.
    own_context : bool
        Release ``ctx`` with the preview (a context made for it).
    """

    def __init__(
        self,
        scene: Scene,
        ctx: Any,
        info: Any,
        *,
        budget_ms: float = BUDGET_MS,
        scale: int | None = None,
        own_context: bool = False,
    ) -> None:
        if scale is not None and not 1 <= scale <= MAX_SCALE:
            raise LuxelError(f"preview scale must be 1 to {MAX_SCALE}, got {scale}")
        self.scene, self.ctx, self.info = scene, ctx, info
        self.budget_ms = budget_ms
        self.fixed = scale is not None
        # Before the first timed frame: a guess that suits a CPU driver (the first
        # frame is never timed: it includes the driver's shader compilation).
        self.scale = scale if scale is not None else 4
        self.last_ms = 0.0
        self._own = own_context
        self._cost: float | None = None  # ms per pixel, running mean
        self._frames = 0
        self._bump: str | None = None
        self._raster: Any = None
        self._key: tuple[PerspectiveCamera, str, int] | None = None
        self._image: NDArray[np.float32] | None = None
        self.set_bump(SCENE)

    def set_bump(self, choice: str) -> None:
        """Prepare and upload the scene again with the bump ``choice``
        (:mod:`luxel.viewer.bump`); nothing happens when it is the current one."""
        if choice == self._bump:
            return
        from luxel.raster.renderer import Rasterizer
        from luxel.raster.scene import prepare

        prepared = prepare(apply_to_scene(self.scene, choice))
        raster = Rasterizer(self.ctx, self.info, prepared)
        if self._raster is not None:
            self._raster.release()
        self._raster, self._bump, self._key = raster, choice, None
        self._frames = 0  # new programs: the next frame compiles again

    def render(self, camera: PerspectiveCamera) -> NDArray[np.float32]:
        """The scene through ``camera``: ``(h, w, 3)`` float32 linear, row 0 at the
        top, at ``1/scale`` of the camera's resolution. The same array object comes
        back while neither the camera nor the bump choice changed."""
        assert self._raster is not None and self._bump is not None
        key = (camera, self._bump, self.scale)
        if self._image is not None and self._key == key:
            return self._image
        w, h = camera.resolution
        small = camera.with_resolution((max(1, w // self.scale), max(1, h // self.scale)))
        t0 = time.perf_counter()
        image = self._raster.draw(self._raster.prepared.with_camera(small))
        self.last_ms = 1e3 * (time.perf_counter() - t0)  # the read-back waits for it
        self._frames += 1
        pixels = image.shape[0] * image.shape[1]
        if self._frames > 1:
            cost = self.last_ms / pixels
            self._cost = (
                cost
                if self._cost is None
                else (1.0 - _SMOOTHING) * self._cost + _SMOOTHING * cost
            )
            if not self.fixed:
                self.scale = self._scale_for(w * h)
        self._key, self._image = key, image
        return image

    def _scale_for(self, pixels: int) -> int:
        # (pixels / s^2) * cost <= budget  =>  s >= sqrt(pixels * cost / budget)
        assert self._cost is not None
        s = math.ceil(math.sqrt(pixels * self._cost / self.budget_ms) - 1e-9)
        return min(MAX_SCALE, max(1, s))

    def describe(self) -> str:
        """One line for the panel."""
        frac = "full res" if self.scale == 1 else f"1/{self.scale} res"
        return f"preview: raster, {frac}, {self.last_ms:.0f} ms"

    def release(self) -> None:
        """Free the GL objects (and the context, when it was made for the preview)."""
        if self._raster is not None:
            self._raster.release()
            self._raster = None
        if self._own:
            self.ctx.release()


def open_preview(
    scene: Scene, ctx: Any = None, *, scale: int | None = None
) -> tuple[RasterPreview | None, str]:
    """A :class:`RasterPreview` on ``ctx`` (or on a new headless EGL context), or
    ``(None, reason)`` when none can be had (no moderngl, no EGL, shaders that do not
    compile): the viewer then falls back to the path tracer's preview."""
    try:
        from luxel.raster.context import context_info, create_context

        if ctx is None:
            own, info = create_context()
            try:
                return RasterPreview(scene, own, info, scale=scale,
                                     own_context=True), ""  # fmt: skip
            except BaseException:
                own.release()
                raise
        return RasterPreview(scene, ctx, context_info(ctx), scale=scale), ""
    except Exception as err:  # noqa: BLE001 - any GL failure: the fallback preview
        log.info("no raster preview: %s", err)
        return None, str(err) or type(err).__name__
