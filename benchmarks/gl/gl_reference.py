"""Independent OpenGL reference renderer: moderngl + headless EGL on Mesa llvmpipe (CPU).

Used to time OpenGL against ombrage and as an independent image reference (PSNR).
See README.md in this folder for installation and the exact lighting model.

The configuration a competent OpenGL user would write for this frame, so that the timing is
fair to OpenGL: an RGBA8 colour renderbuffer and an 8-bit read-back (``read_into`` a
preallocated numpy array, the image ombrage's ``Frame.image`` also delivers), one program
per light count with the count compiled in (``#define N_LIGHTS``), static geometry in one
interleaved vertex buffer and one index buffer uploaded once, the fixed state set once.

Mesh upload: ``GLRenderer.upload(positions, normals, faces)`` creates the buffers once.
``render`` re-uploads only when it is given different array *objects* than the last upload
(an ``is`` check; the renderer keeps references, so ids cannot be recycled). Arrays that are
modified in place are NOT noticed: call ``upload`` again. ``time_frames`` uploads before timing.
"""
from __future__ import annotations

import functools
import math
import os
import time

import numpy as np

# Force Mesa's software rasteriser, even on a machine with a GPU (set before any context exists).
os.environ.setdefault("LIBGL_ALWAYS_SOFTWARE", "1")
os.environ.setdefault("GALLIUM_DRIVER", "llvmpipe")
_MESA_EGL_VENDOR = "/usr/share/glvnd/egl_vendor.d/50_mesa.json"
if os.path.exists(_MESA_EGL_VENDOR):
    os.environ.setdefault("__EGL_VENDOR_LIBRARY_FILENAMES", _MESA_EGL_VENDOR)

MAX_LIGHTS = 8                  # a limit of this reference, not of GL: programs are compiled per count

_LIGHTING = """
uniform vec3 light_pos[LIGHT_SLOTS];
uniform vec3 light_rad[LIGHT_SLOTS];
uniform vec3 light_att[LIGHT_SLOTS];   // (constant, linear, quadratic)
uniform vec3 eye, ambient, m_ambient, m_diffuse, m_specular, m_emission;
uniform float shininess;

vec3 shade(vec3 p, vec3 n) {
    vec3 c = m_emission + m_ambient * ambient;
    vec3 v = normalize(eye - p);
    for (int i = 0; i < N_LIGHTS; ++i) {
        vec3 dl = light_pos[i] - p;
        float d = length(dl);
        vec3 l = dl / d;
        float ndl = dot(n, l);
        if (ndl > 0.0) {
            float fa = 1.0 / (light_att[i].x + light_att[i].y * d + light_att[i].z * d * d);
            float spec = pow(max(dot(n, normalize(l + v)), 0.0), shininess);
            c += fa * light_rad[i] * (m_diffuse * ndl + m_specular * spec);
        }
    }
    return clamp(c, 0.0, 1.0);
}
"""

_VS_PASS = """
uniform mat4 clip_from_world;
in vec3 in_pos; in vec3 in_nrm;
out vec3 v_pos; out vec3 v_nrm;
void main() { v_pos = in_pos; v_nrm = in_nrm; gl_Position = clip_from_world * vec4(in_pos, 1.0); }
"""

_SHADERS = {
    # Per-pixel: interpolated world position and normal, normal renormalised.
    "phong": dict(
        vertex_shader=_VS_PASS,
        fragment_shader=_LIGHTING + """
in vec3 v_pos; in vec3 v_nrm; out vec4 f_col;
void main() { f_col = vec4(shade(v_pos, normalize(v_nrm)), 1.0); }
"""),
    # Per-vertex colour (clamped per vertex, like fixed-function GL), interpolated.
    "gouraud": dict(
        vertex_shader=_LIGHTING + """
uniform mat4 clip_from_world;
in vec3 in_pos; in vec3 in_nrm; out vec3 v_col;
void main() { v_col = shade(in_pos, normalize(in_nrm)); gl_Position = clip_from_world * vec4(in_pos, 1.0); }
""",
        fragment_shader="in vec3 v_col; out vec4 f_col;\nvoid main() { f_col = vec4(v_col, 1.0); }\n"),
    # Once per face: at the centroid, geometric face normal oriented like the summed vertex normals.
    # (Unshared vertices carrying the face's normal and centre, without a geometry shader, took
    # the same time on llvmpipe.)
    "flat": dict(
        vertex_shader=_VS_PASS,
        geometry_shader=_LIGHTING + """
layout(triangles) in; layout(triangle_strip, max_vertices = 3) out;
in vec3 v_pos[]; in vec3 v_nrm[]; flat out vec3 g_col;
void main() {
    vec3 n = normalize(cross(v_pos[1] - v_pos[0], v_pos[2] - v_pos[0]));
    if (dot(n, v_nrm[0] + v_nrm[1] + v_nrm[2]) < 0.0) n = -n;
    vec3 c = shade((v_pos[0] + v_pos[1] + v_pos[2]) / 3.0, n);
    for (int i = 0; i < 3; ++i) { g_col = c; gl_Position = gl_in[i].gl_Position; EmitVertex(); }
    EndPrimitive();
}
""",
        fragment_shader="flat in vec3 g_col; out vec4 f_col;\nvoid main() { f_col = vec4(g_col, 1.0); }\n"),
}

