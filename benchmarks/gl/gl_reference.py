"""Independent OpenGL reference renderer: moderngl + headless EGL on Mesa llvmpipe (CPU).

Used to time OpenGL against ombrage and as an independent image reference (PSNR).
See README.md in this folder for installation and the exact lighting model.

Mesh upload: ``GLRenderer.upload(positions, normals, faces)`` creates the VBOs/IBO once.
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

MAX_LIGHTS = 8

_LIGHTING = """
#define MAX_LIGHTS 8
uniform int n_lights;
uniform vec3 light_pos[MAX_LIGHTS];
uniform vec3 light_rad[MAX_LIGHTS];
uniform vec3 light_att[MAX_LIGHTS];   // (constant, linear, quadratic)
uniform vec3 eye, ambient, m_ambient, m_diffuse, m_specular, m_emission;
uniform float shininess;

vec3 shade(vec3 p, vec3 n) {
    vec3 c = m_emission + m_ambient * ambient;
    vec3 v = normalize(eye - p);
    for (int i = 0; i < n_lights; ++i) {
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

_VS_PASS = """#version 330
uniform mat4 clip_from_world;
in vec3 in_pos; in vec3 in_nrm;
out vec3 v_pos; out vec3 v_nrm;
void main() { v_pos = in_pos; v_nrm = in_nrm; gl_Position = clip_from_world * vec4(in_pos, 1.0); }
"""

_SHADERS = {
    # Per-pixel: interpolated world position and normal, normal renormalised.
    "phong": dict(
        vertex_shader=_VS_PASS,
        fragment_shader="#version 330\n" + _LIGHTING + """
in vec3 v_pos; in vec3 v_nrm; out vec4 f_col;
void main() { f_col = vec4(shade(v_pos, normalize(v_nrm)), 1.0); }
"""),
    # Per-vertex colour (clamped per vertex, like fixed-function GL), interpolated.
    "gouraud": dict(
        vertex_shader="#version 330\n" + _LIGHTING + """
uniform mat4 clip_from_world;
in vec3 in_pos; in vec3 in_nrm; out vec3 v_col;
void main() { v_col = shade(in_pos, normalize(in_nrm)); gl_Position = clip_from_world * vec4(in_pos, 1.0); }
""",
        fragment_shader="#version 330\nin vec3 v_col; out vec4 f_col;\n"
                        "void main() { f_col = vec4(v_col, 1.0); }\n"),
    # Once per face: at the centroid, geometric face normal oriented like the summed vertex normals.
    "flat": dict(
        vertex_shader=_VS_PASS,
        geometry_shader="#version 330\n" + _LIGHTING + """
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
        fragment_shader="#version 330\nflat in vec3 g_col; out vec4 f_col;\n"
                        "void main() { f_col = vec4(g_col, 1.0); }\n"),
}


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
    """One EGL context + one framebuffer (RGBA32F colour, DEPTH_COMPONENT24), reusable across frames."""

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
            color_attachments=[self.ctx.renderbuffer(size, components=4, dtype="f4")],
            depth_attachment=self.ctx.depth_renderbuffer(size))
        self.programs = {name: self.ctx.program(**src) for name, src in _SHADERS.items()}
        self._mesh = None        # (positions, normals, faces) objects of the last upload
        self._buffers = []
        self._vaos = {}

    def upload(self, positions, normals, faces):
        """Create the vertex/index buffers (not part of the timed frame)."""
        for obj in list(self._vaos.values()) + self._buffers:
            obj.release()
        ctx = self.ctx
        vbo_p = ctx.buffer(np.ascontiguousarray(positions, dtype="f4").tobytes())
        vbo_n = ctx.buffer(np.ascontiguousarray(normals, dtype="f4").tobytes())
        ibo = ctx.buffer(np.ascontiguousarray(faces, dtype="u4").tobytes())
        self._buffers = [vbo_p, vbo_n, ibo]
        self._vaos = {name: ctx.vertex_array(prog, [(vbo_p, "3f", "in_pos"), (vbo_n, "3f", "in_nrm")],
                                             index_buffer=ibo, index_element_size=4)
                      for name, prog in self.programs.items()}
        self._mesh = (positions, normals, faces)

    def render(self, positions, normals, faces, clip_from_world, eye, lights, ambient, material,
               background=(0, 0, 0), shading="phong") -> np.ndarray:
        """Render and read back. Returns (H, W, 3) float32 linear colour in [0,1], row 0 = top."""
        if shading not in self.programs:
            raise ValueError(f"shading must be one of {sorted(self.programs)}, got {shading!r}")
        if len(lights) > MAX_LIGHTS:
            raise ValueError(f"at most {MAX_LIGHTS} lights, got {len(lights)}")
        if self._mesh is None or any(a is not b for a, b in zip(self._mesh, (positions, normals, faces))):
            self.upload(positions, normals, faces)

        prog = self.programs[shading]
        arr = np.zeros((3, MAX_LIGHTS, 3), dtype="f4")
        for i, light in enumerate(lights):
            arr[:, i] = light["position"], light["radiance"], light.get("attenuation", (1, 0, 0))
        m = material
        uniforms = {
            # column-vector row-major numpy matrix -> transpose = column-major bytes for GL
            "clip_from_world": np.asarray(clip_from_world, dtype="f4").T,
            "n_lights": np.int32(len(lights)), "light_pos": arr[0], "light_rad": arr[1], "light_att": arr[2],
            "eye": eye, "ambient": ambient, "m_ambient": m["ambient"], "m_diffuse": m["diffuse"],
            "m_specular": m["specular"], "m_emission": m.get("emission", (0, 0, 0)), "shininess": m["shininess"],
        }
        for name, value in uniforms.items():
            if name in prog:  # unused uniforms are optimised away by the compiler
                dtype = "i4" if name == "n_lights" else "f4"
                prog[name].write(np.ascontiguousarray(value, dtype=dtype).tobytes())

        ctx, mgl = self.ctx, self._mgl
        self.fbo.use()
        ctx.viewport = (0, 0, self.width, self.height)
        ctx.disable(mgl.CULL_FACE | mgl.BLEND)
        ctx.enable(mgl.DEPTH_TEST)
        ctx.depth_func = "<"
        bg = [float(c) for c in background]
        self.fbo.clear(bg[0], bg[1], bg[2], 1.0, depth=1.0)
        self._vaos[shading].render(mgl.TRIANGLES)
        ctx.finish()
        data = self.fbo.read(components=3, dtype="f4", alignment=1)
        img = np.frombuffer(data, dtype=np.float32).reshape(self.height, self.width, 3)
        return np.ascontiguousarray(img[::-1])  # GL rows are bottom-up

    def release(self):
        self.ctx.release()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.release()


def time_frames(renderer, frames=10, **scene) -> list[float]:
    """Wall time (ms) of each of `frames` frames after one warm-up frame.

    Each frame includes uniform setup, clear, draw, ctx.finish() and the glReadPixels read-back into a
    numpy array. The mesh is uploaded once before, untimed. The first light is rotated by 0.01 rad about
    the world Y axis every frame so that nothing can be cached between frames.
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
