"""Shared by the sweep tests: bitwise comparison, a record from outside the package, a
real Dask cluster of separate processes on 127.0.0.1, and an S3-compatible server (moto's
standalone server) on 127.0.0.1 for the Zarr store on object storage.

This module is importable by Dask workers started with ``PYTHONPATH`` holding tests/, which
is how :func:`spread_record` (registered here, not in wallchaos) reaches them: by reference.
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from wallchaos.sweep import register_record

TESTS = Path(__file__).resolve().parent
BIN = Path(sys.executable).parent


def assert_bitwise(a, b):
    """Same variables, dims, dtypes, coordinates, attributes, and the same bytes."""
    assert list(a.data_vars) == list(b.data_vars)
    assert set(a.coords) == set(b.coords)
    for name in a.variables:
        va, vb = a[name], b[name]
        assert va.dims == vb.dims, name
        assert va.dtype == vb.dtype, (name, va.dtype, vb.dtype)
        assert va.values.tobytes() == vb.values.tobytes(), f"{name} differs"
    assert a.attrs == b.attrs


def spread_record(ctx):
    """Per run: forward crossings' y range, whether it is wider than 0.1, and a text label."""
    n = ctx.counts.size
    spread = np.full(n, np.nan)
    start = 0
    for j in range(n):
        c = int(ctx.counts[j])
        vals = ctx.values[start:start + c]
        y = vals[ctx.direction[start:start + c] == 1, 1]
        start += c
        if y.size:
            spread[j] = y.max() - y.min()
    wide = spread > 0.1
    label = np.where(wide, "wide", "narrow")
    return {"y_spread": ((), spread), "wide": ((), wide), "spread_label": ((), label),
            "phi_twice": (("two",), np.column_stack([ctx.runs["phi"], 2 * ctx.runs["phi"]]))}


register_record("spread", spread_record, "test record: y range of the forward section")


def _env():
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(TESTS)] + [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p])
    return env


class ProcessCluster:
    """``dask scheduler`` and ``dask worker`` processes (no nanny) on loopback."""

    def __init__(self, folder: Path, n_workers: int = 2, timeout: float = 60.0):
        self.folder = Path(folder)
        self.folder.mkdir(parents=True, exist_ok=True)
        self.sched_file = self.folder / "scheduler.json"
        self.workers = []
        self.scheduler = subprocess.Popen(
            [str(BIN / "dask"), "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
             "--dashboard-address", "127.0.0.1:0",
             "--scheduler-file", str(self.sched_file)],
            cwd=self.folder, env=_env(), stdout=subprocess.DEVNULL, stderr=open(self.folder / "scheduler.log", "w"),
            start_new_session=True)
        try:
            deadline = time.monotonic() + timeout
            while not self.sched_file.exists():
                if time.monotonic() > deadline or self.scheduler.poll() is not None:
                    raise RuntimeError("the Dask scheduler did not start: " + (self.folder / "scheduler.log").read_text())
                time.sleep(0.1)
            import json

            while True:
                with contextlib.suppress(ValueError):
                    self.address = json.loads(self.sched_file.read_text())["address"]
                    break
                time.sleep(0.1)
            assert self.address.startswith("tcp://127.0.0.1:"), self.address
            for i in range(n_workers):
                self.add_worker(i)
            from distributed import Client

            self.client = Client(self.address, timeout=timeout)
            self.client.wait_for_workers(n_workers, timeout=timeout)
        except BaseException:
            self.close()
            raise

    def add_worker(self, i: int):
        p = subprocess.Popen(
            [str(BIN / "dask"), "worker", self.address, "--nthreads", "1", "--no-nanny", "--no-dashboard",
             "--dashboard-address", "127.0.0.1:0",
             "--host", "127.0.0.1", "--death-timeout", "30", "--name", f"w{i}",
             "--local-directory", str(self.folder / f"w{i}")],
            cwd=self.folder, env=_env(), stdout=subprocess.DEVNULL,
            stderr=open(self.folder / f"worker{i}.log", "w"), start_new_session=True)
        self.workers.append(p)
        return p

    def close(self):
        with contextlib.suppress(Exception):
            self.client.close(timeout=10)
        for p in self.workers + [self.scheduler]:
            if p.poll() is None:
                p.send_signal(signal.SIGTERM)
        for p in self.workers + [self.scheduler]:
            try:
                p.wait(timeout=15)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait(timeout=15)


def chunk_files(store: Path):
    return sorted((Path(store) / "chunks").glob("w*-c*.nc"))


_FS: dict = {}


def done_chunks(store) -> list[str]:
    """Names of the chunks a store holds as finished: netCDF chunk files, or a Zarr
    store's completion markers (listed afresh, never from a cache)."""
    text = str(store)
    if "://" not in text and not text.rstrip("/").endswith(".zarr"):
        return [f.stem for f in chunk_files(store)]
    import fsspec

    # One client per location (making one costs a fraction of a second), listing afresh.
    if text not in _FS:
        _FS[text] = fsspec.url_to_fs(text, use_listings_cache=False)
    fs, root = _FS[text]
    fs.invalidate_cache()
    try:
        names = fs.ls(f"{root}/sweep_done", detail=False)
    except FileNotFoundError:
        return []
    return sorted(n.rsplit("/", 1)[-1][:-len(".json")] for n in names if n.endswith(".json"))


def free_port() -> int:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class S3Server:
    """moto's S3-compatible server on 127.0.0.1 and a free port, with one bucket.

    ``env`` holds the ``AWS_*`` variables that point a client (s3fs, boto) at it; the
    session fixture puts them in ``os.environ``, so that every subprocess the tests start
    (sweeps, Dask workers) reaches the same server with the real client library.
    """

    def __init__(self, folder: Path, bucket: str = "wallchaos", timeout: float = 60.0):
        import urllib.request

        self.port = free_port()
        self.bucket = bucket
        self.endpoint = f"http://127.0.0.1:{self.port}"
        self.env = {"AWS_ENDPOINT_URL": self.endpoint, "AWS_ACCESS_KEY_ID": "testing",
                    "AWS_SECRET_ACCESS_KEY": "testing", "AWS_DEFAULT_REGION": "us-east-1"}
        self.log = Path(folder) / "moto.log"
        self.proc = subprocess.Popen([sys.executable, "-m", "moto.server", "-H", "127.0.0.1", "-p", str(self.port)],
                                     stdout=subprocess.DEVNULL, stderr=open(self.log, "w"), start_new_session=True)
        deadline = time.monotonic() + timeout
        while True:
            try:
                urllib.request.urlopen(self.endpoint + "/moto-api/", timeout=2).close()
                break
            except OSError:
                if time.monotonic() > deadline or self.proc.poll() is not None:
                    self.close()
                    raise RuntimeError("the S3 server did not start: " + self.log.read_text()[-2000:])
                time.sleep(0.1)

    def filesystem(self):
        import s3fs

        return s3fs.S3FileSystem(endpoint_url=self.endpoint, key="testing", secret="testing",
                                 use_listings_cache=False, skip_instance_cache=True)

    def url(self, name: str) -> str:
        return f"s3://{self.bucket}/{name}"

    def close(self):
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(timeout=15)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(timeout=15)
