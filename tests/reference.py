"""Slow, obvious pure-Python twins of every numba kernel, for parity tests.

Each function computes what its kernel computes, pixel by pixel or triangle by triangle,
with no tiles, no incremental stepping and no cleverness.
"""

from __future__ import annotations

import math

import numpy as np

SUBPIXEL, HALF = 256, 128


# --- vertex stage -------------------------------------------------------------------
def transform_vertices(positions, normals, world_from_object, clip_from_world, eye, forward):
    """-> p_world (N, 3), n_world (N, 3) unit, clip (N, 4), view_depth (N,)."""
    homogeneous = np.hstack([positions, np.ones((len(positions), 1))])
    p_world = (homogeneous @ world_from_object.T)[:, :3]
    clip = np.hstack([p_world, np.ones((len(p_world), 1))]) @ clip_from_world.T
    n = normals @ np.linalg.inv(world_from_object[:3, :3])
    n_world = np.array([v / np.linalg.norm(v) if np.linalg.norm(v) > 0 else v for v in n])
    return p_world, n_world, clip, (p_world - eye) @ forward


# --- clipping -----------------------------------------------------------------------
def classify(clip, tris, planes):
    """0 inside every plane, 1 entirely outside one plane, 2 crossing."""
    codes = []
    for tri in tris:
        code = 0
        for plane in planes:
            outside = [not float(np.dot(plane, clip[v])) >= 0 for v in tri]
            if all(outside):
                code = 1
                break
            if any(outside):
                code = 2
        codes.append(code)
    return np.array(codes)


def clip_triangles(verts, planes):
    """Sutherland-Hodgman on Python lists; -> (pieces (M, 3, 8), source (M,))."""
    pieces, source = [], []
    for t, tri in enumerate(verts):
        poly = [np.array(v, dtype=float) for v in tri]
        for plane in planes:
            out = []
            for a, b in zip(poly, poly[1:] + poly[:1]):
                da, db = float(np.dot(plane, a[:4])), float(np.dot(plane, b[:4]))
                if da >= 0:
                    out.append(a)
                if (da >= 0) != (db >= 0):
                    out.append(a + da / (da - db) * (b - a))
            poly = out
        for k in range(1, len(poly) - 1):
            pieces.append([poly[0], poly[k], poly[k + 1]])
            source.append(t)
    return np.array(pieces, dtype=float).reshape(-1, 3, 8), np.array(source, dtype=np.int32)


# --- rasterization ------------------------------------------------------------------
def snap(clip_vertex, width, height):
    x, y, _, w = clip_vertex
    return (math.floor((x / w + 1.0) * 0.5 * width * SUBPIXEL + 0.5),
            math.floor((1.0 - y / w) * 0.5 * height * SUBPIXEL + 0.5))


def edge(a, b, p):
    """The cross product (b - a) x (p - a) in y-down integer coordinates."""
    return (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0])


def covers(xy, p):
    """Does the triangle xy (3 integer points) own the integer point p (top-left rule)?"""
    area = edge(xy[0], xy[1], xy[2])
    if area == 0:
        return False
    sign = 1 if area > 0 else -1
    for k in range(3):
        a, b = xy[(k + 1) % 3], xy[(k + 2) % 3]
        e = sign * edge(a, b, p)
        da, db = sign * (a[1] - b[1]), sign * (b[0] - a[0])      # d e / dx, d e / dy
        top_left = da > 0 or (da == 0 and db > 0)
        if e < 0 or (e == 0 and not top_left):
            return False
    return True


def fragments(clip, tris, skip, width, height, cull_back=False):
    """Every (i, j, t, z) with triangle t covering pixel (i, j), z its float32 z_ndc there."""
    for t, corners in enumerate(tris):
        if skip[t]:
            continue
        xy = [snap(clip[v], width, height) for v in corners]
        area = edge(xy[0], xy[1], xy[2])
        if area == 0 or (cull_back and area > 0):
            continue
        z = [clip[v][2] / clip[v][3] for v in corners]
        for i in range(height):
            for j in range(width):
                p = (j * SUBPIXEL + HALF, i * SUBPIXEL + HALF)
                if covers(xy, p):
                    lam = [edge(xy[(k + 1) % 3], xy[(k + 2) % 3], p) / area for k in range(3)]
                    yield i, j, t, np.float32(sum(lk * zk for lk, zk in zip(lam, z)))


def rasterize(clip, tris, skip, width, height, cull_back=False):
    """-> (tri (H, W) int32, depth (H, W) float32): the nearest triangle of every pixel."""
    tri_buf = np.full((height, width), -1, np.int32)
    depth = np.full((height, width), np.inf, np.float32)
    for i, j, t, zp in fragments(clip, tris, skip, width, height, cull_back):
        if zp < depth[i, j]:
            depth[i, j], tri_buf[i, j] = zp, t
    return tri_buf, depth


def screen_barycentrics(clip, corners, i, j, width, height):
    xy = [snap(clip[v], width, height) for v in corners]
    area = edge(xy[0], xy[1], xy[2])
    p = (j * SUBPIXEL + HALF, i * SUBPIXEL + HALF)
    return [edge(xy[(k + 1) % 3], xy[(k + 2) % 3], p) / area for k in range(3)]


