"""MP4 (H.264) videos from PNG frames, with the ffmpeg that the imageio-ffmpeg wheel ships (no system ffmpeg).

The frames are one period of a waveform; `encode` loops them `loops` times at `fps` frames a second.
If H.264 cannot be written, an animated GIF of the same frames is the fallback, and the reason is returned.
"""
from __future__ import annotations

import subprocess
from pathlib import Path

FPS = 30          #: frames a second of the videos
FRAMES = 20       #: frames per period (one period lasts FRAMES / FPS seconds: 2/3 s)
LOOPS = 6         #: periods per video (4 s)
PATTERN = "f%04d.png"


def frame_name(k: int) -> str:
    return PATTERN % k


def _ffmpeg() -> str:
    import imageio_ffmpeg
    return imageio_ffmpeg.get_ffmpeg_exe()


def encode(frames: Path, out: Path, fps: int = FPS, loops: int = LOOPS) -> tuple[Path | None, str | None]:
    """frames/f0000.png, f0001.png, ... -> out (.mp4, H.264, yuv420p); GIF fallback.

    Returns (file written or None, reason the MP4 could not be written or None)."""
    try:
        exe = _ffmpeg()
    except Exception as exc:  # the wheel missing or without a binary for this platform
        return None, f"no ffmpeg ({type(exc).__name__}: {exc})"
    src = ["-framerate", str(fps), "-stream_loop", str(loops - 1), "-i", str(frames / PATTERN)]
    even = ["-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2"]
    mp4 = out.with_suffix(".mp4")
    run = subprocess.run([exe, "-y", "-loglevel", "error", *src, *even, "-c:v", "libx264", "-pix_fmt", "yuv420p",
                          "-r", str(fps), "-movflags", "+faststart", str(mp4)], capture_output=True, text=True)
    if run.returncode == 0 and mp4.is_file() and mp4.stat().st_size > 0:
        return mp4, None
    reason = " ".join(run.stderr.split())[:300] or f"ffmpeg exit {run.returncode}"
    gif = out.with_suffix(".gif")
    run = subprocess.run([exe, "-y", "-loglevel", "error", *src, "-loop", "0", str(gif)], capture_output=True)
    return (gif if run.returncode == 0 and gif.is_file() else None), f"H.264 not written ({reason})"


def probe(path: Path) -> dict:
    """codec, fps, size, frames and seconds of a video, read back by ffmpeg."""
    import imageio_ffmpeg
    gen = imageio_ffmpeg.read_frames(str(path))
    meta = next(gen)
    gen.close()
    frames, secs = imageio_ffmpeg.count_frames_and_secs(str(path))
    return {"codec": meta["codec"], "fps": meta["fps"], "size": meta["size"], "frames": frames, "seconds": secs}
