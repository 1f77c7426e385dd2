"""A recording's frames as a GIF (Pillow) or an MP4 (ffmpeg), the same bytes every time,
written atomically.

The GIF uses one fixed palette (the 216 web-safe colours and 40 greys, no dithering), so frames
share a global colour table and Pillow stores only the part of each frame that changed; the
MP4 is H.264 with ffmpeg's bit-exact flags and no metadata.
"""

from __future__ import annotations

import io
import shutil
import subprocess
import tempfile
from pathlib import Path
from typing import Callable, Iterable, Iterator

import numpy as np

from bvq import atomic
from bvq.errors import BvqError
from bvq.viz.render import pick, render
from bvq.viz.scene import Recording

FPS = 25  #: GIF delays are whole centiseconds: 25 fps is exactly 4 cs per frame
HOLD_S = 1.5  #: the last frame stays this long, so the end of the episode can be seen
FORMATS = (".gif", ".mp4")


def check_format(opt: str, path: str) -> None:
    """Refuse, before any work, a suffix we cannot write, or an MP4 without ffmpeg."""
    suffix = Path(path).suffix.lower()
    if suffix not in FORMATS:
        raise BvqError(f"{opt} {path}: writes GIF or MP4; name it *.gif or *.mp4")
    if suffix == ".mp4" and shutil.which("ffmpeg") is None:
        raise BvqError(f"{opt} {path}: an MP4 needs ffmpeg on the PATH (not found); install it or write a .gif")


def _palette():
    from PIL import Image  # deferred: Pillow loads only when a GIF is written

    steps = [0, 51, 102, 153, 204, 255]
    colours = [(r, g, b) for r in steps for g in steps for b in steps]
    colours += [(v, v, v) for v in np.linspace(8, 247, 40).round().astype(int).tolist()]
    pal = Image.new("P", (1, 1))
    pal.putpalette([c for rgb in colours for c in rgb])
    return pal


def gif_bytes(frames: Iterable[np.ndarray], n: int) -> bytes:
    """An endlessly looping GIF of ``n`` frames at :data:`FPS`, the last held :data:`HOLD_S`."""
    from PIL import Image  # deferred: Pillow loads only when a GIF is written

    pal = _palette()
    images: Iterator = (Image.fromarray(f).quantize(palette=pal, dither=Image.Dither.NONE) for f in frames)
    first = next(images)
    delay = 1000 // FPS
    buf = io.BytesIO()
    first.save(buf, format="GIF", save_all=True, append_images=images, loop=0, optimize=False,
               duration=[delay] * (n - 1) + [int(HOLD_S * 1000)])
    return buf.getvalue()


def _ffmpeg(w: int, h: int, out: Path) -> list[str]:
    return ["ffmpeg", "-v", "error", "-f", "rawvideo", "-pix_fmt", "rgb24", "-s", f"{w}x{h}", "-r", str(FPS),
            "-i", "-", "-c:v", "libx264", "-pix_fmt", "yuv420p", "-threads", "1", "-fflags", "+bitexact",
            "-flags:v", "+bitexact", "-map_metadata", "-1", str(out)]


def mp4_bytes(frames: Iterable[np.ndarray]) -> bytes:
    """H.264 at :data:`FPS` (the last frame repeated for :data:`HOLD_S`), via ffmpeg."""
    it = iter(frames)
    last = next(it)
    h, w = last.shape[:2]
    with tempfile.TemporaryDirectory(prefix="bvq-render-") as tmp:
        out = Path(tmp) / "episode.mp4"
        proc = subprocess.Popen(_ffmpeg(w, h, out), stdin=subprocess.PIPE, stderr=subprocess.PIPE)
        try:
            proc.stdin.write(last.tobytes())
            for last in it:
                proc.stdin.write(last.tobytes())
            proc.stdin.write(last.tobytes() * int(HOLD_S * FPS))
        except BrokenPipeError:
            pass  # ffmpeg stopped early: its own message is read below
        finally:
            _, err = proc.communicate()
        if proc.returncode != 0:
            msg = err.decode(errors="replace").strip().splitlines()
            raise BvqError(f"ffmpeg failed: {msg[-1] if msg else f'exit status {proc.returncode}'}")
        return out.read_bytes()


def save(path: str, rec: Recording, every: int, on_frame: Callable[[], None] | None = None,
         draw: Callable = render) -> tuple[int, int]:
    """Draw every ``every``-th tick of ``rec`` with ``draw`` (an arena's recording: its own
    renderer) and write ``path`` (its format checked by :func:`check_format`) atomically;
    ``on_frame`` is called after each drawn frame. Returns (frames, bytes)."""
    n = len(pick(len(rec.frames), every))

    def frames() -> Iterator[np.ndarray]:
        for f in draw(rec, every):
            yield f
            if on_frame is not None:
                on_frame()

    data = mp4_bytes(frames()) if Path(path).suffix.lower() == ".mp4" else gif_bytes(frames(), n)
    atomic.write_bytes(path, data)
    return n, len(data)
