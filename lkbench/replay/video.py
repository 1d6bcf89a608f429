"""Writing RGB frames to a video file, atomically: GIF (Pillow) or MP4 (imageio-ffmpeg).

The format follows the file suffix. The file is written under a temporary name in the
same folder and moved into place only when complete, so a failed or interrupted render
leaves no partial video. GIF stores frame delays in 1/100 s: 30 fps plays at 33 fps
(25 or 50 fps are exact). MP4 (H.264, yuv420p) needs the optional ``imageio-ffmpeg``
package (``pip install 'lkbench[video]'``), which ships its own ffmpeg, and an even
width and height.
"""

from __future__ import annotations

from collections.abc import Callable, Generator, Iterable
from pathlib import Path

import numpy as np
from PIL import Image

from lkbench.errors import LkbenchError
from lkbench.outputs import atomic_file

Writer = Callable[[Path, Iterable[np.ndarray], float], None]
"""Writes frames (H, W, 3) uint8 RGB at fps [1/s] to a path."""
GIF_COLOURS = 255


def _write_gif(path: Path, frames: Iterable[np.ndarray], fps: float) -> None:
    """One palette for all frames (from the first, no dithering): steady colours and
    small frame-to-frame differences."""
    iterator = iter(frames)
    first = Image.fromarray(next(iterator)).quantize(GIF_COLOURS, dither=Image.Dither.NONE)
    rest = (Image.fromarray(f).quantize(palette=first, dither=Image.Dither.NONE)
            for f in iterator)
    first.save(path, format="GIF", save_all=True, append_images=rest,
               duration=round(1000.0 / fps), loop=0)


def _write_mp4(path: Path, frames: Iterable[np.ndarray], fps: float) -> None:
    import imageio_ffmpeg

    writer: Generator[None, np.ndarray | None, None] | None = None
    try:
        for frame in frames:
            if writer is None:
                height, width = frame.shape[:2]
                writer = imageio_ffmpeg.write_frames(
                    str(path), (width, height), fps=fps, codec="libx264",
                    macro_block_size=2, ffmpeg_log_level="error")
                writer.send(None)
            writer.send(np.ascontiguousarray(frame))
    finally:
        if writer is not None:
            writer.close()


def video_writer(path: Path, width: int, height: int) -> Writer:
    """The writer for ``path``'s format; a one-line error for what cannot be written."""
    suffix = path.suffix.lower()
    if suffix == ".gif":
        return _write_gif
    if suffix != ".mp4":
        raise LkbenchError(f"{path}: unknown video format {path.suffix!r} (known: .gif, .mp4)")
    try:
        import imageio_ffmpeg  # noqa: F401
    except ImportError:
        raise LkbenchError(f"{path}: MP4 needs the optional package imageio-ffmpeg "
                           "(pip install 'lkbench[video]'); or write a .gif") from None
    if width % 2 or height % 2:
        raise LkbenchError(f"{path}: MP4 needs an even width and height, got {width}x{height}")
    return _write_mp4


def write_video(path: Path, writer: Writer, frames: Iterable[np.ndarray], fps: float) -> None:
    """Write ``frames`` with ``writer`` to a temporary file, then move it to ``path``."""
    with atomic_file(path) as staging:
        writer(staging, frames, fps)
