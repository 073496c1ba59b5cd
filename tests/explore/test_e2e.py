"""The explorer end to end, in a real headless Chromium driven by Selenium.

Each test opens the page as a user would and checks what it shows against the Python
API. The timings the page measured (first picture after opening, first columns and the
whole 512 × 9 diagram of a zoom) are printed, not asserted (run with ``-s`` to see them;
benchmarks/bench_explore.py measures them too).
"""

import math
import time
import urllib.parse

import numpy as np
import pytest

import wallchaos as wc
from wallchaos.measures import lyapunov_exponent
from wallchaos.model.params import PAPER_Y0

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def page(explorer, browser_factory):
    driver = browser_factory()
    driver.set_window_size(1500, 1300)
    return driver


def wait_js(driver, expr, timeout=60.0, what=None):
    """Poll a JavaScript expression until it is truthy; returns its value."""
    deadline = time.monotonic() + timeout
    while True:
        value = driver.execute_script("return " + expr)
        if value:
            return value
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out after {timeout:g} s waiting for {what or expr}")
        time.sleep(0.05)


def open_app(driver, url, **query):
    driver.get_log("browser")  # drained: each test checks only what its own page logged
    driver.get(url + ("?" + urllib.parse.urlencode(query) if query else ""))
    wait_js(driver, "window.wcState && window.wcState.run", what="the first run")


def diagram_done(driver, timeout=120):
    return wait_js(driver, "window.wcState.diagram.state === 'done'", timeout, "the diagram to complete")


def typed(driver, field, text):
    from selenium.webdriver.common.keys import Keys

    el = driver.find_element("id", "f-" + field)
    el.send_keys(Keys.CONTROL, "a")
    el.send_keys(Keys.DELETE)
    el.send_keys(text)


def shown(driver, element_id):
    return driver.find_element("id", element_id).text


def exponent_shown_is_the_apis(driver, wall, phi):
    lam = lyapunov_exponent(wall, phi=phi)
    assert shown(driver, "m-lyap-transverse") == f"{lam.transverse:.5f}"
    assert shown(driver, "m-lyap-flow") == f"{lam.flow:.5f}"
    return lam


def screenshot_without_errors(driver, path):
    """Save a screenshot (its path printed, to look at) and check the page logged no error."""
    driver.save_screenshot(str(path))
    print(f"[explore e2e] screenshot {path}")
    errors = [e for e in driver.get_log("browser") if e["level"] == "SEVERE"]
    assert not errors, errors


def test_open_the_app_first_picture_and_diagram(page, explorer, tmp_path):
    t0 = time.perf_counter()
    open_app(page, explorer.url)
    diagram_done(page)
    t = page.execute_script("return window.wcTimings")
    print(f"\n[explore e2e] first picture {t['firstPicture']:.0f} ms after the page opened; "
          f"512 x 9 diagram: first columns {t['diagramFirstColumns']:.0f} ms, complete {t['diagramDone'] / 1000:.2f} s "
          f"(wall clock in the test {time.perf_counter() - t0:.1f} s)")
    exponent_shown_is_the_apis(page, "square", math.pi / 4)
    sec = wc.section("square", phi=math.pi / 4, t_max=3000)
    assert page.execute_script("return window.wcState.run.section.y") == sec["y"].values.tolist()
    assert page.execute_script("return window.wcState.diagram.columns.length") == 512
    screenshot_without_errors(page, tmp_path / "explorer-open.png")


def test_change_phi_and_the_url_reopens_the_view(page, explorer):
    open_app(page, explorer.url, phi_count=32, diagram_t_max=200)
    typed(page, "phi", "19/64pi")
    wait_js(page, f"Math.abs(window.wcState.run.params.phi - {19 * math.pi / 64!r}) < 1e-15", what="Φ = 19/64π")
    exponent_shown_is_the_apis(page, "square", "19/64pi")
    assert "19/64π" in shown(page, "m-run")
    url = page.current_url
    assert "phi=19%2F64pi" in url
    page.get(url)
    wait_js(page, "window.wcState.run && window.wcState.run.params.phi_text === '19/64π'", what="the reopened view")
    assert page.find_element("id", "f-phi").get_attribute("value") == "19/64pi"
    assert page.find_element("id", "f-phi_count").get_attribute("value") == "32"