# Window y points up in GL and down in an image: the projection is flipped (y -> -y) so that
# GL writes the rows top first and the read-back is the image as it is, with no copy. Only
# the winding seen by GL changes, which nothing here uses (no culling, no gl_FrontFacing).
_FLIP_Y = np.diag([1.0, -1.0, 1.0, 1.0])


def _source(shading: str, n_lights: int) -> dict:
    """The GLSL of ``shading`` with the light count compiled in (its loop bound a constant)."""
    head = f"#version 330\n#define N_LIGHTS {n_lights}\n#define LIGHT_SLOTS {max(n_lights, 1)}\n"
    return {stage: head + text for stage, text in _SHADERS[shading].items()}


def _create_context():
    import moderngl
    return moderngl.create_standalone_context(backend="egl")


@functools.lru_cache(maxsize=None)
def gl_available() -> tuple[bool, str]:
    """(True, "") if a headless EGL llvmpipe context can be created, else (False, reason). Never raises."""
    try:
        ctx = _create_context()
        try:
            name = ctx.info["GL_RENDERER"]
        finally:
            ctx.release()
        if "llvmpipe" not in name:
            return False, f"GL_RENDERER is {name!r}, not llvmpipe"
        return True, ""
    except Exception as e:  # noqa: BLE001 - any failure means "not available"
        return False, f"{type(e).__name__}: {e}"


