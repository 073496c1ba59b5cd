"""The explorer's web server (tornado): the page, its static files and four JSON endpoints.

``GET /api/fields``    the fields, their defaults, the walls and the limits;
``GET /api/run``       the current run's panels (JSON), or 400 with ``{"errors": {field: message}}``;
``GET /api/diagram``   the bifurcation diagram, streamed as JSON lines (``start``, ``columns``
                       ... with progress, then ``done``, or ``cancelled`` when superseded);
``GET /api/download/NAME.csv|.nc``  a result as a file (``trajectory``, ``section``,
                       ``measures``, ``diagram``: the last finished diagram of this view).

Safety: every field is validated before any work (:mod:`wallchaos.explore.inputs`); all
numba work runs on one compute thread, so requests queue instead of oversubscribing the
cores, and a diagram yields that thread between its chunks, so a run requested meanwhile
is answered within one chunk; files are written only in the server's temporary folder,
and deleted once sent.
"""

from __future__ import annotations

import asyncio
import json
import tempfile
import threading
import time
import webbrowser
from concurrent.futures import ThreadPoolExecutor
from importlib import resources
from pathlib import Path

import tornado.web
from tornado.httpserver import HTTPServer
from tornado.iostream import StreamClosedError
from tornado.netutil import bind_sockets

from wallchaos import config
from wallchaos.io import write_dataset, write_table
from wallchaos.model.params import ParameterError
from wallchaos.explore.compute import column_json, diagram_chunk, diagram_order, diagram_table, run_payload, run_tables, warm_up
from wallchaos.explore.inputs import DIAGRAM_FIELDS, FIELDS, WALL_CHOICES, FieldErrors, canonical, parse_diagram, parse_run
from wallchaos.explore.jobs import Jobs, check_client

__all__ = ["make_app", "serve", "BackgroundServer", "STATIC"]

STATIC = Path(str(resources.files("wallchaos.explore") / "static"))

LIMITS = {"max_run_steps": config.EXPLORE_MAX_RUN_STEPS, "max_phi_count": config.EXPLORE_MAX_PHI_COUNT,
          "max_diagram_steps": config.EXPLORE_MAX_DIAGRAM_STEPS, "max_wall_points": config.EXPLORE_MAX_WALL_POINTS,
          "path_steps": config.EXPLORE_PATH_STEPS}


class _Base(tornado.web.RequestHandler):
    def initialize(self, state):
        self.state = state

    def query(self) -> dict[str, str]:
        return {k: self.get_argument(k) for k in self.request.arguments}

    def client(self) -> str:
        return check_client(self.get_argument("client", None), self.request.remote_ip or "local")

    def refuse(self, exc: ParameterError) -> None:
        errors = exc.errors if isinstance(exc, FieldErrors) else {"request": str(exc)}
        self.set_status(400)
        self.write({"errors": errors})

    async def compute(self, fn, *args):
        return await asyncio.get_running_loop().run_in_executor(self.state.executor, fn, *args)

    def set_default_headers(self):
        # A local tool: nothing is embedded from elsewhere, and no other site may frame it.
        self.set_header("Content-Security-Policy", "default-src 'self'; img-src 'self' data: blob:; "
                        "style-src 'self'; frame-ancestors 'none'")
        self.set_header("X-Content-Type-Options", "nosniff")
        self.set_header("Cache-Control", "no-store")


class _Index(_Base):
    def get(self):
        self.set_header("Content-Type", "text/html; charset=utf-8")
        self.write((STATIC / "index.html").read_bytes())


class _Fields(_Base):
    def get(self):
        self.write({"fields": FIELDS, "diagram_fields": list(DIAGRAM_FIELDS), "walls": list(WALL_CHOICES),
                    "limits": LIMITS})


