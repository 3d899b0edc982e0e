"""A headless OpenGL context for the raster pipeline (moderngl on EGL).

:func:`create_context` asks EGL for OpenGL 4.5 core first (Mesa's llvmpipe on machines
without a GPU, the GPU's driver where there is one; as ``luxel.ui.gl`` does), then for
4.3, 4.1 and 3.3, and reports what it got. Screen-space derivatives with an explicit
coarse/fine choice (``dFdxCoarse``/``dFdxFine``) are core in GLSL 4.50 and otherwise
need ``GL_ARB_derivative_control``; without either, both methods fall back to
``dFdx``/``dFdy`` (the driver's choice) and :class:`GLInfo` says so.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from luxel.errors import LuxelError

__all__ = [
    "GLInfo",
    "create_context",
    "context_info",
    "available",
    "unavailable_reason",
]

#: Core versions tried in order (moderngl's ``require`` codes).
VERSIONS = (450, 430, 410, 330)


@dataclass(frozen=True)
class GLInfo:
    """What the context offers.

    Attributes
    ----------
    version : int
        Core version obtained, as moderngl codes it (450 = OpenGL 4.5).
    glsl : int
        The ``#version`` the shaders use.
    derivative_control : bool
        ``dFdxFine``/``dFdxCoarse`` exist (GL 4.5 or ``ARB_derivative_control``).
    coarse_is_fine : bool
        The driver's ``dFdxCoarse`` differs per pixel row like ``dFdxFine`` (measured
        by :func:`_probe_coarse`; Mesa 22's llvmpipe does this). The shaders then build
        coarse derivatives from fine ones, so ``quad_coarse`` still means one
        difference per 2x2 quad (its top row and left column).
    renderer, version_string : str
        ``GL_RENDERER`` and ``GL_VERSION``.
    notes : tuple of str
        Fallbacks taken, for the user.
    """

    version: int
    glsl: int
    derivative_control: bool
    coarse_is_fine: bool
    renderer: str
    version_string: str
    notes: tuple[str, ...] = ()


def create_context() -> tuple[Any, GLInfo]:
    """A standalone EGL context, the highest core version of :data:`VERSIONS` offered.

    Raises
    ------
    LuxelError
        moderngl is missing or EGL gives no context (no Mesa / driver).
    """
    try:
        import moderngl
    except ImportError:
        raise LuxelError(
            "the raster pipeline needs moderngl (pip install 'luxel[gl]')"
        ) from None
    last: Exception | None = None
    for version in VERSIONS:
        try:
            ctx = moderngl.create_standalone_context(backend="egl", require=version)
        except Exception as err:  # noqa: BLE001 - any failure: try a lower version
            last = err
            continue
        return ctx, context_info(ctx)
    raise LuxelError(f"no OpenGL context through EGL ({type(last).__name__}: {last})")


def context_info(ctx: Any) -> GLInfo:
    """What an existing context offers (a window's, or one of :func:`create_context`):
    the same probes, so the raster shaders can be compiled on it."""
    info = ctx.info
    got = int(ctx.version_code)
    extensions = getattr(ctx, "extensions", set())
    control = got >= 450 or "GL_ARB_derivative_control" in extensions
    notes = []
    if got < 450:
        notes.append(
            f"OpenGL 4.5 core is not offered here; using {got // 100}.{got % 100 // 10}"
        )
    glsl = min(got, 450)
    coarse_is_fine = False
    if control:
        coarse_is_fine = _probe_coarse(ctx, glsl)
        if coarse_is_fine:
            notes.append(
                "the driver's dFdxCoarse is per pixel row (as dFdxFine): "
                "quad_coarse is built from fine derivatives"
            )
    else:
        notes.append(
            "no derivative control: quad_fine and quad_coarse both use dFdx/dFdy"
        )
    return GLInfo(
        version=got,
        glsl=glsl,
        derivative_control=control,
        coarse_is_fine=coarse_is_fine,
        renderer=str(info.get("GL_RENDERER", "?")),
        version_string=str(info.get("GL_VERSION", "?")),
        notes=tuple(notes),
    )


def _probe_coarse(ctx: Any, glsl: int) -> bool:
    """Whether ``dFdxCoarse(x y)`` differs between the two rows of a 2x2 quad."""
    import numpy as np

    ext = "" if glsl >= 450 else "#extension GL_ARB_derivative_control : require\n"
    head = f"#version {glsl} core\n{ext}"
    prog = ctx.program(
        vertex_shader=head + "in vec2 p; void main() { gl_Position = vec4(p, 0, 1); }",
        fragment_shader=head + "out vec4 f; void main() { float v = gl_FragCoord.x * "
        "gl_FragCoord.y; f = vec4(dFdxCoarse(v), 0, 0, 1); }",
    )
    vbo = ctx.buffer(np.array([-1, -1, 3, -1, -1, 3], "f4").tobytes())
    vao = ctx.vertex_array(prog, [(vbo, "2f", "p")])
    tex = ctx.texture((2, 2), 4, dtype="f4")
    fbo = ctx.framebuffer([tex])
    try:
        fbo.use()
        ctx.viewport = (0, 0, 2, 2)
        vao.render()
        ddx = np.frombuffer(fbo.read(components=4, dtype="f4"), "f4").reshape(2, 2, 4)
    finally:
        for obj in (fbo, tex, vao, vbo, prog):
            obj.release()
    # d(x y)/dx = y: one value per quad for coarse derivatives, one per row for fine.
    return bool(ddx[0, 0, 0] != ddx[1, 0, 0])


def unavailable_reason() -> str | None:
    """Why no context can be made here, or None when one can."""
    try:
        ctx, _ = create_context()
    except LuxelError as err:
        return str(err)
    ctx.release()
    return None


def available() -> bool:
    """Whether :func:`create_context` works on this machine."""
    return unavailable_reason() is None
