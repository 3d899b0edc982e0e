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

__all__ = ["GLInfo", "create_context", "available", "unavailable_reason"]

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
    renderer, version_string : str
        ``GL_RENDERER`` and ``GL_VERSION``.
    notes : tuple of str
        Fallbacks taken, for the user.
    """

    version: int
    glsl: int
    derivative_control: bool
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
        info = ctx.info
        got = int(getattr(ctx, "version_code", version))
        extensions = getattr(ctx, "extensions", set())
        control = got >= 450 or "GL_ARB_derivative_control" in extensions
        notes = []
        if got < 450:
            notes.append(f"OpenGL 4.5 core is not offered here; using {got // 100}."
                         f"{got % 100 // 10}")  # fmt: skip
        if not control:
            notes.append("no derivative control: quad_fine and quad_coarse both use "
                         "dFdx/dFdy")  # fmt: skip
        return ctx, GLInfo(
            version=got,
            glsl=min(got, 450),
            derivative_control=control,
            renderer=str(info.get("GL_RENDERER", "?")),
            version_string=str(info.get("GL_VERSION", "?")),
            notes=tuple(notes),
        )
    raise LuxelError(f"no OpenGL context through EGL ({type(last).__name__}: {last})")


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