class _Run(_Base):
    async def get(self):
        try:
            client = self.client()
            spec = parse_run(self.query())
        except ParameterError as exc:
            return self.refuse(exc)
        job = self.state.jobs.start(client, "run")
        try:
            t = time.perf_counter()
            try:
                payload = await self.compute(run_payload, spec)
            except ParameterError as exc:  # a combination only the model itself refuses
                return self.refuse(exc)
            if job.cancelled:
                self.set_status(409)
                return self.write({"errors": {"request": "superseded by a newer run of this client"}})
            payload["seconds"] = time.perf_counter() - t
            self.set_header("Content-Type", "application/json")
            self.write(json.dumps(payload, allow_nan=False))
        finally:
            self.state.jobs.finish(job)


class _Diagram(_Base):
    job = None

    async def get(self):
        try:
            client = self.client()
            query = self.query()
            spec = parse_diagram(query)
        except ParameterError as exc:
            return self.refuse(exc)
        self.job = job = self.state.jobs.start(client, "diagram")
        self.set_header("Content-Type", "application/x-ndjson")
        chunks = diagram_order(len(spec.phis))
        done_cols: list[dict] = []
        t0 = time.perf_counter()
        try:
            await self._send({"type": "start", "phi": list(spec.phis), "y0": list(spec.y0s), "value": spec.value,
                              "steps": spec.steps, "chunks": len(chunks)})
            # The next chunk is computed while this one is encoded and sent.
            pending = asyncio.ensure_future(self.compute(diagram_chunk, spec, chunks[0]))
            for k in range(len(chunks)):
                cols = await pending
                if job.cancelled:
                    break
                if k + 1 < len(chunks):
                    pending = asyncio.ensure_future(self.compute(diagram_chunk, spec, chunks[k + 1]))
                done_cols.extend(cols)
                await self._send({"type": "columns", "columns": [column_json(c) for c in cols], "done": len(done_cols),
                                  "total": len(spec.phis), "seconds": time.perf_counter() - t0})
            if job.cancelled:
                await self._send({"type": "cancelled", "done": len(done_cols), "total": len(spec.phis)})
            else:
                self.state.jobs.keep_diagram(client, canonical(query), (spec, done_cols))
                await self._send({"type": "done", "done": len(done_cols), "seconds": time.perf_counter() - t0})
        except ParameterError as exc:
            await self._send({"type": "error", "errors": {"request": str(exc)}})
        except StreamClosedError:
            job.cancel()
        finally:
            self.state.jobs.finish(job)

    async def _send(self, obj) -> None:
        self.write(json.dumps(obj, allow_nan=False) + "\n")
        await self.flush()

    def on_connection_close(self):
        # The page aborted the request (the view changed) or went away: stop computing.
        if self.job is not None:
            self.job.cancel()


class _Download(_Base):
    async def get(self, name: str, suffix: str):
        try:
            client = self.client()
            query = self.query()
            if name == "diagram":
                parse_diagram(query)
                got = self.state.jobs.diagram(client, canonical(query))
                if got is None:
                    raise ParameterError("download: the diagram of this view is not complete yet; "
                                         "wait for it to finish, then download")
                make, columns = (lambda: diagram_table(*got)), None
            else:
                make, columns = run_tables(parse_run(query))[name]
        except ParameterError as exc:
            return self.refuse(exc)
        job = self.state.jobs.start(client, "download")
        try:
            data = await self.compute(self._write, make, columns, suffix)
        except ParameterError as exc:
            return self.refuse(exc)
        finally:
            self.state.jobs.finish(job)
        self.set_header("Content-Type", "text/csv" if suffix == "csv" else "application/x-netcdf")
        self.set_header("Content-Disposition", f'attachment; filename="wallchaos-{name}.{suffix}"')
        self.write(data)

    def _write(self, make, columns, suffix) -> bytes:
        # Written in the server's temporary folder (atomically, by the project's writer), read, deleted.
        with tempfile.TemporaryDirectory(dir=self.state.tmp) as d:
            path = Path(d) / f"result.{suffix}"
            result = make()
            if isinstance(result, dict):
                write_table(result, path)
            else:
                write_dataset(result, path, columns)
            return path.read_bytes()


