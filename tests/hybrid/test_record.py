"""The record streamed to a file: the same numbers as in memory, memory bounded by a chunk, no half-written file."""

import itertools

import numpy as np
import pytest
import xarray as xr

from wallchaos.hybrid import EmulatedRobot, LocalTransport, build_hybrid, replay_file, run_hybrid
from wallchaos.hybrid.record import RecordFile
from wallchaos.io import write_dataset

RUN = dict(wall="square", phi="0.75pi", virtual=4, periods=3)


def _robots():
    # drops make stale ticks, lost robots and events; a pose noise makes every message differ
    return LocalTransport({"a": EmulatedRobot("a", 5.0, -2.0, 0.0, drop=0.2, seed=1, pose_noise=1e-3,
                                              now=lambda: 0.0),
                           "b": EmulatedRobot("b", 15.0, -2.5, 0.3, drop=0.2, seed=2, now=lambda: 0.0)})


def _clock():
    """A bridge clock that advances 1 ms per reading: two runs read the same times."""
    ticks = itertools.count()
    return lambda: next(ticks) * 1e-3


def _setup(**kw):
    return build_hybrid(**RUN, real="a,b", steps=53, timeout=0.005, lost_after=2, **kw)


def _same_files(a, b):
    assert set(a.variables) == set(b.variables) and dict(a.sizes) == dict(b.sizes)
    for k in a.variables:
        x, y = a[k].values, b[k].values
        assert x.dtype == y.dtype and x.shape == y.shape, k
        assert np.array_equal(x, y, equal_nan=x.dtype.kind == "f"), k
        _same_attrs(a[k].attrs, b[k].attrs, k)
    _same_attrs(a.attrs, b.attrs, "the file", skip={"bridge_epoch"})  # (each run's own start)


def _same_attrs(a, b, where, skip=()):
    keys = set(a) - set(skip)
    assert keys == set(b) - set(skip), where
    for k in keys:
        assert np.array_equal(np.asarray(a[k]), np.asarray(b[k])), (where, k)


@pytest.mark.parametrize("law", ["linear", "pid"])
def test_streamed_record_is_the_in_memory_record(tmp_path, monkeypatch, law):
    held = []
    add = RecordFile.add

    def spy(self, rows):
        held.append((len(rows["reading"]), len(self.inbox.messages), len(self.inbox.events)))
        add(self, rows)

    monkeypatch.setattr(RecordFile, "add", spy)
    # 6 robots, 42 values: a chunk of 7 ticks
    streamed = run_hybrid(_setup(law=law), _robots(), out=tmp_path / "s.nc", chunk_values=42, now=_clock())
    assert [h[0] for h in held] == [7] * 7 + [4]  # 49 ticks in chunks as they come, the last 4 at the end
    assert max(h[1] for h in held) <= 2 * 7 and max(h[2] for h in held) <= 2 * 7  # messages and events drained
    memory = run_hybrid(_setup(law=law), _robots(), now=_clock())
    write_dataset(memory, tmp_path / "m.nc")
    assert streamed.sizes["tick"] == 53 and streamed.sizes["message"] > 0 and streamed.sizes["event"] > 3
    with xr.open_dataset(tmp_path / "m.nc", engine="h5netcdf") as m:
        _same_files(streamed, m)
    again, bad = replay_file(tmp_path / "s.nc")
    assert bad == []
    streamed.close()


def test_a_run_that_fails_leaves_no_file(tmp_path):
    def fail(n):
        if n == 20:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_hybrid(_setup(), _robots(), out=tmp_path / "run.nc", chunk_values=42, on_tick=fail)
    assert list(tmp_path.iterdir()) == []  # neither the record nor its temporary file
