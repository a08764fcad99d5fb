"""Section 9 of the report: the study's two videos as MP4 (H.264), from PNG frames drawn with matplotlib.

The frames are one period of a waveform; `encode` loops them `loops` times at `fps` frames a second with
the ffmpeg that the imageio-ffmpeg wheel ships (no system ffmpeg; IMAGEIO_FFMPEG_EXE names another).
Every ffmpeg run has a time limit (FFMPEG_TIMEOUT): one that does not finish is stopped (its process
group killed) and the reason is returned, then written on REPORT.md and stderr. If H.264 cannot be
written, an animated GIF of the same frames is the fallback, and the reason is returned too.
"""
from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from . import style
from .document import Report, fmt
from .waveforms import CASE_DASH, UE69, snap_axes

FPS = 30          #: frames a second of the videos
FRAMES = 20       #: frames per period (one period lasts FRAMES / FPS seconds: 2/3 s)
LOOPS = 6         #: periods per video (4 s)
PATTERN = "f%04d.png"
FFMPEG_TIMEOUT = 300.0   #: seconds one ffmpeg run may take (an encode takes a few seconds)
FRAME_DPI = 100          #: the frames' pixels: 7.2 in x 100 = 720 px


def frame_name(k: int) -> str:
    return PATTERN % k


def _ffmpeg() -> str:
    import imageio_ffmpeg
    return imageio_ffmpeg.get_ffmpeg_exe()


def run(cmd, timeout: float) -> tuple[int | None, str]:
    """(exit code, stderr) of cmd, or (None, why) when it did not finish within `timeout` seconds: then its
    whole process group (cmd and anything it started) is killed and reaped, nothing is left running."""
    proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            text=True, start_new_session=True)
    try:
        _, err = proc.communicate(timeout=timeout)
        return proc.returncode, err or ""
    except subprocess.TimeoutExpired:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        return None, f"ffmpeg did not finish within {timeout:g} s and was stopped"
    finally:
        if proc.poll() is None:  # interrupted (Ctrl-C): leave no ffmpeg behind
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()


def encode(frames: Path, out: Path, fps: int = FPS, loops: int = LOOPS,
           timeout: float = FFMPEG_TIMEOUT) -> tuple[Path | None, str | None]:
    """frames/f0000.png, f0001.png, ... -> out (.mp4, H.264, yuv420p); GIF fallback.

    Returns (file written or None, reason the MP4 could not be written or None). An ffmpeg run that takes
    longer than `timeout` seconds is stopped, and no fallback is tried (it would wait as long again)."""
    try:
        exe = _ffmpeg()
    except Exception as exc:  # the wheel missing or without a binary for this platform
        return None, f"no ffmpeg ({type(exc).__name__}: {exc})"
    src = ["-framerate", str(fps), "-stream_loop", str(loops - 1), "-i", str(frames / PATTERN)]
    even = ["-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2"]
    mp4 = out.with_suffix(".mp4")
    code, err = run([exe, "-y", "-loglevel", "error", *src, *even, "-c:v", "libx264", "-pix_fmt", "yuv420p",
                     "-r", str(fps), "-movflags", "+faststart", str(mp4)], timeout)
    if code == 0 and mp4.is_file() and mp4.stat().st_size > 0:
        return mp4, None
    if code is None:
        mp4.unlink(missing_ok=True)
        return None, err
    reason = " ".join(err.split())[:300] or f"ffmpeg exit {code}"
    gif = out.with_suffix(".gif")
    code, err = run([exe, "-y", "-loglevel", "error", *src, "-loop", "0", str(gif)], timeout)
    if code is None:
        gif.unlink(missing_ok=True)
        return None, f"H.264 not written ({reason}); GIF: {err}"
    return (gif if code == 0 and gif.is_file() else None), f"H.264 not written ({reason})"


def probe(path: Path) -> dict:
    """codec, fps, size, frames and seconds of a video, read back by ffmpeg."""
    import imageio_ffmpeg
    gen = imageio_ffmpeg.read_frames(str(path))
    meta = next(gen)
    gen.close()
    frames, secs = imageio_ffmpeg.count_frames_and_secs(str(path))
    return {"codec": meta["codec"], "fps": meta["fps"], "size": meta["size"], "frames": frames, "seconds": secs}


