"""The case explorer (``GET /``) in a real headless browser against a real ``squeal serve``.

Debian's Chromium and its driver drive the page (``make browser`` installs them); where they
are missing the test skips, unless ``SQUEAL_TEST_BROWSER=required`` (``.ci/run``), where it
fails. A screenshot of the page at the end, explorer.png, is left in ``$SQUEAL_TEST_ARTIFACTS``
(default ``test-artifacts/``) whether the test passes or not.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
import warnings
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import httpx
import pytest
from cluster import free_port

pytestmark = pytest.mark.slow  # a real server, its workers and a browser

ROOT = Path(__file__).resolve().parents[1]
CHROMIUM = Path("/usr/bin/chromium")
CHROMEDRIVER = Path("/usr/bin/chromedriver")
#: Seconds for the service to be ready: its workers load their kernels, compiled afresh where the
#: domain changed since the install (minutes).
READY_DEADLINE = 300
#: Seconds for the page to show an answer: a prediction, a sweep, a short simulation.
PAGE_DEADLINE = 60

#: The paper's levels for Table 1 (the preset meehan2020) at contact angles 0 and 0.16 rad.
SPL_AT_0 = 115.7
SPL_AT_016 = 121.0


def artifacts() -> Path:
    """Where the screenshot goes: ``$SQUEAL_TEST_ARTIFACTS``, else ``<repo>/test-artifacts``."""
    path = Path(os.environ.get("SQUEAL_TEST_ARTIFACTS") or ROOT / "test-artifacts")
    path.mkdir(parents=True, exist_ok=True)
    return path


def require_browser() -> None:
    """Skip (or, with SQUEAL_TEST_BROWSER=required, fail) without Debian's Chromium."""
    missing = [str(p) for p in (CHROMIUM, CHROMEDRIVER) if not p.is_file()]
    if not missing:
        return
    reason = (
        f"{' and '.join(missing)} missing: install the Debian packages chromium and "
        "chromium-driver (make browser)"
    )
    if os.environ.get("SQUEAL_TEST_BROWSER") == "required":
        pytest.fail(f"SQUEAL_TEST_BROWSER=required, but {reason}")
    pytest.skip(reason)


@pytest.fixture
def service(tmp_path: Path) -> Iterator[str]:
    """A real ``squeal serve`` with two workers on a free port and its own data directory;
    its URL once ``/ready`` answers 200."""
    port = free_port()
    url = f"http://127.0.0.1:{port}"
    log_path = tmp_path / "serve.log"
    env = {**os.environ, "SQUEAL_DATA_DIR": str(tmp_path / "data"), "SQUEAL_WORKERS": "2"}
    env.pop("SQUEAL_API_KEYS", None)  # the default: an open service
    with open(log_path, "wb") as log:
        process = subprocess.Popen(
            [sys.executable, "-m", "service.cli", "serve", "--port", str(port)],
            cwd=ROOT,
            env=env,
            stdout=log,
            stderr=subprocess.STDOUT,
        )
    try:
        deadline = time.monotonic() + READY_DEADLINE
        while True:
            if process.poll() is not None:
                raise RuntimeError(f"squeal serve exited {process.returncode}: {_tail(log_path)}")
            try:
                if httpx.get(f"{url}/ready", timeout=2).status_code == 200:
                    break
            except httpx.TransportError:
                pass  # not listening yet
            if time.monotonic() > deadline:
                raise RuntimeError(
                    f"squeal serve not ready in {READY_DEADLINE} s: {_tail(log_path)}"
                )
            time.sleep(0.1)
        yield url
    finally:
        process.terminate()
        try:
            process.wait(30)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait(10)


def _tail(path: Path, chars: int = 2000) -> str:
    return path.read_text(errors="replace")[-chars:]


@pytest.fixture
def browser(tmp_path: Path) -> Iterator[Any]:
    """Headless Debian Chromium through its own chromedriver. Selenium Manager, which would
    download a browser and a driver, never runs: the driver's path is given."""
    require_browser()
    from selenium import webdriver

    options = webdriver.ChromeOptions()
    options.binary_location = str(CHROMIUM)
    for arg in (
        "--headless=new",
        "--no-sandbox",  # root in a container: Chromium's sandbox cannot start
        "--disable-gpu",
        "--disable-dev-shm-usage",  # a container's /dev/shm is small
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--window-size=1280,1600",
        f"--user-data-dir={tmp_path / 'chromium-profile'}",
    ):
        options.add_argument(arg)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(
        options=options, service=webdriver.ChromeService(executable_path=str(CHROMEDRIVER))
    )
    try:
        yield driver
    finally:
        driver.quit()


