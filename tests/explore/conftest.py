"""Fixtures of the explorer's tests: one server for the module, and a real headless Chromium."""

from __future__ import annotations

import json
import shutil
import tempfile
import urllib.error
import urllib.parse
import urllib.request
from pathlib import Path

import pytest

from wallchaos.explore import BackgroundServer

CHROMIUM = "/usr/bin/chromium"
CHROMEDRIVER = "/usr/bin/chromedriver"

# The flags every e2e test runs Chromium with: headless, and nothing reaching out of the machine.
CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                  "--disable-background-networking", "--disable-component-update", "--disable-sync",
                  "--window-size=1500,1300"]


@pytest.fixture(scope="module")
def explorer():
    server = BackgroundServer()
    with server as url:
        yield SimpleClient(url, server)


class SimpleClient:
    """GET requests to the explorer: ``get(path, **query)`` → (status, body bytes, headers)."""

    def __init__(self, url: str, server=None):
        self.url = url
        self.server = server

    def get(self, path: str, **query):
        q = urllib.parse.urlencode({k: str(v) for k, v in query.items()})
        try:
            with urllib.request.urlopen(self.url + path + ("?" + q if q else ""), timeout=120) as r:
                return r.status, r.read(), dict(r.headers)
        except urllib.error.HTTPError as exc:
            return exc.code, exc.read(), dict(exc.headers)

    def json(self, path: str, **query):
        status, body, _ = self.get(path, **query)
        return status, json.loads(body)

    def stream(self, path: str, **query):
        """The response, open: iterate it for JSON lines."""
        q = urllib.parse.urlencode({k: str(v) for k, v in query.items()})
        return urllib.request.urlopen(self.url + path + "?" + q, timeout=120)


def chromium_or_skip():
    missing = [p for p in (CHROMIUM, CHROMEDRIVER) if shutil.which(p) is None]
    if missing:
        pytest.skip(f"{' and '.join(missing)} not installed, and tools/run-tests.sh could not install them "
                    "(it needs apt-get and root): apt-get install chromium chromium-driver")
    pytest.importorskip("selenium", reason="selenium is in the 'test' extra: python3 -m pip install '.[test]'")


@pytest.fixture(scope="module")
def browser_factory():
    """Start headless Chromium sessions (each with a fresh profile and download folder)."""
    chromium_or_skip()
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    made = []

    def make():
        profile = Path(tempfile.mkdtemp(prefix="wallchaos-chromium-"))
        downloads = profile / "downloads"
        downloads.mkdir()
        opts = webdriver.ChromeOptions()
        opts.binary_location = CHROMIUM
        for flag in CHROMIUM_FLAGS + [f"--user-data-dir={profile / 'profile'}"]:
            opts.add_argument(flag)
        opts.add_experimental_option("prefs", {"download.default_directory": str(downloads),
                                               "download.prompt_for_download": False})
        opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
        driver = webdriver.Chrome(service=Service(CHROMEDRIVER), options=opts)
        driver.downloads = downloads
        made.append((driver, profile))
        return driver

    yield make
    for driver, profile in made:
        driver.quit()
        shutil.rmtree(profile, ignore_errors=True)
