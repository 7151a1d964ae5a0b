"""The named bundles the kernels take instead of long lists of arrays.

Each bundle is a NamedTuple (numba passes one to a kernel as a struct: reading a field costs
nothing), built in one place by the pipeline stage that owns it, with keyword arguments, so
that two arrays of the same type cannot be swapped unnoticed. Shapes use the letters of
DESIGN.md: V vertices, F faces, T raster triangles (the faces, then the clipped pieces), V'
raster vertices (the V vertices, then 3 per piece), M materials, L emitters, H x W pixels.

A bundle argument that may be None (``textures``, ``halos``) is numba's way of compiling a
smaller copy of a kernel: numba types a None argument apart and removes every branch under
``if textures is not None``, so a frame without textures runs code without texture
sampling (its kernels are smaller and faster; each such argument at most doubles the
variants compiled).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np


class ObjectTransform(NamedTuple):
    """How one object's vertices go to world and clip space (kernels/vertex.py)."""

    world_from_object: np.ndarray   # (4, 4) float64
    normal_matrix: np.ndarray       # (3, 3) float64: the inverse transpose of its 3x3 part (any scale)
    clip_from_world: np.ndarray     # (4, 4) float64
    eye_forward: np.ndarray         # (2, 3) float64: the eye position and the unit view direction


class VertexBuffers(NamedTuple):
    """Every vertex of the frame, written by the vertex stage (V vertices)."""

    p_world: np.ndarray         # (V, 3) float64
    n_world: np.ndarray         # (V, 3) float64 unit normals
    clip: np.ndarray            # (V, 4) float64 clip coordinates
    view_depth: np.ndarray      # (V,) float64 distance along the view direction (-z_view)


class RasterTriangles(NamedTuple):
    """The clipping stage's triangles: the scene's faces, then the pieces of the faces that
    crossed a clipping plane (each remembers its face and its corners' barycentrics in it)."""

    tris: np.ndarray            # (T, 3) int32 raster-vertex indices
    inv_w: np.ndarray           # (V',) float64 1 / w_clip
    view_depth: np.ndarray      # (V',) float64 -z_view
    n_direct: int               # triangles below this are the scene's faces themselves
    parent: np.ndarray          # (T - n_direct,) int32: the face each clipped piece comes from
    piece_bary: np.ndarray      # (V' - n_vertices, 3) float64: a piece vertex's barycentrics in its face
    n_vertices: int             # raster vertices below this are the scene's vertices


class ScreenVertices(NamedTuple):
    """The raster vertices on screen (raster.snap_vertices)."""

    xy: np.ndarray              # (V', 2) int64 fixed point, 1/SUBPIXEL pixel, y down
    z: np.ndarray               # (V',) float64 z_ndc


class TriangleSetup(NamedTuple):
    """Each triangle's screen set-up in fixed point (written by raster.setup_triangles)."""

    edges: np.ndarray           # (T, 3, 3) int64 rows (a, b, c): edge k is a*X + b*Y + c, > 0 inside
    bias: np.ndarray            # (T, 3) int64: 0 on a top-left edge, else -1 (the fill rule)
    inv_area2: np.ndarray       # (T,) float64: 1 / twice the area (0: not drawn)
    zplane: np.ndarray          # (T, 3) float64: z_ndc = z0*X + z1*Y + z2
    bbox: np.ndarray            # (T, 4) int32: pixel rows i0..i1, columns j0..j1 (empty if i1 < i0)


class Bins(NamedTuple):
    """The triangles each TILE x TILE tile must draw (pipeline/raster.bin_triangles)."""

    start: np.ndarray           # (tiles + 1,) int64: tile k's triangles are items[start[k]:start[k + 1]]
    items: np.ndarray           # (N,) int32 triangle ids, in increasing order within a tile
    tiles_x: int                # tiles per row
    order: np.ndarray           # (tiles,) int64 the tiles in the order the threads take them: each
                                # chunk its share of busy and idle tiles (pipeline/parallel.dealt;
                                # the image does not depend on it)


class Raster(NamedTuple):
    """Everything the tile rasterizers read about the triangles."""

    triangles: RasterTriangles
    setup: TriangleSetup
    bins: Bins


