"""One computation per client and kind at a time: a new request cancels the one it supersedes.

A client (one browser tab, named by the random id its page sends) has at most one live
job per ``channel`` (``run``, ``diagram``, ``download``). Starting a job cancels the
previous one of the same client and channel; the computation notices between chunks
(a diagram is computed 16 columns at a time), so a superseded diagram stops within one
chunk. The run and the diagram are separate channels so that clicking a column of a
diagram still being drawn loads that Φ without throwing the diagram away.
"""

from __future__ import annotations

import re
import threading
from collections import OrderedDict

from wallchaos.model.params import ParameterError

__all__ = ["Job", "Jobs", "check_client"]

_CLIENT = re.compile(r"^[A-Za-z0-9_-]{1,64}$")


def check_client(client: str | None, fallback: str) -> str:
    """The client id a request names (letters, digits, ``_`` and ``-``, at most 64), else ``fallback``."""
    if client is None or client == "":
        return fallback
    if not _CLIENT.match(client):
        raise ParameterError(f"client must be 1 to 64 letters, digits, '_' or '-', got {client[:80]!r}")
    return client


class Job:
    """A computation that may be cancelled from another thread."""

    def __init__(self, client: str, channel: str):
        self.client = client
        self.channel = channel
        self._cancelled = threading.Event()

    def cancel(self) -> None:
        self._cancelled.set()

    @property
    def cancelled(self) -> bool:
        return self._cancelled.is_set()


class Jobs:
    """The live jobs, and each client's last finished diagram (for its download)."""

    def __init__(self, keep_diagrams: int = 32):
        self._lock = threading.Lock()
        self._live: dict[tuple[str, str], Job] = {}
        self._diagrams: OrderedDict[str, tuple[str, object]] = OrderedDict()
        self._keep = keep_diagrams

    def start(self, client: str, channel: str) -> Job:
        job = Job(client, channel)
        with self._lock:
            old = self._live.get((client, channel))
            if old is not None:
                old.cancel()
            self._live[(client, channel)] = job
        return job

    def finish(self, job: Job) -> None:
        with self._lock:
            if self._live.get((job.client, job.channel)) is job:
                del self._live[(job.client, job.channel)]

    def live(self) -> int:
        with self._lock:
            return len(self._live)

    def keep_diagram(self, client: str, key: str, table) -> None:
        with self._lock:
            self._diagrams[client] = (key, table)
            self._diagrams.move_to_end(client)
            while len(self._diagrams) > self._keep:
                self._diagrams.popitem(last=False)

    def diagram(self, client: str, key: str):
        with self._lock:
            got = self._diagrams.get(client)
        return got[1] if got is not None and got[0] == key else None