def wait_for(
    driver: Any, condition: Callable[[Any], Any], what: str, problem: str | None = None
) -> Any:
    """What ``condition`` gives once true, within PAGE_DEADLINE; else a failure naming
    ``what`` and every problem the page shows, at once where the box ``problem`` shows one."""
    from selenium.common.exceptions import TimeoutException
    from selenium.webdriver.support.ui import WebDriverWait

    def done(d: Any) -> Any:
        return condition(d) or (problem is not None and bool(shown_problems(d, problem)))

    try:
        WebDriverWait(driver, PAGE_DEADLINE, poll_frequency=0.1).until(done)
    except TimeoutException:
        pytest.fail(f"{what} within {PAGE_DEADLINE} s; the page shows {shown_problems(driver)}")
    found = condition(driver)
    if not found:
        pytest.fail(f"{what}: the page shows {shown_problems(driver)}")
    return found


def shown_problems(driver: Any, box: str = "") -> list[str]:
    """The problems the page shows (those of one box where given): id and text of each."""
    selector = f"#{box}:not([hidden])" if box else ".problem:not([hidden])"
    return list(
        driver.execute_script(
            "return [...document.querySelectorAll(arguments[0])]"
            ".map(e => e.id + ': ' + e.innerText)",
            selector,
        )
    )


def spl_shown(driver: Any) -> float | None:
    """The SPL the page shows (its full value, data-value), None while there is none."""
    from selenium.webdriver.common.by import By

    value = driver.find_element(By.ID, "prediction-spl").get_attribute("data-value")
    return float(value) if value else None


def plot_shown(driver: Any, element_id: str) -> bool:
    """The <img> holds a decoded picture (a blob: SVG from the service)."""
    return bool(
        driver.execute_script(
            "const img = document.getElementById(arguments[0]);"
            "return !img.hidden && img.src.startsWith('blob:') && img.complete"
            " && img.naturalWidth > 0;",
            element_id,
        )
    )


def screenshot(driver: Any, path: Path) -> None:
    """The whole page, beyond the window (Chromium's DevTools capture)."""
    import base64

    width, height = driver.execute_script(
        "const e = document.documentElement; return [e.scrollWidth, e.scrollHeight];"
    )
    clip = {"x": 0, "y": 0, "width": width, "height": height, "scale": 1}
    shot = driver.execute_cdp_cmd(
        "Page.captureScreenshot", {"format": "png", "captureBeyondViewport": True, "clip": clip}
    )
    path.write_bytes(base64.b64decode(shot["data"]))


