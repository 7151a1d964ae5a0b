"""The opaque frame, tile by tile: each TILE x TILE tile is rasterized into a z-buffer of
its own (``raster.draw_tile``), then each of its pixels is resolved, shaded, and its
finished values written (colour, depth, and what else the frame asks for: its 8-bit image,
its z-buffer for the layers, its fragments, its lighting components), while the tile is
still in the cache. A frame thus never writes a frame-sized buffer of fragments nor reads
one back (``raster.rasterize_tiles`` rasterizes alone, into Fragments, for tools and tests).

The frame's arrays are written through flat views at unsigned offsets (``frame_offset``):
numba indexes those without a test for negative indices, which made the writes of the
background, most of a frame's pixels, several times slower (docs/performance.md).
"""

from __future__ import annotations

import numpy as np

from .encode import to_byte
from .jit import allocating, helper, inline
from .raster import (
    TILE,
    TILE_BUFFER,
    clear_tile,
    draw_tile,
    frame_offset,
    prefetch_write,
    resolve_fragment,
    tile_bounds,
    tile_offset,
)
from .shading import TERMS, new_batch, shade_batch
from .texture import texture_factors

U1, U2, U3, U4 = np.uint64(1), np.uint64(2), np.uint64(3), np.uint64(4)
BATCH = 4 * TILE        # fragments shaded together: up to four rows of a tile (docs/performance.md)


@inline
def _flat(out):
    """The Target's arrays as flat views (color (H*W*4,), depth, zndc, face (H*W,), bary,
    image (H*W*3,), components (4 * H*W*3,)); a stand-in stays as small as it is."""
    return (out.color.reshape(out.color.size), out.depth.reshape(out.depth.size), out.zndc.reshape(out.zndc.size),
            out.face.reshape(out.face.size), out.bary.reshape(out.bary.size), out.image.reshape(out.image.size),
            out.components.reshape(out.components.size))


@inline
def _put_empty(flat, p, background, plane, wants):
    """Pixel p (frame offset) where no opaque surface is: the background, alpha 0 (unless
    the colour is blank there: it holds them already), depth +inf, no fragment, no
    lighting. wants = (blank, want_zndc, want_fragments, want_components)."""
    color, depth, zndc, face, bary, image, components = flat
    blank, want_zndc, want_fragments, want_components = wants
    if not blank:
        color[U4 * p], color[U4 * p + U1], color[U4 * p + U2], color[U4 * p + U3] = background
    depth[p] = np.inf
    if want_zndc:
        zndc[p] = np.inf
    if want_fragments:
        face[p] = -1
        bary[U3 * p] = bary[U3 * p + U1] = bary[U3 * p + U2] = 0.0
    if want_components:
        for c in range(4):
            base = np.uint64(c) * plane + U3 * p
            components[base] = components[base + U1] = components[base + U2] = 0.0


@inline
def _put_shaded(flat, p, batch, c, depth_value, plane, want_components):
    """Pixel p's colour and depth, from column c of the shaded batch (and its terms if wanted)."""
    color, depth, zndc, face, bary, image, components = flat
    out = batch.out
    color[U4 * p], color[U4 * p + U1], color[U4 * p + U2], color[U4 * p + U3] = out[0, c], out[1, c], out[2, c], \
        out[3, c]
    depth[p] = depth_value
    if want_components:
        for k in range(4):
            base = np.uint64(k) * plane + U3 * p
            for ch in range(3):
                components[base + np.uint64(ch)] = out[TERMS + 3 * k + ch, c]