def _video1_frame(case6, phase, k, frames):
    fig = style.figure(7.2, 7.2)
    axes = fig.subplots(len(case6), 1, sharex=True, squeeze=False)[:, 0]
    for i, (ax, (n, u, g, cp, wf)) in enumerate(zip(axes, case6)):
        v = wf.displacement(phase / wf.omega.real)[0]
        ax.plot(wf.u, v, color=style.BRANCH_COLOURS[i], lw=3)
        ax.set_ylim(-1.05, 1.05)
        ax.set_xlim(0, 1)
        ax.set_ylabel(style.label("Re_v"))
        ax.set_title(f"Point {i + 1}: {style.SYM['u_e']} = {fmt(u)}, {style.SYM['gamma']} = {fmt(g)}, "
                     f"{style.SYM['Omega_cr']} = {fmt(cp.omega_cr)}, PSF = {fmt(wf.psf, 2)}", fontsize=10)
    axes[-1].set_xlabel(style.label("u", words=", position along the beam"))
    fig.suptitle(f"Video 1, case 6 (Table 4), shown at one frequency: {style.SYM['Omega_tau']} = "
                 f"{360 * k / frames:.0f}\u00b0", x=0.01, ha="left", fontsize=style.RC["axes.titlesize"])
    return fig


def _video2_frame(ue69, phase, k, frames):
    fig = style.figure(7.2, 5.0)
    ax = fig.add_subplot()
    curves = [(wf.u, wf.displacement(phase / wf.omega.real)[0],
               f"case {n}, {style.SYM['gamma']} = {fmt(g)}, {style.SYM['Omega_cr']} = {fmt(cp.omega_cr)}",
               style.BRANCH_COLOURS[i], CASE_DASH.get(n, "-")) for i, (n, u, g, cp, wf) in enumerate(ue69)]
    snap_axes(ax, curves, f"Video 2, {style.SYM['u_e']} = {fmt(UE69)} (Table 5): {style.SYM['Omega_tau']} = "
                          f"{360 * k / frames:.0f}\u00b0", width=3)
    fig.legend(loc="outside lower center", ncols=2, frameon=False)
    return fig


def videos(wfs, frames: int = FRAMES):
    """The study's two videos as (name, caption, frame drawers over one period): Video1, the three case-6
    points of Table 4 in three panels at the same displayed frequency; Video2, cases 1, 2, 4 of Table 5.
    Each drawer returns the matplotlib Figure of its frame."""
    out = []
    phase = 2 * np.pi * np.arange(frames) / frames                      # Omega tau of each frame
    case6 = [w for w in wfs if w[0] == 6 and w[4] is not None]
    if case6:
        out.append(("video1_case6", "Video 1: the three operating points of case 6 (Table 4), each shown at the same "
                                    "displayed frequency",
                    [lambda k=k: _video1_frame(case6, phase[k], k, frames) for k in range(frames)]))
    ue69 = [w for w in wfs if w[0] != 6 and w[4] is not None]
    if ue69:
        out.append(("video2_ue6p9", f"Video 2: cases 1 (dotted), 2 (dashed) and 4 (solid) at u_e = {fmt(UE69)} "
                                    "(Table 5), each at its own Omega_cr",
                    [lambda k=k: _video2_frame(ue69, phase[k], k, frames) for k in range(frames)]))
    return out


def write_frames(draws, folder: Path) -> None:
    """Every frame drawn and written as folder/f0000.png, f0001.png, ..."""
    for k, draw in enumerate(draws):
        with style.context():
            draw().savefig(folder / frame_name(k), dpi=FRAME_DPI)


def section_videos(rep: Report, wfs, frames: int = FRAMES, timeout: float = FFMPEG_TIMEOUT) -> int:
    """Section 9: draw the frames, encode each video (time limit `timeout` per ffmpeg run) and link it;
    a video that cannot be written is said on REPORT.md and stderr. Returns the number of videos written."""
    rep.heading("9. Videos")
    made_n = 0
    with tempfile.TemporaryDirectory() as tmp:
        for name, caption, draws in videos(wfs, frames):
            folder = Path(tmp) / name
            folder.mkdir()
            write_frames(draws, folder)
            made, why = encode(folder, rep.out / name, timeout=timeout)
            if made is not None and made.suffix == ".mp4":
                made_n += 1
                rep.text(f"*{caption}*: [{name}.mp4]({name}.mp4) (H.264, {FPS} frames a second, one period = "
                         f"{len(draws)} frames, looped {LOOPS} times)\n")
                continue
            print(f"reproduce: {name}: {why}" + (f"; wrote {made.name} instead" if made else ""), file=sys.stderr)
            rep.text(f"*{caption}*: **{name}.mp4 not written**: {why}"
                     + (f"; [{made.name}]({made.name}) written instead." if made else "; no video written.") + "\n")
    return made_n
