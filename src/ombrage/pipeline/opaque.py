"""The opaque surfaces of a frame, rasterized and shaded in one pass, tile by tile
(kernels/render.py): what the rasterization and shading stages do, without a frame-sized
buffer of fragments between them.

``render`` returns the frame's Target: colour and depth, and what else was asked for:
the 8-bit image, the z-buffer (which the blending stage reads), the Fragments (for the
normal AOV), the lighting components.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..kernels.bundles import Raster, Target
from ..kernels.render import render_tiles
from .clipping import RasterInput
from .parallel import parallel_for
from .raster import _buffer, prepare, tile_grid
from .recycle import Recycled, lend, take
from .shading import Shading

__all__ = ["Wants", "drawn", "render", "setup"]


@dataclass(frozen=True)
class Wants:
    """What a frame needs besides its colour and depth."""

    image: bool = False             # its 8-bit image, in the frame's encoding
    zndc: bool = False              # its z-buffer (transparent layers or light glows follow)
    fragments: bool = False         # its Fragments (the normal AOV)
    components: bool = False        # its lighting components (AOVs)


def setup(ri: RasterInput, settings) -> Raster:
    """The set-up and tile bins of a frame's opaque triangles (those not flagged
    ``ri.layered``) at settings.width x settings.height: the calling thread's kept arrays,
    valid until its next frame."""
    select = ~ri.layered if ri.layered is not None and ri.layered.any() else None
    return prepare(ri, settings.width, settings.height, settings.cull_backfaces, select, kept="opaque")


def drawn(raster: Raster, ri: RasterInput) -> np.ndarray:
    """(F,) bool: the scene faces with a triangle, or a clipped piece, that the set-up kept
    (in front, facing the camera if culling, not degenerate, with a pixel centre in its
    box): the only faces whose pixels the frame can show."""
    box = raster.setup.bbox
    kept = (box[:, 1] >= box[:, 0]) & (box[:, 3] >= box[:, 2])
    faces = kept[:ri.n_faces].copy()
    faces[ri.parent[kept[ri.n_faces:]]] = True
    return faces


def render(raster: Raster, look: Shading, settings, wants: Wants) -> Target:
    """The opaque surfaces of a frame from their set-up (``setup``)."""
    width, height = settings.width, settings.height
    recycled = _recycled(width, height, settings, wants)
    target = _target(width, height, settings, wants, recycled)
    parallel_for(render_tiles, len(raster.bins.start) - 1, raster, bool(settings.perspective_correct),
                 look.surface, look.lighting, look.textures, look.shadows, target)
    if recycled is not None:                    # the tiles drawn are those with a triangle
        color, depth, image = lend(recycled, np.diff(raster.bins.start) > 0)
        target = target._replace(color=color, depth=depth, image=image)
    return target


def _recycled(width: int, height: int, settings, wants: Wants) -> Recycled | None:
    """Recycled colour, depth and 8-bit image buffers (pipeline/recycle.py) for a frame
    whose arrays nothing writes after this stage and its user only reads (one with its
    8-bit image: no layers), on a black background; None otherwise."""
    if not wants.image or _background_bits(settings):
        return None
    return take((height, width), int(np.prod(tile_grid(width, height))))


def _background_bits(settings) -> bool:
    """Whether the background has any bit set (black is +0.0 exactly, as zeroed memory)."""
    return bool(np.asarray(settings.background, np.float32).view(np.uint32).any())


def _target(width: int, height: int, settings, wants: Wants, recycled: Recycled | None = None) -> Target:
    """The frame's output arrays: fresh ones for what the Frame keeps (or the recycled
    colour, depth and image), the thread's kept ones for the z-buffer and the fragments
    (used within the frame only); stand-ins elsewhere."""
    from ..io.images import srgb8_table

    def wanted(on, shape, dtype, kept=None):
        if not on:
            return np.empty((1,) * len(shape), dtype)       # a stand-in of the right type
        return _buffer(kept, shape, dtype, limit=None) if kept else np.empty(shape, dtype)

    # a black background is what fresh zeroed memory already holds: the kernel then writes
    # only the colour of the pixels a surface covers (the 8-bit image, a sixth of its size,
    # is written everywhere: zeroing it is a serial memset)
    blank = not _background_bits(settings)
    fresh = np.zeros if blank else np.empty
    if recycled is not None:
        color, depth, image = recycled.color, recycled.depth, recycled.image
        stale, settled = recycled.stale, recycled.settled
    else:
        color, depth = fresh((height, width, 4), np.float32), np.empty((height, width), np.float32)
        image = wanted(wants.image, (height, width, 3), np.uint8)
        stale, settled = np.zeros(int(np.prod(tile_grid(width, height))), bool), False
    return Target(color=color, depth=depth,
                  zndc=wanted(wants.zndc, (height, width), np.float32, "frame.zndc"),
                  face=wanted(wants.fragments, (height, width), np.int32, "frame.face"),
                  bary=wanted(wants.fragments, (height, width, 3), np.float32, "frame.bary"),
                  components=wanted(wants.components, (4, height, width, 3), np.float32),
                  image=image,
                  want_zndc=wants.zndc, want_fragments=wants.fragments, want_components=wants.components,
                  want_image=wants.image, srgb=settings.encoding == "srgb", srgb_table=srgb8_table(),
                  background=np.asarray(settings.background, np.float64), blank=blank, stale=stale,
                  settled=settled)