@helper
def _fill(out, flat, tile, wants, settled):
    """The background in every pixel of the tile (one with no triangle), a row at a time
    (slices the compiler turns into stores of whole vectors); wants as for ``_put_empty``;
    settled: the depth and the image hold it already (recycled buffers, pipeline/recycle.py)."""
    color, depth, zndc, face, bary, image, components = flat
    blank, want_zndc, want_fragments, want_components = wants
    ti0, ti1, tj0, tj1 = tile
    width = out.depth.shape[1]
    b = out.background
    background = (np.float32(b[0]), np.float32(b[1]), np.float32(b[2]), np.float32(0.0))
    plane = np.uint64(out.depth.size * 3)
    for i in range(ti0, ti1 + 1):
        p0, p1 = frame_offset(i, tj0, width), frame_offset(i, tj1, width) + U1
        if not settled:
            depth[p0:p1] = np.inf
        if not blank:
            for p in range(p0, p1):
                color[U4 * p], color[U4 * p + U1], color[U4 * p + U2], color[U4 * p + U3] = background
        if want_zndc:
            zndc[p0:p1] = np.inf
        if want_fragments:
            face[p0:p1] = -1
            bary[U3 * p0:U3 * p1] = 0.0
        if want_components:
            for c in range(4):
                base = np.uint64(c) * plane
                components[base + U3 * p0:base + U3 * p1] = 0.0
        if out.blank and out.want_image and not settled:        # black: the bytes of every encoding are 0
            image[U3 * p0:U3 * p1] = 0
    if not out.blank:
        _tile_image(out, flat, tile)


@inline
def _tile_image(out, flat, tile):
    """The tile's 8-bit image from its float32 colour (as kernels/encode.py converts it); a
    pass of its own after the colour's (in the same loop, the compiler optimised both worse)."""
    if out.want_image:
        ti0, ti1, tj0, tj1 = tile
        color, image, srgb, table = flat[0], flat[5], out.srgb, out.srgb_table
        width = out.depth.shape[1]
        for i in range(ti0, ti1 + 1):
            for j in range(tj0, tj1 + 1):
                p = frame_offset(i, j, width)
                for ch in range(3):
                    image[U3 * p + np.uint64(ch)] = to_byte(color[U4 * p + np.uint64(ch)], srgb, table)


@helper
def _collect_row(i, tile, raster, perspective_correct, surface, lighting, textures, out, flat, scratch, wants, count):
    """Row i of a drawn tile: the background where no triangle is (wants as for
    ``_put_empty``); each covered pixel's fragment resolved into the next column of the
    batch from column ``count`` on, with its texture factors and its pixel's frame offset
    (and its z-buffer value and fragment written, if wanted). scratch = (zbuf, tbuf,
    batch), the tile's. Returns how many columns the batch now holds."""
    zbuf, tbuf, batch = scratch
    ti0, ti1, tj0, tj1 = tile
    height, width = out.depth.shape
    b = out.background
    background = (np.float32(b[0]), np.float32(b[1]), np.float32(b[2]), np.float32(0.0))
    plane = np.uint64(out.depth.size * 3)
    two_sided, back_of, face_material = lighting.two_sided, surface.back_of, surface.face_material
    zndc, face, bary = flat[2], flat[3], flat[4]
    for j in range(tj0, tj1 + 1):
        q, p = tile_offset(i, j, ti0, tj0), frame_offset(i, j, width)
        t = tbuf[q]
        if t < 0:
            _put_empty(flat, p, background, plane, wants)
            continue
        f, l0, l1, l2, d = resolve_fragment(i, j, t, raster, perspective_correct)
        # the barycentrics rounded to float32, as a frame's Fragments hold them
        w0, w1, w2 = np.float64(np.float32(l0)), np.float64(np.float32(l1)), np.float64(np.float32(l2))
        if out.want_fragments:
            face[p] = f
            bary[U3 * p], bary[U3 * p + U1], bary[U3 * p + U2] = w0, w1, w2
        if out.want_zndc:
            zndc[p] = zbuf[q]
        batch.face[count], batch.material[count] = f, face_material[f]
        batch.back[count] = back_of[f] if two_sided else 0
        batch.w[0, count], batch.w[1, count], batch.w[2, count] = w0, w1, w2
        batch.column[count], batch.depth[count] = p, d
        if textures is not None:           # numba compiles the kernel without this when None
            k = texture_factors(f, w0, w1, w2, i, j, width, height, surface, textures)
            for r in range(10):
                batch.factors[r, count] = k[r]
        count += 1
    return count


