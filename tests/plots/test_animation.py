"""Animations: which states become frames, what is refused before any work, and the GIF written."""

import numpy as np
import pytest
from PIL import Image

from wallchaos import measures as analysis
from wallchaos.model.params import ParameterError
from wallchaos.plots import animation as A


@pytest.mark.parametrize("n, stride, want", [
    (10, 3, [0, 3, 6, 9]),          # the last state is a multiple of the stride: not repeated
    (11, 3, [0, 3, 6, 9, 10]),      # otherwise it is appended
    (1, 5, [0]),
    (5, 1, [0, 1, 2, 3, 4]),
])
def test_frames_are_every_stride_th_state_and_the_last(n, stride, want):
    assert A.frame_indices(n, stride).tolist() == want


def test_bad_paths_are_refused_before_any_work(tmp_path, monkeypatch):
    with pytest.raises(ParameterError, match="must end in one of .gif, .mp4"):
        A.check_animation_path(tmp_path / "a.avi")
    with pytest.raises(ParameterError, match="does not exist"):
        A.check_animation_path(tmp_path / "nowhere" / "a.gif")
    monkeypatch.setattr(A.shutil, "which", lambda name: None)
    with pytest.raises(ParameterError, match="needs ffmpeg"):
        A.check_animation_path(tmp_path / "a.mp4")
    assert A.check_animation_path(tmp_path / "a.GIF") == tmp_path / "a.GIF"


@pytest.fixture(scope="module")
def run():
    return analysis.trajectory("square", phi="pi/4", steps=40)


def test_gif_has_one_frame_per_drawn_state_at_the_asked_rate(run, tmp_path):
    out = A.write_animation(run, tmp_path / "a.gif", fps=10, stride=10, dpi=30, width=3, height=2)
    with Image.open(out) as im:
        assert im.n_frames == len(A.frame_indices(run.sizes["t"], 10)) == 5
        assert im.info["duration"] == 100 and im.size == (90, 60)
        frames = []
        for k in range(im.n_frames):
            im.seek(k)
            frames.append(np.asarray(im.convert("RGB")))
    assert not np.array_equal(frames[0], frames[-1])   # the robot moved


@pytest.mark.parametrize("kw, message", [
    (dict(fps=0), "fps must be > 0"),
    (dict(stride=0), "stride must be a positive integer"),
    (dict(stride=1, dpi=0), "dpi must be a positive integer"),
])
def test_bad_settings_are_refused_and_leave_no_file(run, tmp_path, kw, message):
    with pytest.raises(ParameterError, match=message):
        A.write_animation(run, tmp_path / "a.gif", **kw)
    assert not list(tmp_path.iterdir())


def test_too_many_frames_are_refused(run, tmp_path, monkeypatch):
    monkeypatch.setattr(A, "MAX_FRAMES", 3)
    with pytest.raises(ParameterError, match=r"41 frames, more than 3: raise --stride \(to at least 14\)"):
        A.write_animation(run, tmp_path / "a.gif", stride=1)
    assert not list(tmp_path.iterdir())
