"""The real-time raster pipeline: the same scenes and camera as the path tracer, on GL.

``luxel raster SCENE -o out.png`` (:mod:`luxel.commands.raster`) draws a scene with
OpenGL 4.5 core through moderngl on a headless EGL context (Mesa's llvmpipe without a
GPU), with Lambert + normalised Blinn-Phong shading, the scene's lights (area lights
approximated by point samples) and every bump method of :mod:`luxel.textures.bump`
written in GLSL from the formulas: height maps with screen-space derivatives of the
height (``dFdxFine``/``dFdxCoarse``) or with extra samples, exact derivatives of the
bilinear or bicubic reconstruction, derivative maps by the chain rule, and
tangent-space normal maps with MikkTSpace tangents in the vertex layout.

Modules
    ``context``   the EGL context and what it offers (:class:`GLInfo`)
    ``scene``     a Scene as draws, lights and matrices (plain arrays); vertex memory
    ``shaders``   the GLSL
    ``renderer``  :func:`render_raster`
    ``command``   the ``luxel raster`` subcommand
"""

from __future__ import annotations

from luxel.raster.context import GLInfo, available, create_context, unavailable_reason
from luxel.raster.renderer import OUTPUTS, RasterResult, render_raster

__all__ = [
    "GLInfo",
    "OUTPUTS",
    "RasterResult",
    "available",
    "create_context",
    "render_raster",
    "unavailable_reason",
]