class FragmentBuffers(NamedTuple):
    """What each pixel sees, written by the rasterizer (the arrays of pipeline.raster.Fragments)."""

    face: np.ndarray            # (H, W) int32 (-1: empty)
    bary: np.ndarray            # (H, W, 3) float32 barycentrics in that face
    depth: np.ndarray           # (H, W) float32 view depth (+inf: empty)
    zndc: np.ndarray            # (H, W) float32 the z-buffer value (+inf: empty)


class Surface(NamedTuple):
    """The scene's faces as shading reads them (built by pipeline.shading.prepare)."""

    faces: np.ndarray           # (F, 3) uint32 (unsigned: numba indexes with it without a sign test)
    p_world: np.ndarray         # (V, 3) float64
    n_world: np.ndarray         # (V, 3) float64 unit vertex normals
    face_material: np.ndarray   # (F,) int32
    materials: np.ndarray       # (M, MATERIAL_COLUMNS) float64 (layout.M_*)
    back_of: np.ndarray         # (F,) uint8: 1 where the face shows its back to the camera
    face_light: np.ndarray      # (F, LIT_COLUMNS) flat shading's light per face ((1, 12) if unused)
    vertex_light: np.ndarray    # (V, LIT_COLUMNS) Gouraud's light per vertex ((1, 12) if unused)


class Lighting(NamedTuple):
    """The lights, the models and the viewer: what the lighting equation needs besides the surface."""

    lights: np.ndarray          # (L, LIGHT_COLUMNS) float64 (layout.L_*)
    ambient: np.ndarray         # (3,) float64: the sum of the ambient lights, I_a
    shading: int                # layout.FLAT, GOURAUD or PHONG_SHADING
    reflection: int             # layout.LAMBERT, PHONG or BLINN_PHONG
    two_sided: bool             # back faces lit on their own side
    eye: np.ndarray             # (3,) float64 world position of the camera
    ortho: bool                 # orthographic: V is -forward everywhere
    forward: np.ndarray         # (3,) float64 unit view direction


class TexelPack(NamedTuple):
    """Every texture of a frame as the samplers read it (texture.pack_textures): one row of
    ``levels`` per mipmap level, whose texels (RGBA interleaved, rows from the top) are in
    the array of its storage (layout.LV_STORAGE): float32 values, or codes whose values are
    ``tables[LV_COLOUR_TABLE + code]`` (red, green, blue) and ``tables[LV_ALPHA_TABLE + code]``."""

    floats: np.ndarray          # (N,) float32 values: mipmap levels, float images
    bytes8: np.ndarray          # (N8,) uint8 codes: 8-bit images
    words16: np.ndarray         # (N16,) uint16 codes: 16-bit images
    tables: np.ndarray          # (K,) float32: the value of each code, per decoding
    levels: np.ndarray          # (levels, LEVEL_COLUMNS) int64 (layout.LV_*)
    info: np.ndarray            # (textures, TEXTURE_COLUMNS) int64 (layout.T_*)


class Batch(NamedTuple):
    """Fragments (or points) shaded together, one column each (kernels/shading.py); scratch
    that a kernel allocates once (B columns) and fills before each use."""

    face: np.ndarray            # (B,) int64 the face of each fragment
    material: np.ndarray        # (B,) int64 its material
    back: np.ndarray            # (B,) uint8 1: lit on its back side
    w: np.ndarray               # (3, B) float64 its barycentrics in the face
    p: np.ndarray               # (3, B) float64 its position (world)
    n: np.ndarray               # (3, B) float64 its unit normal
    v: np.ndarray               # (3, B) float64 the unit vector to the eye
    factors: np.ndarray         # (10, B) float64 texture and vertex-colour factors (texture.texture_factors)
    light: np.ndarray           # (6, B) float64 p_d * diffuse light (3), p_s * specular light (3)
    scratch: np.ndarray         # (8, B) float64, within one light's pass
    out: np.ndarray             # (16, B) float64 colour (3), opacity, then the 12 terms (shading.TERMS)
    column: np.ndarray          # (B,) int64 where the fragment goes: its pixel (frame offset), its layer slot
    depth: np.ndarray           # (B,) float32 its view depth
    shadow: np.ndarray          # (9, B) float64 where it looks its shadows up (3), where that falls in
                                # the light's map (6, kernels/shadows.project_batch)
    one_light: np.ndarray       # (6, B) float64 one light's two sums, before its V multiplies them