def test_explore_a_case_in_the_browser(browser: Any, service: str) -> None:
    # The browser first: without one the test skips before a server starts.
    from selenium.common.exceptions import WebDriverException
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import Select

    try:
        browser.get(f"{service}/")
        wait_for(
            browser,
            lambda d: d.find_elements(By.CSS_SELECTOR, '#preset option[value="meehan2020"]'),
            "the preset meehan2020 is offered",
        )
        Select(browser.find_element(By.ID, "preset")).select_by_value("meehan2020")
        wait_for(
            browser,
            lambda d: (s := spl_shown(d)) is not None and abs(s - SPL_AT_0) < 0.1,
            f"the SPL of Table 1 at 0 rad, {SPL_AT_0} dB, is shown",
        )
        assert browser.find_element(By.ID, "prediction-squeal").text == "yes"
        # /stability is a request of its own: waited for, not assumed with the SPL.
        wait_for(
            browser,
            lambda d: d.find_element(By.ID, "stability-regime").text == "uncoupled",
            "the stability regime of Table 1 at 0 rad, uncoupled",
        )

        # A value the service refuses: its problem beside the form, the field marked.
        mass = browser.find_element(By.NAME, "wheel.mass")
        mass.clear()
        mass.send_keys("-1")
        problem = wait_for(
            browser,
            lambda d: (p := "".join(shown_problems(d, "case-problem"))) and "-1 kg" in p and p,
            "the refused wheel mass is shown",
        )
        assert "wheel.mass" in problem and "-1 kg is outside" in problem, problem
        assert mass.get_attribute("aria-invalid") == "true"
        assert spl_shown(browser) is None
        mass.clear()
        mass.send_keys("74.5")
        wait_for(
            browser,
            lambda d: (s := spl_shown(d)) is not None and abs(s - SPL_AT_0) < 0.1,
            "the SPL of Table 1 is back",
        )
        assert not shown_problems(browser)
        assert mass.get_attribute("aria-invalid") is None

        angle = browser.find_element(By.NAME, "contact.angle")
        assert angle.get_attribute("id") == "field-contact-angle"
        angle.clear()
        angle.send_keys("0.16")
        wait_for(
            browser,
            lambda d: (s := spl_shown(d)) is not None and abs(s - SPL_AT_016) < 0.1,
            f"the SPL at 0.16 rad, {SPL_AT_016} dB (the paper), is shown",
        )
        wait_for(
            browser,
            lambda d: (
                d.find_element(By.ID, "stability-regime").text == "viscous_coupling"
                and len(d.find_elements(By.CSS_SELECTOR, "#stability-modes tbody tr")) == 2
            ),
            "the stability regime at 0.16 rad, viscous coupling, and its two modes",
        )
        assert browser.find_element(By.ID, "prediction-frequency").text.startswith("110")
        wait_for(
            browser,
            lambda d: plot_shown(d, "sweep-plot"),
            "the sweep plot is shown",
            problem="sweep-problem",
        )
        assert browser.find_element(By.ID, "case-problem").get_attribute("hidden") is not None

        # A scope warning: above 125 dB the analytical model loses accuracy (§3.4).
        attack = browser.find_element(By.NAME, "operation.angle_of_attack")
        attack.clear()
        attack.send_keys("0.03")
        warned = wait_for(
            browser,
            lambda d: "high_spl" in (t := d.find_element(By.ID, "prediction-warnings").text) and t,
            "the prediction's scope warnings are shown",
        )
        assert "high_spl" in warned and "125 dB" in warned, warned
        attack.clear()
        attack.send_keys("0.016")
        wait_for(
            browser,
            lambda d: (s := spl_shown(d)) is not None and abs(s - SPL_AT_016) < 0.1,
            "the SPL at 0.16 rad is back",
        )
        assert browser.find_element(By.ID, "prediction-warnings").text == ""

        # A range the field's bounds refuse: the sweep's problem, its range marked.
        stop = browser.find_element(By.ID, "sweep-stop")
        stop.clear()
        stop.send_keys("9")
        problem = wait_for(
            browser,
            lambda d: (p := "".join(shown_problems(d, "sweep-problem"))) and "9 rad" in p and p,
            "the refused range",
        )
        assert "outside its range" in problem, problem
        assert stop.get_attribute("aria-invalid") == "true"
        stop.clear()
        stop.send_keys("0.3")
        wait_for(browser, lambda d: plot_shown(d, "sweep-plot"), "the sweep plot is back")
        assert stop.get_attribute("aria-invalid") is None

        duration = browser.find_element(By.ID, "simulation-duration")
        # A refused submission: its problem shown, and the button ready for the next one.
        duration.clear()
        duration.send_keys("0")
        browser.find_element(By.ID, "simulate-button").click()
        wait_for(
            browser,
            lambda d: "simulation.duration" in "".join(shown_problems(d, "simulation-problem")),
            "the refused duration is shown",
        )
        wait_for(
            browser,
            lambda d: d.find_element(By.ID, "simulate-button").is_enabled(),
            "the Simulate button is enabled again after a refused submission",
        )
        duration.clear()
        duration.send_keys("1")  # a few ms of work: long enough for the run to settle
        browser.find_element(By.ID, "simulate-button").click()
        wait_for(
            browser,
            lambda d: plot_shown(d, "simulation-plot"),
            "the simulation's plot is shown",
            problem="simulation-problem",
        )
        progress = browser.find_element(By.ID, "simulation-progress")
        assert progress.get_attribute("data-status") == "succeeded"
        assert float(progress.get_attribute("value")) == 1.0
        assert browser.find_element(By.ID, "simulation-spl").text != "–"

        # No script error; the only failed loads the favicon's 404 and the refused mass's 422s.
        errors = [
            entry["message"]
            for entry in browser.get_log("browser")
            if entry["level"] == "SEVERE"
            and "favicon" not in entry["message"]
            and "status of 422" not in entry["message"]
        ]
        assert not errors, errors
    finally:
        try:
            screenshot(browser, artifacts() / "explorer.png")
        except WebDriverException as error:  # a browser gone: the test's own failure says why
            warnings.warn(f"no screenshot: {error.msg}", stacklevel=1)
