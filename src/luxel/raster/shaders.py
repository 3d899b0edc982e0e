"""GLSL of the raster pipeline: one vertex and one fragment shader, two vertex layouts.

Written from the formulas (``docs/derivative-maps.md``), not ported from the path
tracer. The fragment shader holds every bump method; ``bump_method`` (a uniform, the
``METHOD_*`` constants below) picks one per draw:

=================  ===========================================================
method             ``beta_s, beta_t`` (the height's screen-space derivatives)
=================  ===========================================================
``surface``        exact derivatives of the reconstruction ``(dh/du, dh/dv)``,
                   chain rule with ``dFdx(uv)``, ``dFdy(uv)``
``samples``        ``h(uv + dFdx(uv)) - h(uv)`` and the same in y: two extra
                   reconstructions per pixel (the seed's alleviation)
``quad_fine``      ``dFdxFine(h)``, ``dFdyFine(h)``: differences within the pixel's
                   own row / column of the 2x2 quad
``quad_coarse``    ``dFdxCoarse(h)``, ``dFdyCoarse(h)``: one difference per quad
``derivative``     a derivative map's ``(dh/du, dh/dv)``, chain rule as ``surface``
``normal_map``     tangent-space normal, MikkTSpace tangent from the vertex layout,
                   bitangent ``sign * cross(n, t)``, through the surface gradient
=================  ===========================================================

All methods end in Mikkelsen's surface gradient with ``sigma_s = dFdx(p)``, ``sigma_t
= dFdy(p)`` (the normal map with ``t`` and ``b``) and ``n' = normalize(n - grad)``.
The image is drawn upside down (GL row 0 is the image's top row), so window y runs
down the image as the path tracer's ray differentials do: one-sided differences
(``samples``) look at the same neighbours, and a 2x2 quad's first pixel, whose row
and column coarse derivatives use on common hardware, is its top-left one.
Textures are read with ``texelFetch`` and filtered in the shader (bilinear or the
uniform cubic B-spline, repeat wrapping), so every method reconstructs exactly the
surface the path tracer does; the texel rows are uploaded bottom row first, so texel
``(i, j)`` has its centre at ``((i + 1/2) / W, (j + 1/2) / H)`` in luxel's uv.

Without GL 4.5 (or ``ARB_derivative_control``) the fine and coarse variants both fall
back to ``dFdx``/``dFdy``, whose choice is the driver's; :mod:`luxel.raster.context`
says so.

Shading: emission, Lambert plus normalised Blinn-Phong ``kd / pi + ks (n + 8) / (8 pi)
cos^n theta_h`` for up to ``MAX_LIGHTS`` point-like lights (point, spot with pbrt-v4's
smoothstep falloff, directional, and the samples standing in for area lights:
:mod:`luxel.raster.scene`), plus a constant ambient term ``kd * L_env`` for an
environment (its unoccluded irradiance ``pi L_env`` times ``kd / pi``). No shadows.
"""

from __future__ import annotations

__all__ = [
    "MAX_LIGHTS",
    "METHODS",
    "vertex_source",
    "fragment_source",
    "LIGHT_POINT",
    "LIGHT_SPOT",
    "LIGHT_DIRECTIONAL",
    "LIGHT_AREA",
    "LIGHT_AREA_TWOSIDED",
]

#: Lights a draw sees (uniform arrays; the area-light samples count).
MAX_LIGHTS = 64

#: ``bump_method`` values.
METHODS = {
    "none": 0,
    "surface": 1,
    "samples": 2,
    "quad_fine": 3,
    "quad_coarse": 4,
    "derivative": 5,
    "normal_map": 6,
}

LIGHT_POINT = 0
LIGHT_SPOT = 1
LIGHT_DIRECTIONAL = 2
LIGHT_AREA = 3
LIGHT_AREA_TWOSIDED = 4

_VERTEX = """
uniform mat4 view_proj;
in vec3 in_pos;
in vec3 in_normal;
in vec2 in_uv;
out vec3 v_pos;
out vec3 v_normal;
out vec2 v_uv;
#ifdef HAS_TANGENT
in vec4 in_tangent;
out vec4 v_tangent;
#endif
void main() {
    // Vertices are in world space already (luxel's shapes are).
    v_pos = in_pos;
    v_normal = in_normal;
    v_uv = in_uv;
#ifdef HAS_TANGENT
    v_tangent = in_tangent;
#endif
    gl_Position = view_proj * vec4(in_pos, 1.0);
}
"""

