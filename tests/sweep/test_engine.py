"""Executors: the same bits embedded, on a real Dask cluster, with any chunking, after
SIGKILLs of the sweep and of a Dask worker; into a netCDF-chunk folder, a local Zarr store
and a Zarr store on an S3-compatible server."""

import signal
import subprocess
import sys
import textwrap
import threading
import time
import uuid
from pathlib import Path

import numpy as np
import pytest
from sweep_helpers import ProcessCluster, _env, assert_bitwise, chunk_files, done_chunks

from wallchaos.cli import main
from wallchaos.model.params import ParameterError
from wallchaos.sweep import open_store, run_grid, run_sweep
from wallchaos.sweep.location import store_class
from wallchaos.sweep.store import Store
from wallchaos.model.walls import triangle

pytestmark = pytest.mark.timeout(300)

KW = dict(axes={"phi": np.pi * np.arange(1, 8) / 7, "y0": [-1.0, -2.5, -4.0]}, t_max=400,
          records=("section", "final", "spread"))


@pytest.fixture(scope="module")
def reference():
    return run_grid("sawtooth", **KW)


@pytest.fixture(scope="module")
def cluster(tmp_path_factory, s3):
    # After the S3 server: the workers inherit the AWS_* variables that point s3fs at it.
    c = ProcessCluster(tmp_path_factory.mktemp("dask"), n_workers=2)
    yield c
    c.close()


def test_any_chunking_gives_the_same_bits(reference):
    for chunk_runs in (1, 4, 20, 21, 1000):
        assert_bitwise(reference, run_grid("sawtooth", chunk_runs=chunk_runs, **KW))


def test_grid_wide_values_do_not_depend_on_chunks():
    # R and dt vary along axes: the spatial hash's range, the steps (t_max/dt) and the
    # section padding must come from the whole grid, not from each chunk's runs.
    kw = dict(axes={"R": [3.0, 4.0, 6.0], "dt": [0.05, 0.1], "phi": [0.4, 2.0]}, fixed={"r": 2.5}, t_max=60)
    whole = run_grid("square", **kw)
    assert whole.attrs["max_points"] == 1 + 8 + int(np.ceil(1200 * 0.1 / 10 * 0.7)) - 1
    for chunk_runs in (1, 5):
        assert_bitwise(whole, run_grid("square", chunk_runs=chunk_runs, **kw))


def test_dask_cluster_of_processes_matches_embedded(cluster, reference, tmp_path):
    assert_bitwise(reference, run_grid("sawtooth", scheduler=cluster.address, chunk_runs=2, **KW))
    store = tmp_path / "s"
    ds = run_grid("sawtooth", scheduler=cluster.client, store=store, chunk_runs=5, **KW)
    assert_bitwise(reference, ds)
    log = Store.open(store).sessions()[-1]
    assert log["computed"] == 5 and "2 workers" in log["executor"]
    assert cluster.client.status == "running"   # a Client passed in is left open


def test_dask_workers_write_straight_to_object_storage(cluster, reference, s3):
    loc = s3.url(f"{uuid.uuid4().hex[:12]}/dask.zarr")
    ds = run_grid("sawtooth", scheduler=cluster.client, store=loc, chunk_runs=4, **KW)   # blocks (1, 3)
    assert_bitwise(reference, ds)
    assert_bitwise(reference, open_store(loc))
    log = store_class(loc).open(loc).sessions()[-1]
    assert log["computed"] == len(done_chunks(loc)) == 7 and "2 workers" in log["executor"]


def test_a_memory_store_the_workers_cannot_see_is_refused(cluster, tmp_path):
    # memory:// is each process's own: the workers do not find the store the client made.
    # (Dask hands the worker's ParameterError back as a plain Exception holding it.)
    with pytest.raises(Exception, match="the store must be a location the workers share"):
        run_grid("sawtooth", scheduler=cluster.client, store=f"memory://{uuid.uuid4().hex}.zarr", chunk_runs=7,
                 **KW)


def test_relative_store_path_reaches_the_workers(cluster, reference, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)                  # the workers run in another folder
    ds = run_grid("sawtooth", scheduler=cluster.address, store="rel.store", chunk_runs=7, **KW)
    assert_bitwise(reference, ds)
    assert len(chunk_files(tmp_path / "rel.store")) == 3


def test_finished_store_starts_no_cluster(tmp_path, reference, monkeypatch, capsys):
    import wallchaos.sweep.engine as engine

    store = tmp_path / "s"
    run_grid("sawtooth", store=store, chunk_runs=7, **KW)
    monkeypatch.setattr(engine, "DaskExecutor", lambda **kw: pytest.fail("a cluster was started"))
    assert_bitwise(reference, run_grid("sawtooth", store=store, workers=2, progress=True, **KW))
    assert "nothing left to compute" in capsys.readouterr().err
    with pytest.raises(ParameterError, match="workers must be a positive integer, got 0"):
        run_grid("sawtooth", store=tmp_path / "new", workers=0, **KW)
    assert not (tmp_path / "new").exists()


