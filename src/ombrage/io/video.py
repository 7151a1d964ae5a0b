"""Frames (PNG files) -> an animated GIF (Pillow) or an .mp4 (H.264 through imageio-ffmpeg,
which ships its own ffmpeg: pip install "ombrage[video]"). Written atomically: a failure
or Ctrl-C leaves an existing file as it was.

GIF: 256 colours a frame (Pillow's adaptive palette, no dithering: dithering would crawl
from frame to frame), frame time in hundredths of a second (30 fps plays at 33.3).
MP4: yuv420p (what players expect), constant quality (CRF 18: visually lossless for
renders), odd sizes padded by one black row or column (H.264 wants even sizes).
"""

from __future__ import annotations

from pathlib import Path

from ..errors import ImageError
from .images import atomic_write

__all__ = ["write_video", "VIDEO_SUFFIXES", "VIDEO_MISSING"]

VIDEO_SUFFIXES = (".mp4", ".gif")
VIDEO_MISSING = "writing .mp4 needs imageio-ffmpeg: pip install \"ombrage[video]\" (or write a .gif or a folder)"
CRF = 18


def write_video(path, frames, fps: float) -> None:
    """Writes ``frames`` (in order, all of one size: PNG files, or (H, W, 3) uint8 arrays)
    to ``path`` (.gif, .mp4)."""
    path = Path(path)
    frames = list(frames)
    if not frames:
        raise ImageError("no frames to write", str(path))
    suffix = path.suffix.lower()
    if suffix == ".gif":
        atomic_write(path, lambda tmp: _gif(tmp, frames, fps))
    elif suffix == ".mp4":
        try:
            import imageio_ffmpeg
        except ImportError:
            raise ImageError(VIDEO_MISSING, str(path)) from None
        atomic_write(path, lambda tmp: _mp4(imageio_ffmpeg, tmp, frames, fps))
    else:
        raise ImageError(f"unknown video format {suffix or '(none)'!r}; use .mp4 or .gif", str(path))


def _rgb(frame):
    import numpy as np
    from PIL import Image

    if isinstance(frame, np.ndarray):
        return Image.fromarray(np.ascontiguousarray(frame[..., :3], dtype=np.uint8))
    with Image.open(frame) as image:
        return image.convert("RGB")


def _gif(tmp, frames: list, fps: float) -> None:
    first = _rgb(frames[0])
    rest = (_rgb(f) for f in frames[1:])            # one frame in memory at a time (Pillow iterates)
    first.save(tmp, format="GIF", save_all=True, append_images=rest, duration=max(20, round(1000 / fps)),
               loop=0, optimize=False)


def _mp4(imageio_ffmpeg, tmp, frames: list, fps: float) -> None:
    first = _rgb(frames[0])
    writer = imageio_ffmpeg.write_frames(str(tmp), first.size, fps=fps, codec="libx264", quality=None,
                                         macro_block_size=1, ffmpeg_log_level="error",
                                         output_params=["-crf", str(CRF), "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2",
                                                        "-movflags", "+faststart", "-f", "mp4"])
    writer.send(None)                               # start ffmpeg
    try:
        for frame in frames:
            image = _rgb(frame)
            if image.size != first.size:
                raise ImageError(f"is {image.size[0]}x{image.size[1]}, the first frame "
                                 f"{first.size[0]}x{first.size[1]}: a video's frames have one size",
                                 str(frame) if not hasattr(frame, "shape") else str(tmp))
            writer.send(image.tobytes())
    finally:
        writer.close()
