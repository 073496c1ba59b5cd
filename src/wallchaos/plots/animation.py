"""Animations of the robot driving (GIF with Pillow alone, MP4 when ffmpeg is installed).

Each frame is :func:`wallchaos.plots.plot_robot_frame` on a fresh Agg canvas: the wall,
the recent path, the robot, its field-of-view sector and the point it senses. The file
is written atomically, like every other output.
"""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import numpy as np

from wallchaos import plots
from wallchaos.io import atomic_path
from wallchaos.model.params import ParameterError, check_positive, check_steps

__all__ = ["write_animation", "render_frames", "encode_frames", "ANIMATION_SUFFIXES", "MAX_FRAMES", "frame_indices"]

ANIMATION_SUFFIXES = (".gif", ".mp4")

#: More frames than this is refused (a GIF of thousands of frames is a mistake).
MAX_FRAMES = 3000


def frame_indices(n_states: int, stride: int) -> np.ndarray:
    """The states drawn: every ``stride``-th one, and the last."""
    idx = np.arange(0, n_states, stride)
    if idx[-1] != n_states - 1:
        idx = np.append(idx, n_states - 1)
    return idx


def check_animation_path(path) -> Path:
    """Refuse, before any work, a file that cannot be an animation here."""
    p = Path(path)
    if p.suffix.lower() not in ANIMATION_SUFFIXES:
        raise ParameterError(f"animation file {str(p)!r} must end in one of {', '.join(ANIMATION_SUFFIXES)}")
    if p.suffix.lower() == ".mp4" and shutil.which("ffmpeg") is None:
        raise ParameterError(f"animation file {str(p)!r}: writing MP4 needs ffmpeg on PATH; write a .gif instead")
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        raise ParameterError(f"output folder {str(parent)!r} does not exist")
    return p


def write_animation(data, path, *, fps: float = 20.0, stride: int = 5, trail: int = 400, dpi: int = 80,
                    width: float = 7.0, height: float = 4.0) -> Path:
    """Render the run in ``data`` (from :func:`wallchaos.measures.trajectory`) to a GIF or MP4.

    Parameters
    ----------
    data : xarray.Dataset
    path : path
        ``.gif`` (Pillow) or ``.mp4`` (needs ffmpeg).
    fps : float, default 20
        Frames per second, > 0.
    stride : int, default 5
        Draw every stride-th RK4 state.
    trail : int, default 400
        States of path drawn behind the robot.
    dpi : int, default 80
    width, height : float, default 7, 4
        Frame size in inches.
    """
    return render_frames(lambda ax, i: plots.plot_robot_frame(data, i, ax=ax, trail=trail), data.sizes["t"],
                         path, fps=fps, stride=stride, dpi=dpi, width=width, height=height)


def render_frames(draw, n_states: int, path, *, fps: float, stride: int, dpi: int, width: float,
                  height: float) -> Path:
    """Draw ``draw(ax, i)`` for every ``stride``-th of ``n_states`` states on an Agg canvas and encode them."""
    from matplotlib.figure import Figure
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    p = check_animation_path(path)
    fps = check_positive("fps", fps)
    stride = check_steps("stride", stride)
    dpi = check_steps("dpi", dpi)
    idx = frame_indices(n_states, stride)
    if idx.size > MAX_FRAMES:
        raise ParameterError(f"the animation would have {idx.size} frames, more than {MAX_FRAMES}: raise --stride "
                             f"(to at least {int(np.ceil(n_states / MAX_FRAMES))}) or shorten the run")
    fig = Figure(figsize=(width, height), dpi=dpi, layout="constrained")
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_subplot()

    def frame(i):
        ax.clear()
        draw(ax, int(i))
        canvas.draw()
        return np.asarray(canvas.buffer_rgba())[..., :3].copy()

    return encode_frames(frame, idx, p, fps)


def encode_frames(frame, idx, path, fps: float) -> Path:
    """Write ``frame(i)`` (an RGB array) for each i of ``idx`` to a GIF (Pillow) or MP4 (ffmpeg), atomically."""
    p = Path(path)
    if p.suffix.lower() == ".gif":
        from PIL import Image

        images = [Image.fromarray(frame(i)).quantize(colors=128, method=Image.Quantize.MEDIANCUT) for i in idx]
        with atomic_path(p) as tmp:
            images[0].save(tmp, format="GIF", save_all=True, append_images=images[1:],
                           duration=max(1, int(round(1000 / fps))), loop=0, optimize=False)
        return p
    first = frame(idx[0])
    h, w = first.shape[:2]
    with atomic_path(p) as tmp:
        cmd = ["ffmpeg", "-loglevel", "error", "-y", "-f", "rawvideo", "-pix_fmt", "rgb24", "-s", f"{w}x{h}",
               "-r", f"{fps:g}", "-i", "-", "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-pix_fmt", "yuv420p",
               "-f", "mp4", str(tmp)]
        proc = subprocess.Popen(cmd, stdin=subprocess.PIPE)
        try:
            proc.stdin.write(first.tobytes())
            for i in idx[1:]:
                proc.stdin.write(frame(i).tobytes())
        finally:
            proc.stdin.close()
            code = proc.wait()
        if code != 0:
            raise ParameterError(f"ffmpeg failed (exit {code}) writing {str(p)!r}")
    return p