_FRAGMENT = """
const float PI = 3.14159265358979;
in vec3 v_pos;
in vec3 v_normal;
in vec2 v_uv;
#ifdef HAS_TANGENT
in vec4 v_tangent;
#endif
out vec4 frag;

uniform vec3 eye;
uniform int output_mode;        // 0 shaded radiance, 1 raw normal, 2 albedo

// ---- Material: Lambert + normalised Blinn-Phong, emission ----------------------------
uniform vec3 kd;
uniform vec3 ks;
uniform float exponent;
uniform float spec_norm;        // 1, or Blinn-Phong's "exact" renormalisation
uniform vec3 emission;
uniform int emit_twosided;
uniform int has_texture;
uniform sampler2D base_tex;
uniform ivec2 base_size;
uniform vec4 base_map;          // uv scale (xy) and offset (zw)
uniform int base_nearest;

// ---- Bump -----------------------------------------------------------------------------
uniform int bump_method;
uniform int bump_bicubic;
uniform sampler2D bump_tex;
uniform ivec2 bump_size;
uniform vec4 bump_map;          // uv scale (xy) and offset (zw)
uniform float bump_scale;

// ---- Lights ---------------------------------------------------------------------------
uniform int n_lights;
uniform vec4 light_pos[MAX_LIGHTS];    // xyz, w = type
uniform vec4 light_dir[MAX_LIGHTS];    // spot axis / travel direction / emitter normal;
                                       // w = cos of the spot's cone
uniform vec4 light_color[MAX_LIGHTS];  // intensity or irradiance; w = cos falloff start
uniform vec3 ambient;

// ---- Texel access: repeat wrapping, row j counted from the bottom --------------------
vec4 texel(sampler2D s, ivec2 size, int i, int j) {
    i = ((i % size.x) + size.x) % size.x;
    j = ((j % size.y) + size.y) % size.y;
    return texelFetch(s, ivec2(i, j), 0);
}

vec4 bilinear(sampler2D s, ivec2 size, vec2 uv) {
    vec2 x = uv * vec2(size) - 0.5;
    vec2 c = floor(x);
    vec2 f = x - c;
    int i = int(c.x);
    int j = int(c.y);
    vec4 bottom = mix(texel(s, size, i, j), texel(s, size, i + 1, j), f.x);
    vec4 top = mix(texel(s, size, i, j + 1), texel(s, size, i + 1, j + 1), f.x);
    return mix(bottom, top, f.y);
}

// Height and its exact uv derivatives: (h, dh/du, dh/dv).
vec3 height_bilinear(vec2 uv) {
    vec2 x = uv * vec2(bump_size) - 0.5;
    vec2 c = floor(x);
    vec2 f = x - c;
    int i = int(c.x);
    int j = int(c.y);
    float h00 = texel(bump_tex, bump_size, i, j).r;
    float h10 = texel(bump_tex, bump_size, i + 1, j).r;
    float h01 = texel(bump_tex, bump_size, i, j + 1).r;
    float h11 = texel(bump_tex, bump_size, i + 1, j + 1).r;
    float bottom = mix(h00, h10, f.x);
    float top = mix(h01, h11, f.x);
    float dx = mix(h10 - h00, h11 - h01, f.y);
    return vec3(mix(bottom, top, f.y), dx * float(bump_size.x),
                (top - bottom) * float(bump_size.y));
}

// Uniform cubic B-spline weights (w) and their derivatives (d) at offset t in [0, 1).
void bspline(float t, out vec4 w, out vec4 d) {
    float s = 1.0 - t;
    w = vec4(s * s * s, 3.0 * t * t * t - 6.0 * t * t + 4.0,
             -3.0 * t * t * t + 3.0 * t * t + 3.0 * t + 1.0, t * t * t) / 6.0;
    d = vec4(-0.5 * s * s, 1.5 * t * t - 2.0 * t, -1.5 * t * t + t + 0.5, 0.5 * t * t);
}

vec3 height_bicubic(vec2 uv) {
    vec2 x = uv * vec2(bump_size) - 0.5;
    vec2 c = floor(x);
    vec2 f = x - c;
    int i = int(c.x);
    int j = int(c.y);
    vec4 wx, dx, wy, dy;
    bspline(f.x, wx, dx);
    bspline(f.y, wy, dy);
    vec3 acc = vec3(0.0);
    for (int b = 0; b < 4; ++b) {
        float row = 0.0;
        float drow = 0.0;
        for (int a = 0; a < 4; ++a) {
            float t = texel(bump_tex, bump_size, i - 1 + a, j - 1 + b).r;
            row += wx[a] * t;
            drow += dx[a] * t;
        }
        acc += vec3(wy[b] * row, wy[b] * drow, dy[b] * row);
    }
    return vec3(acc.x, acc.y * float(bump_size.x), acc.z * float(bump_size.y));
}

vec3 height(vec2 uv) {
    return bump_bicubic != 0 ? height_bicubic(uv) : height_bilinear(uv);
}

// Mikkelsen 2010: grad = (beta_s (sigma_t x n) + beta_t (n x sigma_s)) / det, with the
// signed det = sigma_s . (sigma_t x n); (nearly) parallel directions: no bump.
vec3 surface_gradient(vec3 n, vec3 ss, vec3 st, float bs, float bt) {
    vec3 r1 = cross(st, n);
    vec3 r2 = cross(n, ss);
    float det = dot(ss, r1);
    if (!(abs(det) > 1e-6 * length(ss) * length(st))) {
        return vec3(0.0);
    }
    return (bs * r1 + bt * r2) / det;
}

vec3 bumped_normal(vec3 n) {
    if (bump_method == 0) {
        return n;
    }
    vec2 tuv = v_uv * bump_map.xy + bump_map.zw;
    if (bump_method == 6) {
#ifdef HAS_TANGENT
        // Mikkelsen 2020, listing 2: tangent-space normal -> height derivatives along
        // t and b (z kept >= 1/128 max(|x|, |y|)), then the surface gradient.
        vec3 m = bilinear(bump_tex, bump_size, tuv).xyz;
        m.xy *= bump_scale * sign(bump_map.xy);
        float z = max(abs(m.z), max(abs(m.x), abs(m.y)) / 128.0);
        vec3 t = v_tangent.xyz;
        vec3 b = (v_tangent.w >= 0.0 ? 1.0 : -1.0) * cross(n, t);
        vec3 grad = (-m.x / z) * t + (-m.y / z) * b;
        return normalize(n - grad);
#else
        return n;
#endif
    }
    // The projection draws the image upside down (luxel.raster.scene), so GL's window
    // y runs down the image and dFdy is the path tracer's "one pixel down".
    vec3 dpdx = DFDX(v_pos);
    vec3 dpdy = DFDY(v_pos);
    vec2 duvdx = DFDX(tuv);
    vec2 duvdy = DFDY(tuv);
    float bs;
    float bt;
    if (bump_method == 5) {
        // Derivative map: texel-space (dh/di, dh/dj) times the size is uv space.
        vec2 d = bilinear(bump_tex, bump_size, tuv).xy * vec2(bump_size);
        bs = dot(d, duvdx);
        bt = dot(d, duvdy);
    } else if (bump_method == 1) {
        vec3 h = height(tuv);
        bs = dot(h.yz, duvdx);  // chain rule: dh/dx = dh/du du/dx + dh/dv dv/dx
        bt = dot(h.yz, duvdy);
    } else if (bump_method == 2) {
        float h0 = height(tuv).x;
        bs = height(tuv + duvdx).x - h0;
        bt = height(tuv + duvdy).x - h0;
    } else {
        float h0 = height(tuv).x;
        if (bump_method == 3) {
            bs = DFDX_FINE(h0);
            bt = DFDY_FINE(h0);
        } else {
#ifdef EMULATE_COARSE
            // The quad's top row and left column from fine derivatives: a pixel in
            // the lower row subtracts the change of ddx down its column (and the
            // right column likewise for ddy). Every pixel of the quad runs both.
            float fx = dFdxFine(h0);
            float fy = dFdyFine(h0);
            float lower = float(int(gl_FragCoord.y) & 1);
            float right = float(int(gl_FragCoord.x) & 1);
            bs = fx - lower * dFdyFine(fx);
            bt = fy - right * dFdxFine(fy);
#else
            bs = DFDX_COARSE(h0);
            bt = DFDY_COARSE(h0);
#endif
        }
    }
    vec3 grad = surface_gradient(n, dpdx, dpdy, bump_scale * bs, bump_scale * bt);
    return normalize(n - grad);
}

vec3 base_color() {
    if (has_texture == 0) {
        return kd;
    }
    vec2 uv = v_uv * base_map.xy + base_map.zw;
    if (base_nearest != 0) {
        ivec2 ij = ivec2(floor(uv * vec2(base_size)));
        return texel(base_tex, base_size, ij.x, ij.y).rgb;
    }
    return bilinear(base_tex, base_size, uv).rgb;
}

void main() {
    vec3 n = normalize(v_normal);
    vec3 ns = bumped_normal(n);
    vec3 albedo = base_color();
    if (output_mode == 1) {
        frag = vec4(ns, 1.0);
        return;
    }
    if (output_mode == 2) {
        frag = vec4(albedo, 1.0);
        return;
    }
    // Two-sided shading: the side the camera sees. The front is where the vertex
    // normal points (the path tracer turns its geometric normal to that side too).
    vec3 wo = normalize(eye - v_pos);
    bool front = dot(n, wo) >= 0.0;
    ns *= front ? 1.0 : -1.0;
    vec3 color = (front || emit_twosided != 0) ? emission : vec3(0.0);
    // A textured diffuse colour is kept within 1 - ks, as the path tracer's.
    vec3 kd_eff = min(albedo, vec3(1.0) - ks);
    float lobe = spec_norm * (exponent + 8.0) / (8.0 * PI);
    for (int k = 0; k < n_lights; ++k) {
        int kind = int(light_pos[k].w);
        vec3 wi;
        vec3 li;
        if (kind == 2) {
            wi = -light_dir[k].xyz;
            li = light_color[k].rgb;
        } else {
            vec3 to = light_pos[k].xyz - v_pos;
            float d2 = dot(to, to);
            wi = to * inversesqrt(d2);
            li = light_color[k].rgb / d2;
            if (kind == 1) {
                float c = dot(-wi, light_dir[k].xyz);
                li *= smoothstep(light_dir[k].w, light_color[k].w, c);
            } else if (kind >= 3) {
                float c = dot(-wi, light_dir[k].xyz);
                li *= kind == 4 ? abs(c) : max(c, 0.0);
            }
        }
        float cos_i = dot(ns, wi);
        if (cos_i <= 0.0) {
            continue;
        }
        vec3 h = normalize(wi + wo);
        float spec = lobe * pow(max(dot(ns, h), 0.0), exponent);
        color += (kd_eff / PI + ks * spec) * li * cos_i;
    }
    color += kd_eff * ambient;
    frag = vec4(color, 1.0);
}
"""


