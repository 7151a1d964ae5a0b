"""Demo / self-check of the OpenGL reference renderer (run with /tmp/glvenv/bin/python).

1. Analytic check: a plane z=0 filling the view, compared pixel by pixel with the lighting
   equation evaluated in numpy (float64) at the ray/plane hit point of each pixel centre.
2. Stanford bunny at 640x480 and 1920x1080: PNGs in /tmp and median ms per frame over 10 frames.
"""
import statistics
import sys

import numpy as np
import trimesh
from gl_reference import GLRenderer, gl_available, time_frames
from PIL import Image

BUNNY = "/work/shared/data/meshes/stanford-bunny.obj"


def look_at(eye, target, up):
    eye, target, up = (np.asarray(v, dtype=np.float64) for v in (eye, target, up))
    f = target - eye
    f /= np.linalg.norm(f)
    s = np.cross(f, up)
    s /= np.linalg.norm(s)
    u = np.cross(s, f)
    m = np.eye(4)
    m[0, :3], m[1, :3], m[2, :3] = s, u, -f
    m[:3, 3] = -m[:3, :3] @ eye
    return m


def perspective(fov_y_deg, aspect, near, far):
    t = 1.0 / np.tan(np.radians(fov_y_deg) / 2)
    return np.array([[t / aspect, 0, 0, 0], [0, t, 0, 0],
                     [0, 0, (far + near) / (near - far), 2 * far * near / (near - far)], [0, 0, -1, 0]])


def camera(width, height, eye=(0, 0, 2.5)):
    return perspective(45, width / height, 0.1, 100) @ look_at(eye, (0, 0, 0), (0, 1, 0))


def shade_numpy(p, n, eye, lights, ambient, m):
    """Reference lighting equation (float64), p and n (..., 3)."""
    c = np.asarray(m["emission"], float) + np.asarray(m["ambient"], float) * ambient
    c = np.broadcast_to(c, p.shape).copy()
    v = eye - p
    v /= np.linalg.norm(v, axis=-1, keepdims=True)
    for light in lights:
        dl = np.asarray(light["position"], float) - p
        d = np.linalg.norm(dl, axis=-1, keepdims=True)
        l = dl / d
        ndl = np.sum(n * l, axis=-1, keepdims=True)
        h = l + v
        h /= np.linalg.norm(h, axis=-1, keepdims=True)
        spec = np.maximum(np.sum(n * h, axis=-1, keepdims=True), 0) ** m["shininess"]
        ca, la, qa = light["attenuation"]
        fa = 1 / (ca + la * d + qa * d * d)
        c += np.where(ndl > 0, fa * np.asarray(light["radiance"]) *
                      (np.asarray(m["diffuse"]) * ndl + np.asarray(m["specular"]) * spec), 0)
    return np.clip(c, 0, 1)


MATERIAL = dict(ambient=(0.08, 0.06, 0.04), diffuse=(0.56, 0.42, 0.28), specular=(0.5, 0.5, 0.5),
                shininess=32.0, emission=(0, 0, 0))
AMBIENT = (0.1, 0.1, 0.1)


def analytic_check(width=160, height=120):
    eye = np.array([0, 0, 2.5])
    lights = [dict(position=(0.6, 0.5, 0.8), radiance=(1.0, 0.9, 0.8), attenuation=(1.0, 0.2, 0.1)),
              dict(position=(-1.0, -0.5, 1.5), radiance=(0.3, 0.3, 0.6), attenuation=(1.0, 0.0, 0.0))]
    pos = np.array([[-3, -3, 0], [3, -3, 0], [3, 3, 0], [-3, 3, 0]], np.float32)
    nrm = np.tile(np.array([0, 0, 1], np.float32), (4, 1))
    faces = np.array([[0, 1, 2], [0, 2, 3]], np.int32)
    clip = camera(width, height)
    with GLRenderer(width, height) as r:
        img = r.render(pos, nrm, faces, clip, eye, lights, np.array(AMBIENT), MATERIAL)[..., :3] / 255.0
    # pixel centres -> world rays -> hit z = 0 (row 0 = top)
    jj, ii = np.meshgrid(np.arange(width) + 0.5, np.arange(height) + 0.5)
    ndc = np.stack([jj / width * 2 - 1, 1 - ii / height * 2, np.ones_like(jj), np.ones_like(jj)], -1)
    far = ndc @ np.linalg.inv(clip).T
    far = far[..., :3] / far[..., 3:]
    t = eye[2] / (eye[2] - far[..., 2:])
    p = eye + t * (far - eye)
    ref = shade_numpy(p, np.array([0.0, 0, 1]), eye, lights, np.array(AMBIENT), MATERIAL)
    err = np.abs(img - ref).max()
    mse = np.mean((img - ref) ** 2)
    psnr = 10 * np.log10(1 / mse) if mse > 0 else float("inf")
    print(f"analytic plane check {width}x{height}: max |GL - numpy| = {err * 255:.3f}/255 "
          f"(8-bit: at most 0.5/255 from rounding), PSNR = {psnr:.1f} dB")
    return err < 0.5 / 255 + 1e-4


def load_bunny():
    mesh = trimesh.load(BUNNY, process=False, force="mesh")
    v = np.asarray(mesh.vertices, np.float64)
    f = np.asarray(mesh.faces, np.int64)
    lo, hi = v.min(0), v.max(0)
    v = (v - (lo + hi) / 2) / (hi - lo).max()
    fn = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])  # length = 2 * area
    n = np.zeros_like(v)
    for k in range(3):
        np.add.at(n, f[:, k], fn)
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-30)
    return v.astype(np.float32), n.astype(np.float32), f.astype(np.int32)


def main():
    ok, why = gl_available()
    if not ok:
        print("OpenGL/EGL llvmpipe not available:", why)
        return 1
    good = analytic_check()
    positions, normals, faces = load_bunny()
    print(f"bunny: {len(positions)} vertices, {len(faces)} faces")
    for w, h in [(640, 480), (1920, 1080)]:
        scene = dict(positions=positions, normals=normals, faces=faces, clip_from_world=camera(w, h),
                     eye=np.array([0, 0, 2.5]), ambient=np.array(AMBIENT), material=MATERIAL,
                     lights=[dict(position=(2, 2, 2), radiance=(1, 1, 1), attenuation=(1, 0, 0))])
        with GLRenderer(w, h) as r:
            Image.fromarray(r.render(**scene)[..., :3]).save(f"/tmp/gl_bunny_{w}.png")
            times = time_frames(r, frames=10, **scene)
            name = r.renderer_name
        print(f"{w}x{h}: median {statistics.median(times):.2f} ms/frame over 10 frames "
              f"(min {min(times):.2f}, max {max(times):.2f})  -> /tmp/gl_bunny_{w}.png")
    print("GL_RENDERER:", name)
    return 0 if good else 1


if __name__ == "__main__":
    sys.exit(main())