def test_local_cluster_from_the_cli_matches_embedded(tmp_path):
    spec = tmp_path / "two_walls.toml"
    spec.write_text(textwrap.dedent("""\
        t_max = 150
        records = ["section", "final", "spread"]
        imports = ["sweep_helpers"]
        [[walls]]
        type = "sine"
        n = 16
        [[walls]]
        type = "triangle"
        amplitude = 2.0
        [axes]
        r = [1.5, 3.0]
        phi = { start = 1, stop = 5, step = 1, times = "pi", over = 5 }
        """))
    embedded = run_sweep(spec, progress=False)
    assert embedded["y"].dims == ("wall", "r", "phi", "point")
    assert embedded["wall"].values.tolist() == ["sine", "triangle"]
    store = tmp_path / "s"
    assert main(["sweep", str(spec), "--out", str(store), "--workers", "1", "--chunk-runs", "3",
                 "--no-progress"]) == 0
    assert_bitwise(embedded, open_store(store))
    # Each wall of a multi-wall sweep is that wall's own grid (given the same padding).
    alone = run_grid(triangle(2.0), axes={"r": [1.5, 3.0], "phi": np.pi * np.arange(1, 6) / 5}, t_max=150,
                     records=("section", "final", "spread"), max_points=embedded.attrs["max_points"])
    assert_bitwise(alone.drop_attrs(), embedded.sel(wall="triangle").drop_vars("wall").drop_attrs())


def _sweep_spec(tmp_path, chunk_runs):
    spec = tmp_path / "fault.toml"
    spec.write_text(textwrap.dedent(f"""\
        steps = 20000
        chunk_runs = {chunk_runs}
        records = ["section", "final"]
        [[walls]]
        type = "sawtooth"
        [axes]
        phi = {{ start = 1, stop = 8, step = 1, times = "pi", over = 8 }}
        y0 = [-1.0, -2.0, -3.0, -4.0, -5.0, -1.5]
        """))
    return spec


@pytest.fixture(params=["netcdf", "zarr", "s3"])
def location(request, tmp_path):
    """A new store: a netCDF-chunk folder, a local Zarr store, a Zarr store on S3."""
    if request.param == "s3":
        return request.getfixturevalue("s3").url(f"{uuid.uuid4().hex[:12]}/fault.zarr")
    return str(tmp_path / ("s.zarr" if request.param == "zarr" else "s"))


def _clean(store) -> bool:
    """No temporary or moved-aside files (a netCDF-chunk folder's; a Zarr store has none)."""
    folder = Path(store) / "chunks"
    return "://" in str(store) or not (list(folder.glob(".*.part")) or list(folder.glob("*.corrupt")))


def test_sigkill_of_the_sweep_at_random_points_then_resume(tmp_path, location):
    spec = _sweep_spec(tmp_path, chunk_runs=2)     # 48 runs, 24 chunks (block chunks of 2 y0 values)
    reference = run_sweep(spec, progress=False)
    store = location
    cmd = [sys.executable, "-m", "wallchaos", "sweep", str(spec), "--out", str(store), "--no-progress"]
    rng = np.random.default_rng(5)
    kills = 0
    for target in (0, 4, 10, 17):
        proc = subprocess.Popen(cmd, env=_env(), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        deadline = time.monotonic() + 120
        while len(done_chunks(store)) < target and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.005 if "://" not in store else 0.05)
        time.sleep(rng.uniform(0.0, 0.6 if target == 0 else 0.08))
        if proc.poll() is None:
            proc.send_signal(signal.SIGKILL)
            kills += 1
        proc.wait(timeout=60)
        proc.stderr.close()
    assert kills >= 3
    before = len(done_chunks(store))
    done = subprocess.run(cmd, env=_env(), capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert "already done" in done.stderr and "24 chunks" in done.stderr
    last = store_class(store).open(store).sessions()[-1]
    assert last["skipped"] == before >= 10 and last["computed"] == 24 - before
    assert _clean(store) and len(done_chunks(store)) == 24
    assert_bitwise(reference, open_store(store))


def test_killing_a_dask_worker_mid_sweep(tmp_path, location):
    spec = _sweep_spec(tmp_path, chunk_runs=3)     # 16 chunks (of 3 runs; 8 x 2 blocks of 3 y0 in Zarr)
    reference = run_sweep(spec, progress=False)
    c = ProcessCluster(tmp_path / "dask", n_workers=2)
    try:
        store = location
        box = {}
        t = threading.Thread(target=lambda: box.setdefault("ds", run_sweep(spec, store, scheduler=c.address,
                                                                            progress=False)))
        t.start()
        deadline = time.monotonic() + 120
        while len(done_chunks(store)) < 3 and time.monotonic() < deadline:
            time.sleep(0.01 if "://" not in store else 0.05)
        at_kill = len(done_chunks(store))
        victim = next(a for a, w in c.client.scheduler_info()["workers"].items() if w["name"] == "w0")
        busy = c.client.processing()[victim]
        c.workers[0].send_signal(signal.SIGKILL)
        c.workers[0].wait(timeout=30)
        t.join(timeout=200)
        assert not t.is_alive()
    finally:
        c.close()
    assert 3 <= at_kill < 16 and busy   # it died holding a chunk
    assert_bitwise(reference, box["ds"])
    assert_bitwise(reference, open_store(store))
    assert _clean(store)
    assert store_class(store).open(store).sessions()[-1]["computed"] == 16