def _header(glsl_version: int, derivative_control: bool, tangents: bool) -> str:
    lines = [f"#version {glsl_version} core", f"#define MAX_LIGHTS {MAX_LIGHTS}"]
    if tangents:
        lines.append("#define HAS_TANGENT 1")
    return "\n".join(lines) + "\n"


def vertex_source(glsl_version: int, *, tangents: bool) -> str:
    """The vertex shader for the layout with (or without) a tangent attribute."""
    return _header(glsl_version, True, tangents) + _VERTEX


def fragment_source(
    glsl_version: int,
    *,
    tangents: bool,
    derivative_control: bool,
    emulate_coarse: bool = False,
) -> str:
    """The fragment shader; ``derivative_control`` selects dFdxFine/dFdxCoarse, and
    ``emulate_coarse`` builds coarse derivatives from fine ones (drivers whose coarse
    derivatives are per row, :class:`luxel.raster.context.GLInfo`)."""
    macros = ["#define DFDX dFdxFine", "#define DFDY dFdyFine"]
    if derivative_control and emulate_coarse:
        macros.append("#define EMULATE_COARSE 1")
    if derivative_control:
        macros += [
            "#define DFDX_FINE dFdxFine",
            "#define DFDY_FINE dFdyFine",
            "#define DFDX_COARSE dFdxCoarse",
            "#define DFDY_COARSE dFdyCoarse",
        ]
        if glsl_version < 450:
            macros.insert(0, "#extension GL_ARB_derivative_control : require")
    else:
        macros = [
            "#define DFDX dFdx",
            "#define DFDY dFdy",
            "#define DFDX_FINE dFdx",
            "#define DFDY_FINE dFdy",
            "#define DFDX_COARSE dFdx",
            "#define DFDY_COARSE dFdy",
        ]
    header = _header(glsl_version, derivative_control, tangents)
    return header + "\n".join(macros) + "\n" + _FRAGMENT