def resolve(tri_buf, clip, tris, view_depth, n_direct, parent, piece_bary, n_vertices,
            perspective_correct=True):
    """-> face (H, W), bary (H, W, 3), depth (H, W): the Fragments of a triangle buffer."""
    height, width = tri_buf.shape
    face = np.full((height, width), -1, np.int32)
    bary = np.zeros((height, width, 3))
    depth = np.full((height, width), np.inf)
    for i in range(height):
        for j in range(width):
            t = tri_buf[i, j]
            if t < 0:
                continue
            corners = tris[t]
            lam = screen_barycentrics(clip, corners, i, j, width, height)
            if perspective_correct:
                q = [lam[k] / clip[corners[k]][3] for k in range(3)]
                lam = [qk / sum(q) for qk in q]
            depth[i, j] = sum(lam[k] * view_depth[corners[k]] for k in range(3))
            if t < n_direct:
                face[i, j], bary[i, j] = t, lam
            else:
                face[i, j] = parent[t - n_direct]
                bary[i, j] = sum(lam[k] * piece_bary[corners[k] - n_vertices] for k in range(3))
    return face, bary, depth


# --- shading: the readable form of the lighting equation is ombrage.lighting, the twin of the kernels ---


# --- texture sampling ---------------------------------------------------------------

def wrap_texel(i, n, wrap):
    if wrap == "clamp":
        return min(max(i, 0), n - 1)
    if wrap == "mirror":
        m = i % (2 * n)
        return m if m < n else 2 * n - 1 - m
    return i % n


def sample_level(level, u, v, bilinear, wrap):
    """level (H, W, 4): RGBA at (u, v), texel centres at (u W - 0.5, v H - 0.5), v up."""
    h, w = level.shape[:2]
    x, y = u * w, (1.0 - v) * h
    if not bilinear:
        return level[wrap_texel(math.floor(y), h, wrap), wrap_texel(math.floor(x), w, wrap)].astype(np.float64)
    x, y = x - 0.5, y - 0.5
    j, i = math.floor(x), math.floor(y)
    fx, fy = x - j, y - i
    out = np.zeros(4)
    for di, wi in ((0, 1 - fy), (1, fy)):
        for dj, wj in ((0, 1 - fx), (1, fx)):
            out += wi * wj * level[wrap_texel(i + di, h, wrap), wrap_texel(j + dj, w, wrap)]
    return out


def sample_texture(levels, u, v, rho, filter, wrap):
    """OpenGL's sampling: lambda = log2 rho clamped to [0, top]; trilinear blends
    floor(lambda) and the next level by the fraction of lambda."""
    if filter != "trilinear" or len(levels) == 1:
        return sample_level(levels[0], u, v, filter != "nearest", wrap)
    lam = math.log2(rho) if rho > 0 else 0.0
    lam = min(max(lam, 0.0), len(levels) - 1.0)
    lo = math.floor(lam)
    f = lam - lo
    out = sample_level(levels[lo], u, v, True, wrap)
    if f > 0:
        out = (1 - f) * out + f * sample_level(levels[lo + 1], u, v, True, wrap)
    return out


# --- transparency -------------------------------------------------------------------

def composite_layers(clip, tris, width, height, alpha, color, max_layers, behind, opaque_z):
    """Every fragment in front of opaque_z (H, W), sorted by (z, triangle), composited front
    to back over behind (H, W, 4): I = t I(P) + (1 - t) I(behind). Triangle t has opacity
    alpha[t] and colour color[t] (3,). Past max_layers, the last layer has the colour of the
    nearest of the farther fragments and the opacity of all of them, 1 - prod(1 - t_i).
    -> (H, W, 4) colour (alpha = 1 - T (1 - behind alpha))."""
    out = np.array(behind, dtype=np.float64)
    frags = [[[] for _ in range(width)] for _ in range(height)]
    for i, j, t, zp in fragments(clip, tris, np.zeros(len(tris), bool), width, height):
        if zp < opaque_z[i, j]:
            frags[i][j].append((zp, t))
    for i in range(height):
        for j in range(width):
            layers = [t for _, t in sorted(frags[i][j])]
            if not layers:
                continue
            kept = [(color[t], alpha[t]) for t in layers[:max_layers - 1]]
            if len(layers) >= max_layers:
                tail = layers[max_layers - 1:]
                kept.append((color[tail[0]], 1.0 - np.prod([1.0 - alpha[t] for t in tail])))
            transmit, rgb = 1.0, np.zeros(3)
            for c, a in kept:
                rgb += transmit * a * np.asarray(c)
                transmit *= 1.0 - a
            out[i, j, :3] = transmit * out[i, j, :3] + rgb
            out[i, j, 3] = 1.0 - transmit * (1.0 - out[i, j, 3])
    return out


# --- 8-bit images -------------------------------------------------------------------

def srgb(x):
    """The sRGB transfer function of float32 values in [0, 1], in float32 (io.images.encode_srgb)."""
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1 / 2.4) - 0.055)


def image_bytes(pixels, encoding):
    """(H, W, C) float pixels -> the bytes of an 8-bit PNG, in float32 numpy (write_image's
    arithmetic before kernels/encode.py): NaN to 0, clamp to [0, 1], sRGB on the colour
    channels (all but the alpha of C = 2 or 4) if encoding is srgb, floor(v * 255 + 0.5)."""
    values = np.clip(np.nan_to_num(np.asarray(pixels, np.float32), nan=0.0), 0.0, 1.0)
    if encoding == "srgb":
        colour = values.shape[2] - (values.shape[2] % 2 == 0)
        values[..., :colour] = srgb(values[..., :colour])
    return np.floor(values * 255 + 0.5).astype(np.uint16).astype(np.uint8)


def straight_rgba(color, background):
    """A frame's colour (H, W, 4) over background, back to straight colour (Frame.rgba), in
    float32: rgb = (c - (1 - a) background) / a where a > 0, else 0; clamped; alpha a."""
    a = color[..., 3:4]
    behind = (1.0 - a) * np.asarray(background, np.float32)
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        rgb = np.where(a > 0, (color[..., :3] - behind) / np.where(a > 0, a, 1), 0).astype(np.float32)
    return np.concatenate([np.clip(rgb, 0.0, 1.0), a], axis=2)
