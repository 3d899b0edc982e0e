"""The raster pipeline's renderer: uploads a prepared scene and draws it with OpenGL.

:func:`render_raster` is the whole pipeline: :func:`luxel.raster.scene.prepare`, a
headless context (:mod:`luxel.raster.context`), one program per vertex layout (the GLSL
of :mod:`luxel.raster.shaders`), a float32 RGBA colour target with a float depth
buffer, one indexed draw per shape, and the framebuffer read back with row 0 at the
top. Frames are timed with ``glFinish`` after each, so a frame's time includes the
GPU's work (on llvmpipe, the CPU's); the first frame, which compiles the shaders'
draw-time variants, is timed apart.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from luxel.errors import LuxelError
from luxel.raster.context import GLInfo, create_context
from luxel.raster.scene import PreparedScene, prepare
from luxel.raster.shaders import fragment_source, vertex_source
from luxel.scene.model import Scene

__all__ = ["OUTPUTS", "RasterResult", "Rasterizer", "render_raster"]

#: What a frame shows: linear radiance, the raw shading normal (as the ``normal``
#: integrator with ``raw = true``), or the base colour (``albedo``).
OUTPUTS = {"shaded": 0, "normal": 1, "albedo": 2}


@dataclass
class RasterResult:
    """A rendered frame and what it cost.

    Attributes
    ----------
    pixels : (H, W, 3) float32
        Linear RGB (or normals / albedo), row 0 at the top.
    coverage : (H, W) bool
        Pixels some triangle covered.
    first_frame_s : float
        The first frame (includes lazy shader work of the driver).
    frame_ms : list of float
        Each further frame, milliseconds.
    gl : GLInfo
    memory : dict
        :meth:`luxel.raster.scene.Memory.as_dict`.
    notes : list of str
        Approximations and fallbacks taken.
    """

    pixels: NDArray[np.float32]
    coverage: NDArray[np.bool_]
    first_frame_s: float
    frame_ms: list[float]
    gl: GLInfo
    memory: dict[str, Any]
    notes: list[str] = field(default_factory=list)

    @property
    def ms_per_frame(self) -> float:
        """Median of the timed frames (the first frame when only one was drawn)."""
        if self.frame_ms:
            return float(np.median(self.frame_ms))
        return self.first_frame_s * 1e3


def _set(program: Any, name: str, value: Any) -> None:
    # Uniforms the compiler removed as unused are absent: skip them.
    if name in program:
        program[name].value = value


class _Uploaded:
    """GL objects of a prepared scene."""

    def __init__(self, ctx: Any, gl: GLInfo, prepared: PreparedScene) -> None:
        import moderngl

        self.ctx = ctx
        self.objects: list[Any] = []
        self.programs = {}
        for tangents in (False, True):
            if not any(d.tangents == tangents for d in prepared.draws):
                continue
            try:
                prog = ctx.program(
                    vertex_shader=vertex_source(gl.glsl, tangents=tangents),
                    fragment_shader=fragment_source(
                        gl.glsl,
                        tangents=tangents,
                        derivative_control=gl.derivative_control,
                        emulate_coarse=gl.coarse_is_fine,
                    ),
                )
            except moderngl.Error as err:
                raise LuxelError(f"raster shaders failed to compile: {err}") from None
            self.programs[tangents] = prog
            self.objects.append(prog)
        self.draws = []
        textures: dict[int, Any] = {}
        for d in prepared.draws:
            prog = self.programs[d.tangents]
            vbo = ctx.buffer(d.vertices.tobytes())
            ibo = ctx.buffer(d.indices.tobytes())
            fmt = "3f 3f 2f 4f" if d.tangents else "3f 3f 2f"
            names = ["in_pos", "in_normal", "in_uv"] + (
                ["in_tangent"] if d.tangents else []
            )
            # Attributes the compiler dropped (an unbumped draw's tangent) are skipped.
            layout = " ".join(
                part if name in prog else f"{4 * int(part[0])}x"
                for part, name in zip(fmt.split(), names, strict=True)
            )
            used = [name for name in names if name in prog]
            vao = ctx.vertex_array(
                prog, [(vbo, layout, *used)], index_buffer=ibo, index_element_size=4
            )
            self.objects += [vao, vbo, ibo]
            base = self._texture(textures, d.texture)
            bump = self._texture(textures, None if d.bump is None else d.bump.texels)
            self.draws.append((d, prog, vao, base, bump))

    def _texture(self, cache: dict[int, Any], texels: NDArray | None) -> Any:
        if texels is None:
            return None
        if id(texels) in cache:
            return cache[id(texels)]
        import moderngl

        a = np.asarray(texels, np.float32)
        channels = 1 if a.ndim == 2 else a.shape[2]
        h, w = a.shape[:2]
        # Bottom row first: texel row j is then luxel's row j from the bottom (v up).
        data = np.ascontiguousarray(a[::-1]).tobytes()
        tex = self.ctx.texture((w, h), channels, data, dtype="f4")
        tex.filter = (moderngl.NEAREST, moderngl.NEAREST)  # filtered in the shader
        cache[id(texels)] = tex
        self.objects.append(tex)
        return tex

    def release(self) -> None:
        for obj in reversed(self.objects):
            obj.release()


def _draw_frame(ctx: Any, up: _Uploaded, prepared: PreparedScene, mode: int) -> None:
    import moderngl

    ctx.enable(moderngl.DEPTH_TEST)
    ctx.disable(moderngl.CULL_FACE | moderngl.BLEND)
    lights = prepared.lights
    for prog in up.programs.values():
        _set(prog, "view_proj", tuple(prepared.view_proj.T.ravel().tolist()))
        _set(prog, "eye", prepared.eye)
        _set(prog, "output_mode", mode)
        _set(prog, "n_lights", lights.count)
        _set(prog, "ambient", lights.ambient)
        for name, arr in (
            ("light_pos", lights.pos),
            ("light_dir", lights.dir),
            ("light_color", lights.color),
        ):
            if name in prog:
                prog[name].write(arr.tobytes())
        _set(prog, "base_tex", 0)
        _set(prog, "bump_tex", 1)
    for d, prog, vao, base, bump in up.draws:
        for name, value in d.uniforms.items():
            _set(prog, name, value)
        if base is not None:
            base.use(0)
        if bump is not None:
            bump.use(1)
        vao.render(moderngl.TRIANGLES)


class Rasterizer:
    """A prepared scene kept uploaded on one context, drawn again for each camera.

    :func:`render_raster` prepares, uploads and releases everything per call; the
    viewer's preview (:mod:`luxel.viewer.preview`) instead keeps the scene's buffers
    and textures and redraws them as the camera moves
    (:meth:`luxel.raster.scene.PreparedScene.with_camera`).

    Parameters
    ----------
    ctx : moderngl.Context
        Kept open: the caller owns it (a window's, or :func:`create_context`'s).
    info : GLInfo
        :func:`luxel.raster.context.context_info` of ``ctx``.
    prepared : PreparedScene
    """

    def __init__(self, ctx: Any, info: GLInfo, prepared: PreparedScene) -> None:
        self.ctx, self.info, self.prepared = ctx, info, prepared
        self._up = _Uploaded(ctx, info, prepared)
        self._target: tuple[Any, Any, Any] | None = None  # colour, depth, framebuffer

    def draw(self, view: PreparedScene, *, output: str = "shaded") -> NDArray[np.float32]:
        """Draw ``view`` (``prepared.with_camera(...)``: the uploaded draws, another
        camera) and read it back: ``(H, W, 3)`` float32 linear, row 0 at the top."""
        w, h = view.resolution
        if self._target is None or self._target[0].size != (w, h):
            self._free_target()
            color = self.ctx.texture((w, h), 4, dtype="f4")
            depth = self.ctx.depth_texture((w, h))
            fbo = self.ctx.framebuffer(color_attachments=[color], depth_attachment=depth)
            self._target = (color, depth, fbo)
        fbo = self._target[2]
        fbo.use()
        self.ctx.viewport = (0, 0, w, h)
        mode = OUTPUTS[output]
        bg = view.background if mode == 0 else (0.0, 0.0, 0.0)
        fbo.clear(bg[0], bg[1], bg[2], 0.0, depth=1.0)
        _draw_frame(self.ctx, self._up, view, mode)
        raw = np.frombuffer(fbo.read(components=3, dtype="f4"), np.float32)
        return raw.reshape(h, w, 3)

    def _free_target(self) -> None:
        if self._target is not None:
            for obj in reversed(self._target):
                obj.release()
            self._target = None

    def release(self) -> None:
        """Free the scene's GL objects and the target (not the context)."""
        self._free_target()
        self._up.release()