class GLRenderer:
    """One EGL context, one framebuffer (RGBA8 colour, DEPTH_COMPONENT24 depth renderbuffers)
    and the 8-bit image it is read back into, reusable across frames."""

    def __init__(self, width, height, require_llvmpipe=True):
        import moderngl
        self._mgl = moderngl
        self.width, self.height = int(width), int(height)
        self.ctx = _create_context()
        self.renderer_name: str = self.ctx.info["GL_RENDERER"]
        if require_llvmpipe and "llvmpipe" not in self.renderer_name:
            self.ctx.release()
            raise RuntimeError(f"GL_RENDERER is {self.renderer_name!r}, not llvmpipe")
        size = (self.width, self.height)
        self.fbo = self.ctx.framebuffer(
            color_attachments=[self.ctx.renderbuffer(size, components=4, dtype="f1")],
            depth_attachment=self.ctx.depth_renderbuffer(size))
        # RGBA: the renderbuffer's own layout, so the read-back is a copy (RGB costs a conversion)
        self.image = np.empty((self.height, self.width, 4), np.uint8)
        self.programs = {}       # (shading, light count) -> program, compiled on first use
        self._mesh = None        # (positions, normals, faces) objects of the last upload
        self._buffers = []
        self._vaos = {}
        # The fixed state, once: this framebuffer, depth test LESS, no culling, no blending.
        self.fbo.use()
        self.ctx.viewport = (0, 0, self.width, self.height)
        self.ctx.disable(moderngl.CULL_FACE | moderngl.BLEND)
        self.ctx.enable(moderngl.DEPTH_TEST)
        self.ctx.depth_func = "<"

    def program(self, shading: str, n_lights: int):
        """The program of ``shading`` for ``n_lights`` point lights (compiled once)."""
        key = (shading, n_lights)
        if key not in self.programs:
            self.programs[key] = self.ctx.program(**_source(shading, n_lights))
        return self.programs[key]

    def upload(self, positions, normals, faces):
        """One interleaved vertex buffer (position, normal: 6 float32) and one index buffer
        (uint16 when there are fewer than 65536 vertices), once (not part of the timed frame)."""
        for obj in list(self._vaos.values()) + self._buffers:
            obj.release()
        vertices = np.hstack([np.asarray(positions, "f4"), np.asarray(normals, "f4")])
        self._index_size = 2 if len(vertices) < 2**16 else 4
        indices = np.asarray(faces).astype(f"u{self._index_size}")
        self._buffers = [self.ctx.buffer(vertices.tobytes()), self.ctx.buffer(indices.tobytes())]
        self._vaos = {}
        self._mesh = (positions, normals, faces)

    def _vao(self, prog):
        if id(prog) not in self._vaos:
            vbo, ibo = self._buffers
            self._vaos[id(prog)] = self.ctx.vertex_array(prog, [(vbo, "3f 3f", "in_pos", "in_nrm")], index_buffer=ibo,
                                                         index_element_size=self._index_size)
        return self._vaos[id(prog)]

    def render(self, positions, normals, faces, clip_from_world, eye, lights, ambient, material,
               background=(0, 0, 0), shading="phong") -> np.ndarray:
        """Draw, finish, read back: (H, W, 4) uint8, row 0 = top, alpha 1 (linear colour,
        unorm8). It is ``self.image``, overwritten by the next frame: copy it to keep it."""
        if shading not in _SHADERS:
            raise ValueError(f"shading must be one of {sorted(_SHADERS)}, got {shading!r}")
        if len(lights) > MAX_LIGHTS:
            raise ValueError(f"at most {MAX_LIGHTS} lights, got {len(lights)}")
        if self._mesh is None or any(a is not b for a, b in zip(self._mesh, (positions, normals, faces))):
            self.upload(positions, normals, faces)
        prog = self.program(shading, len(lights))
        self._set_uniforms(prog, clip_from_world, eye, lights, ambient, material)
        bg = [float(c) for c in background]
        self.fbo.clear(bg[0], bg[1], bg[2], 1.0, depth=1.0)
        self._vao(prog).render(self._mgl.TRIANGLES)
        self.ctx.finish()
        self.fbo.read_into(self.image, components=4, dtype="f1", alignment=1)
        return self.image

    @staticmethod
    def _set_uniforms(prog, clip_from_world, eye, lights, ambient, material):
        m = material
        uniforms = {
            # column-vector row-major numpy matrix -> transpose = column-major bytes for GL
            "clip_from_world": (_FLIP_Y @ np.asarray(clip_from_world, dtype=np.float64)).T,
            "eye": eye, "ambient": ambient, "m_ambient": m["ambient"], "m_diffuse": m["diffuse"],
            "m_specular": m["specular"], "m_emission": m.get("emission", (0, 0, 0)), "shininess": m["shininess"],
        }
        if lights:
            uniforms.update(light_pos=[li["position"] for li in lights], light_rad=[li["radiance"] for li in lights],
                            light_att=[li.get("attenuation", (1, 0, 0)) for li in lights])
        for name, value in uniforms.items():
            if name in prog:  # unused uniforms are optimised away by the compiler
                prog[name].write(np.ascontiguousarray(value, dtype="f4").tobytes())

    def release(self):
        self.ctx.release()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.release()


def time_frames(renderer, frames=10, **scene) -> list[float]:
    """Wall time (ms) of each of `frames` frames after one warm-up frame.

    Each frame includes uniform setup, clear, draw, ctx.finish() and the 8-bit glReadPixels read-back
    (RGBA, GL_UNSIGNED_BYTE) into the renderer's preallocated numpy image. The mesh is uploaded once
    before, untimed; the program of the light count is compiled in the warm-up frame. The first light
    is rotated by 0.01 rad about the world Y axis every frame so that nothing can be cached between
    frames.
    """
    lights = [dict(light) for light in scene.pop("lights")]
    renderer.upload(scene["positions"], scene["normals"], scene["faces"])
    renderer.render(lights=lights, **scene)  # warm-up (shader/JIT compilation)
    c, s = math.cos(0.01), math.sin(0.01)
    times = []
    for _ in range(frames):
        x, y, z = (float(v) for v in lights[0]["position"])
        lights[0]["position"] = (c * x + s * z, y, -s * x + c * z)
        t0 = time.perf_counter()
        renderer.render(lights=lights, **scene)
        times.append((time.perf_counter() - t0) * 1e3)
    return times