@helper
def _shade_rows(i, tile, raster, perspective_correct, surface, lighting, textures, shadows, target, scratch, wants,
                count):
    """Row i of a drawn tile collected into the batch after its ``count`` fragments
    (``_collect_row``); then, if another row might not fit or this is the tile's last, the
    batch shaded together (kernels/shading.py) and each fragment's colour and depth written.
    target = (out, flat). Returns how many fragments the batch holds. One call a row: LLVM
    inlines a small helper into each caller, and render_tile took seconds more to compile
    with the shading inlined into it (docs/performance.md)."""
    out, flat = target
    batch = scratch[2]
    count = _collect_row(i, tile, raster, perspective_correct, surface, lighting, textures, out, flat, scratch,
                         wants, count)
    if count <= batch.face.shape[0] - (tile[3] - tile[2] + 1) and i < tile[1]:
        return count                                # room for another row
    shade_batch(batch, count, surface, lighting, shadows, out.want_components)
    plane = np.uint64(out.depth.size * 3)
    for c in range(count):
        _put_shaded(flat, np.uint64(batch.column[c]), batch, c, batch.depth[c], plane, out.want_components)
    return np.int64(0)


@inline
def _prefetch_row(flat, i, j0, j1, width):
    """Asks for the lines of row i, columns j0..j1, of the colour and the depth, to be written
    soon: a store to a line not in the cache waits for it to be read first."""
    color, depth = flat[0], flat[1]
    p0, p1 = frame_offset(i, j0, width), frame_offset(i, j1, width)
    for q in range(U4 * p0, U4 * p1 + U4, 16):
        prefetch_write(color, np.intp(q))
    for q in range(p0, p1 + U1, 16):
        prefetch_write(depth, np.intp(q))


@helper
def render_tile(k, raster, perspective_correct, surface, lighting, textures, shadows, out, zbuf, tbuf, batch):
    """Tile k of the opaque frame: rasterized, then every pixel resolved, shaded, written."""
    height, width = out.depth.shape
    tile = tile_bounds(k, raster.bins.tiles_x, height, width)
    ti0, ti1, tj0, tj1 = tile
    flat = _flat(out)
    # recycled buffers hold the last frame's pixels in their stale tiles: write the background there
    wants = (out.blank and not out.stale[k], out.want_zndc, out.want_fragments, out.want_components)
    if raster.bins.start[k] == raster.bins.start[k + 1]:          # no triangle: the background only
        _fill(out, flat, tile, wants, out.settled and not out.stale[k])
        return
    _prefetch_row(flat, ti0, tj0, tj1, width)                  # arriving while the tile is drawn
    clear_tile(zbuf, tbuf)
    draw_tile(raster, k, ti0, ti1, tj0, tj1, zbuf, tbuf)
    # the fragments of several rows shaded together: a batch of a row's few fragments
    # spent more on each loop's set-up than on the fragments (docs/performance.md); count
    # an int64 from the start (a literal 0 made numba compile _shade_rows twice)
    count = np.int64(0)
    for i in range(ti0, ti1 + 1):
        if i < ti1:
            _prefetch_row(flat, i + 1, tj0, tj1, width)
        count = _shade_rows(i, tile, raster, perspective_correct, surface, lighting, textures, shadows, (out, flat),
                            (zbuf, tbuf, batch), wants, count)
    _tile_image(out, flat, tile)


@allocating
def render_tiles(tile0, tile1, raster, perspective_correct, surface, lighting, textures, shadows, out):
    """Tiles order[tile0:tile1] of the opaque frame into ``out`` (Target); no pixel is
    shared between tiles, so threads may render any of them side by side."""
    zbuf = np.empty(TILE_BUFFER, dtype=np.float32)
    tbuf = np.empty(TILE_BUFFER, dtype=np.int32)
    batch = new_batch(BATCH)                        # fragments shaded together
    for n in range(tile0, tile1):
        render_tile(raster.bins.order[n], raster, perspective_correct, surface, lighting, textures, shadows, out, zbuf,
                    tbuf, batch)