def render_raster(
    scene: Scene,
    *,
    output: str = "shaded",
    resolution: tuple[int, int] | None = None,
    method: str | None = None,
    frames: int = 1,
    ctx: Any = None,
    info: GLInfo | None = None,
) -> RasterResult:
    """Draw ``scene`` with OpenGL, headless.

    Parameters
    ----------
    scene : Scene
    output : {"shaded", "normal", "albedo"}
    resolution : (width, height), optional
        Replaces the camera's.
    method : str, optional
        Bump method for every height map (``luxel.textures.bump.BUMP_METHODS``).
    frames : int
        Frames drawn; all but the first are timed into ``frame_ms``.
    ctx, info : optional
        A context (and its :class:`GLInfo`) to draw with, kept open; by default one
        is created and released.

    Raises
    ------
    LuxelError
        No GL context, a shader that does not compile, a bad option.
    """
    if output not in OUTPUTS:
        raise LuxelError(f"output must be one of {', '.join(OUTPUTS)}, got {output!r}")
    if frames < 1:
        raise LuxelError("frames must be at least 1")
    prepared = prepare(scene, method=method, resolution=resolution)
    own = ctx is None
    if own:
        ctx, info = create_context()
    assert info is not None
    up = None
    color = depth = fbo = None
    try:
        w, h = prepared.resolution
        color = ctx.texture((w, h), 4, dtype="f4")
        depth = ctx.depth_texture((w, h))
        fbo = ctx.framebuffer(color_attachments=[color], depth_attachment=depth)
        up = _Uploaded(ctx, info, prepared)
        fbo.use()
        ctx.viewport = (0, 0, w, h)
        mode = OUTPUTS[output]
        bg = prepared.background if mode == 0 else (0.0, 0.0, 0.0)
        times = []
        for _ in range(frames):
            start = time.perf_counter()
            fbo.clear(bg[0], bg[1], bg[2], 0.0, depth=1.0)
            _draw_frame(ctx, up, prepared, mode)
            ctx.finish()
            times.append(time.perf_counter() - start)
        raw = np.frombuffer(fbo.read(components=4, dtype="f4"), np.float32)
        rgba = raw.reshape(h, w, 4)  # drawn upside down: row 0 is the top
    finally:
        if up is not None:
            up.release()
        for obj in (fbo, depth, color):
            if obj is not None:
                obj.release()
        if own:
            ctx.release()
    return RasterResult(
        pixels=np.ascontiguousarray(rgba[..., :3]),
        coverage=rgba[..., 3] > 0.5,
        first_frame_s=times[0],
        frame_ms=[t * 1e3 for t in times[1:]],
        gl=info,
        memory=prepared.memory.as_dict(),
        notes=list(info.notes) + prepared.notes,
    )