class _State:
    def __init__(self, tmp: str):
        self.tmp = tmp
        self.jobs = Jobs()
        # One compute thread: numba's kernels already use every core.
        self.executor = ThreadPoolExecutor(max_workers=1, thread_name_prefix="wallchaos-explore")


def make_app(tmp: str) -> tornado.web.Application:
    """The explorer's application; ``tmp`` is the only folder it writes in."""
    state = _State(tmp)
    kw = {"state": state}
    return tornado.web.Application([
        (r"/", _Index, kw),
        (r"/api/fields", _Fields, kw),
        (r"/api/run", _Run, kw),
        (r"/api/diagram", _Diagram, kw),
        (r"/api/download/(trajectory|section|measures|diagram)\.(csv|nc)", _Download, kw),
        (r"/static/(.*)", tornado.web.StaticFileHandler, {"path": str(STATIC)}),
    ], compress_response=False, state=state)


class BackgroundServer:
    """The explorer in a thread of this process (tests, benchmarks): ``with BackgroundServer() as url:``.

    ``warm_seconds`` is the time the kernels took to compile or load; ``tmp`` the server's
    temporary folder; ``app`` its application (``app.settings["state"].jobs`` the live jobs).
    """

    def __init__(self, host: str = "127.0.0.1", port: int = 0, *, warm: bool = True):
        self.host, self.port, self.warm = host, port, warm
        self.url = None
        self.warm_seconds = 0.0
        self._ready = threading.Event()
        self._error = None

    def __enter__(self) -> str:
        if self.warm:
            self.warm_seconds = warm_up()
        self._tmp = tempfile.TemporaryDirectory(prefix="wallchaos-explore-")
        self.tmp = Path(self._tmp.name)
        self._thread = threading.Thread(target=lambda: asyncio.run(self._main()), daemon=True)
        self._thread.start()
        self._ready.wait(30)
        if self._error is not None:
            raise self._error
        return self.url

    async def _main(self):
        try:
            self._loop = asyncio.get_running_loop()
            self._stop = asyncio.Event()
            self.app = make_app(self._tmp.name)
            server, port = _listen(self.app, self.host, self.port)
            self.url = f"http://{self.host}:{port}/"
        except BaseException as exc:  # pragma: no cover - reported to the caller
            self._error = exc
            self._ready.set()
            return
        self._ready.set()
        await self._stop.wait()
        server.stop()

    def __exit__(self, *exc):
        self._loop.call_soon_threadsafe(self._stop.set)
        self._thread.join(10)
        self._tmp.cleanup()


def _listen(app, host: str, port: int):
    sockets = bind_sockets(port, host)
    server = HTTPServer(app)
    server.add_sockets(sockets)
    return server, sockets[0].getsockname()[1]


def serve(host: str = "127.0.0.1", port: int = 8765, *, open_browser: bool = True, log=None) -> None:
    """Run the explorer until interrupted (``wallchaos explore``)."""
    log = log or (lambda text: print(text, flush=True))
    t = warm_up()
    log(f"wallchaos explore: kernels ready in {t:.1f} s")

    async def main():
        with tempfile.TemporaryDirectory(prefix="wallchaos-explore-") as tmp:
            try:
                server, bound = _listen(make_app(tmp), host, port)
            except OSError as exc:
                raise ParameterError(f"--port {port}: cannot listen on {host}:{port} ({exc.strerror})") from None
            url = f"http://{'127.0.0.1' if host in ('0.0.0.0', '') else host}:{bound}/"
            log(f"wallchaos explore: serving on {url} (Ctrl-C stops)")
            if open_browser:
                threading.Thread(target=webbrowser.open, args=(url,), daemon=True).start()
            try:
                await asyncio.Event().wait()
            finally:
                server.stop()

    asyncio.run(main())