def test_zoom_the_diagram_then_click_a_column(page, explorer, tmp_path):
    from selenium.webdriver.common.action_chains import ActionChains

    open_app(page, explorer.url, wall="sawtooth")
    diagram_done(page)
    canvas = page.find_element("id", "diagram")
    w = canvas.size["width"]
    # Drag across 20 % → 35 % of the canvas: the view changes, the diagram is recomputed at full resolution.
    t_zoom = time.perf_counter()
    ActionChains(page).move_to_element_with_offset(canvas, int(0.20 * w), 0).click_and_hold() \
        .move_to_element_with_offset(canvas, int(0.35 * w), 0).release().perform()
    wait_js(page, "window.wcState.diagram.state === 'running' && document.getElementById('f-phi_min').value !== ''",
            what="the zoomed diagram to start")
    diagram_done(page)
    t = page.execute_script("return window.wcTimings")
    print(f"\n[explore e2e] zoomed 512 x 9 diagram: first columns {t['diagramFirstColumns']:.0f} ms, complete "
          f"{t['diagramDone'] / 1000:.2f} s (from the drag, in the test: {time.perf_counter() - t_zoom:.1f} s)")
    phis = page.execute_script("return window.wcState.diagram.phis")
    lo, hi = float(page.find_element("id", "f-phi_min").get_attribute("value")), \
        float(page.find_element("id", "f-phi_max").get_attribute("value"))
    assert len(phis) == 512 and phis[0] == pytest.approx(lo, rel=1e-12) and phis[-1] == pytest.approx(hi, rel=1e-12)
    assert 0.6 * math.pi < lo < hi < 0.9 * math.pi
    # One column of the page against batch_section.
    col = page.execute_script("return window.wcState.diagram.columns.find(c => c.i === 300)")
    b = wc.batch_section("sawtooth", phi=[col["phi"]], y0=list(PAPER_Y0), outer=True, t_max=600)
    for j in range(len(PAPER_Y0)):
        fwd = wc.forward(wc.run_section(b, j))["y"].values
        if col["direction"][j] == 1:
            assert col["values"][j] == pytest.approx(fwd[math.ceil(0.3 * fwd.size):], abs=5e-7)
    # Click a column: its Φ is loaded everywhere.
    ActionChains(page).move_to_element_with_offset(canvas, int(0.1 * w), 0).click().perform()
    wait_js(page, "window.wcState.run.params.phi.toString() === document.getElementById('f-phi').value",
            what="the clicked Φ to load")
    phi = float(page.find_element("id", "f-phi").get_attribute("value"))
    assert phi in phis and lo < phi < hi
    exponent_shown_is_the_apis(page, "sawtooth", phi)
    regime = page.execute_script("return window.wcState.run.regime.name")
    assert shown(page, "m-regime").startswith(regime)
    screenshot_without_errors(page, tmp_path / "explorer-zoomed.png")


def test_a_bad_value_shows_its_message_beside_the_field(page, explorer):
    open_app(page, explorer.url, phi_count=16, diagram_t_max=100)
    typed(page, "v", "-1")
    wait_js(page, "document.getElementById('err-v').textContent !== ''", what="the message beside v")
    assert shown(page, "err-v") == "v must be > 0, got -1.0"
    assert "invalid" in page.find_element("id", "f-v").get_attribute("class")
    typed(page, "phi_count", "1000")
    wait_js(page, "document.getElementById('err-phi_count').textContent !== ''", what="the limit's message")
    assert "at most 512" in shown(page, "err-phi_count") and "limit" in shown(page, "err-phi_count")
    typed(page, "v", "1")
    wait_js(page, "document.getElementById('err-v').textContent === ''", what="the message to clear")
    # The refusals are the page's only errors: 400 answers of the run and the diagram.
    for e in page.get_log("browser"):
        if e["level"] == "SEVERE":
            assert "/api/" in e["message"] and "400 (Bad Request)" in e["message"], e


def test_download_a_result_and_save_figures(page, explorer):
    open_app(page, explorer.url, wall="triangle", phi="3/16pi", t_max=500, phi_count=16, diagram_t_max=100)
    wait_js(page, "window.wcState.run.params.phi_text === '3/16π'")
    page.find_element("id", "dl-section-csv").click()
    page.find_element("css selector", "[data-save=section][data-fmt=svg]").click()
    page.find_element("css selector", "[data-save=diagram][data-fmt=png]").click()
    files = {}
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline:
        files = {p.name: p for p in page.downloads.iterdir() if not p.name.endswith(".crdownload")}
        if {"wallchaos-section.csv", "wallchaos-section.svg", "wallchaos-diagram.png"} <= set(files):
            break
        time.sleep(0.1)
    table = np.loadtxt(files["wallchaos-section.csv"], delimiter=",", skiprows=1)
    sec = wc.section("triangle", phi="3/16pi", t_max=500)
    assert (table[:, 2] == sec["y"].values).all() and (table[:, 4] == sec["direction"].values).all()
    svg = files["wallchaos-section.svg"].read_text()
    assert svg.startswith("<svg") and "forward" in svg
    assert files["wallchaos-diagram.png"].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_screenshot_of_a_chaotic_view(page, explorer, tmp_path):
    """The docs' screenshot: the sawtooth at Φ = 59/64π (chaotic) over the cascade 0.75π–0.95π.

    Saved under the test's tmp folder, and to $WALLCHAOS_EXPLORER_SCREENSHOT when set:
    ``WALLCHAOS_EXPLORER_SCREENSHOT=docs/images/explorer.png pytest -s tests/explore/test_e2e.py -k screenshot``.
    """
    import os
    import shutil

    open_app(page, explorer.url, wall="sawtooth", phi="59/64pi", phi_min="0.75pi", phi_max="0.95pi")
    diagram_done(page)
    page.execute_script("window.wcState.playing = false; window.wcState.frame = 2400;")
    time.sleep(0.3)
    assert shown(page, "m-regime").startswith("chaotic")
    assert exponent_shown_is_the_apis(page, "sawtooth", "59/64pi").transverse > 0
    path = tmp_path / "explorer.png"
    print()
    screenshot_without_errors(page, path)
    if os.environ.get("WALLCHAOS_EXPLORER_SCREENSHOT"):
        shutil.copyfile(path, os.environ["WALLCHAOS_EXPLORER_SCREENSHOT"])