class Textures(NamedTuple):
    """Texture maps and vertex colours (None for a frame with neither)."""

    maps: np.ndarray            # (M, MAP_COLUMNS) int64 (layout.MAP_*)
    uv: np.ndarray              # (V, 2) float64
    vcolor: np.ndarray          # (V, 3) float64
    forms: np.ndarray           # (F, 9) float64: uv_forms per face (trilinear's mip level); (1, 9) if unused
    pack: TexelPack             # the textures


class Target(NamedTuple):
    """Where the opaque frame is written (kernels/render.py), then composited over
    (kernels/layers.py). An output not wanted is a small stand-in array, never written."""

    color: np.ndarray           # (H, W, 4) float32, clamped; alpha = coverage * opacity
    depth: np.ndarray           # (H, W) float32 view depth (+inf: empty)
    zndc: np.ndarray            # (H, W) float32 the z-buffer value, for the layers (if want_zndc)
    face: np.ndarray            # (H, W) int32 the Fragments' face (-1: empty), if want_fragments
    bary: np.ndarray            # (H, W, 3) float32 their barycentrics, if want_fragments
    components: np.ndarray      # (4, H, W, 3) float32 emission, ambient, diffuse, specular, if want_components
    image: np.ndarray           # (H, W, 3) uint8 the colour's 8-bit image (kernels/encode.py), if want_image
    want_zndc: bool
    want_fragments: bool
    want_components: bool
    want_image: bool
    srgb: bool                  # the image is sRGB-encoded
    srgb_table: tuple           # kernels.encode.Srgb8
    background: np.ndarray      # (3,) float64
    blank: bool                 # the colour was made as zeros, which is the background
                                # (black): pixels with no surface need not be written
    stale: np.ndarray           # (tiles,) bool: tiles of a blank colour that hold an earlier
                                # frame's pixels, cleared first (pipeline/recycle.py)
    settled: bool               # the depth holds +inf and the image zero bytes outside the
                                # stale tiles (recycled buffers): an empty tile there is done


class Layers(NamedTuple):
    """What compositing transparent layers needs besides the raster and the shading bundles."""

    opaque_zndc: np.ndarray     # (H, W) float32: the opaque surface's z-buffer value (+inf: none)
    opaque_depth: np.ndarray    # (H, W) float32: its view depth
    alpha_q: np.ndarray         # (T,) int64: each triangle's opacity, round(-log2(1 - t) * Q_SCALE)
    q_face: np.ndarray          # (F,) int64: each face's
    n_layers: int               # K, the fragments kept per pixel
    perspective_correct: bool
    glow_tile: np.ndarray       # (tiles,) bool: the tiles a light's glow may reach


class Halos(NamedTuple):
    """Halo volumes and light glows (course 4.6). None for a frame with neither that makes no
    lighting components either: the layers kernel is then compiled without their code."""

    halo: np.ndarray            # (M, HALO_COLUMNS) float64 per material (H_DENSITY 0: not a volume)
    any_halo: bool              # whether a material is a halo volume
    glows: np.ndarray           # (L, GLOW_COLUMNS) float64 light glows (layout.G_*)
    world_from_view: np.ndarray  # (4, 4) float64: the pixel rays
    tan_x: float                # tan of the half field of view (or the half width, orthographic)
    tan_y: float


class Shadows(NamedTuple):
    """The shadow maps of the lights that cast shadows (pipeline/shadows.py, docs/shadows.md).
    None for a frame where no light casts shadows: the shading kernels are then compiled
    without any shadow code, and render as before."""

    emitter_frame: np.ndarray   # (L,) int64: each emitter's row in frames (its first cube face); -1: no shadows
    frames: np.ndarray          # (N, FRAME_COLUMNS) float64, one row per map (layout.SF_*)
    depth: np.ndarray           # (texels,) float32: the nearest opaque caster's depth from the light (+inf: none)
    blocks: np.ndarray          # (blocks, BLOCK_COLUMNS) float64: each block's plane and how far its texels are off it
    any_layers: bool            # whether transparent surfaces cast shadows (else the next three are (1,) stand-ins)
    first: np.ndarray           # (texels,) float32: the nearest transparent layer in front of the opaque caster
    last: np.ndarray            # (texels,) float32: the farthest one (-inf: none)
    passed: np.ndarray          # (texels, 6) float32: rgb light that the first layer lets through, then all of them
    curved: np.ndarray          # (F,) uint8: 1 where shadow_point may move a face's points (kernels/shadows.py)
