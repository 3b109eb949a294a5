"""The control-station page in a real browser: ``stereors serve`` on a synthetic source (a
subprocess on a free loopback port), Debian's chromium driven headless by selenium through
chromium-driver (``make browser`` installs both). The page must show every view as a
non-empty image and the frame rate, take a matcher change from its panel and show a
different disparity, refuse a bad value with a message, and download a map that
``OccupancyGrid.load`` reads. A screenshot is kept in ``test-artifacts/station/`` (or
``$STEREORS_TEST_ARTIFACTS``) for a person to look at."""

from __future__ import annotations

import json
import os
import queue
import re
import shutil
import subprocess
import sys
import threading
import time
import zipfile
from pathlib import Path

import pytest

from stereors import StereoBM
from stereors.maps.occupancy import OccupancyGrid

REPO = Path(__file__).resolve().parents[1]
ARTIFACTS = Path(os.environ.get("STEREORS_TEST_ARTIFACTS", REPO / "test-artifacts")) / "station"
CHROMIUM, CHROMEDRIVER = shutil.which("chromium"), shutil.which("chromedriver")
VIEWS = ("left", "disparity", "depth", "ged", "occupancy", "objects", "gap", "terrain")
START_TIMEOUT_S = 30
WAIT_S = 20


class Server:
    """``stereors serve`` started in the background; :meth:`url` waits for the address it prints."""

    def __init__(self, cmd: list[str]) -> None:
        self.proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=REPO)
        self.lines: queue.Queue[str] = queue.Queue()
        self.output: Path | None = None
        self.pump = threading.Thread(target=self._pump, daemon=True)
        self.pump.start()

    def _pump(self) -> None:
        assert self.proc.stdout is not None
        for line in self.proc.stdout:
            self.lines.put(line)

    def url(self, timeout: float = START_TIMEOUT_S) -> str:
        deadline = time.monotonic() + timeout
        seen = []
        while time.monotonic() < deadline:
            try:
                line = self.lines.get(timeout=0.5)
            except queue.Empty:
                if self.proc.poll() is not None:
                    break
                continue
            seen.append(line)
            m = re.search(r"open (http://127\.0\.0\.1:\d+/\S*)", line)
            if m:
                return m.group(1)
        self.stop()
        err = self.proc.stderr.read() if self.proc.stderr else ""
        raise AssertionError(f"stereors serve printed no address in {timeout} s: {''.join(seen)!r}\n{err}")

    def stop(self) -> None:
        if self.proc.poll() is not None:
            return
        self.proc.terminate()
        try:
            self.proc.wait(10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait(5)
        self.pump.join(5)  # it has read the output to its end
        for stream in (self.proc.stdout, self.proc.stderr):
            if stream is not None:
                stream.close()


@pytest.fixture
def server(tmp_path):
    # Four rendered frames replayed at 15 fps with every step on; the server starts while
    # the browser does (the url is read in the test).
    s = Server([sys.executable, "-m", "stereors.cli", "serve", "synthetic:4", "--loop", "--port", "0", "--fps", "15",
                "--max-fps", "8", "--steps", *VIEWS[1:], "-o", str(tmp_path / "session")])  # fmt: skip
    s.output = tmp_path / "session"
    try:
        yield s
    finally:
        s.stop()


@pytest.fixture
def browser(tmp_path):
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    assert CHROMIUM and CHROMEDRIVER, "needs Debian's chromium and chromium-driver: run `make browser`"
    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                "--window-size=1400,2000", "--no-first-run", "--disable-extensions"):  # fmt: skip
        options.add_argument(arg)
    downloads = tmp_path / "downloads"
    downloads.mkdir()
    options.add_experimental_option(
        "prefs", {"download.default_directory": str(downloads), "download.prompt_for_download": False}
    )
    driver = webdriver.Chrome(options=options, service=Service(CHROMEDRIVER))
    driver.set_page_load_timeout(WAIT_S)
    driver.set_script_timeout(WAIT_S)
    driver.downloads = downloads  # type: ignore[attr-defined]
    try:
        yield driver
    finally:
        driver.quit()


def wait_for(driver, condition, what: str, timeout: float = WAIT_S):
    from selenium.common.exceptions import TimeoutException
    from selenium.webdriver.support.ui import WebDriverWait

    try:
        return WebDriverWait(driver, timeout, poll_frequency=0.2).until(lambda d: condition(d))
    except TimeoutException:
        ARTIFACTS.mkdir(parents=True, exist_ok=True)
        driver.save_screenshot(str(ARTIFACTS / "station_failure.png"))
        raise AssertionError(f"timed out after {timeout} s waiting for {what}") from None


# What a person sees in each view's picture: its size once loaded, and the spread of its
# pixel values (a blank picture has none).
PICTURE = """
const img = document.querySelector('#view-' + arguments[0] + ' .frame img');
if (!img || !img.src || !img.complete || img.naturalWidth === 0) return null;
const c = document.createElement('canvas');
c.width = img.naturalWidth; c.height = img.naturalHeight;
const g = c.getContext('2d'); g.drawImage(img, 0, 0);
const px = g.getImageData(0, 0, c.width, c.height).data;
let sum = 0, sq = 0, n = 0;
for (let i = 0; i < px.length; i += 16) { const v = (px[i] + px[i + 1] + px[i + 2]) / 3; sum += v; sq += v * v; n++; }
const mean = sum / n;
return {w: c.width, h: c.height, mean: mean, std: Math.sqrt(Math.max(0, sq / n - mean * mean)),
        frame: Number(img.closest('figure').dataset.frame)};
"""


def picture(driver, view: str):
    return driver.execute_script(PICTURE, view)


def frame_params(driver) -> dict:
    text = driver.execute_script("return document.querySelector('#view-disparity').dataset.matcherParams || '{}'")
    return json.loads(text)


def valid_fraction(driver) -> float:
    return float(
        driver.execute_script("return Number(document.querySelector('#view-disparity').dataset.validFraction)")
    )


def test_the_station_page_in_headless_chromium(server, browser):
    from selenium.webdriver.common.by import By

    t0 = time.monotonic()
    browser.get(server.url())

    # Every view shows a non-empty picture, and the frame rate is on the page.
    def all_pictures(d):
        found = {v: picture(d, v) for v in VIEWS}
        return found if all(found.values()) else None

    pictures = wait_for(browser, all_pictures, "every view to show a picture")
    for view, p in pictures.items():
        assert p["w"] >= 100 and p["h"] >= 75 and p["std"] > 2.0, (view, p)
    wait_for(browser, lambda d: re.fullmatch(r"\d+\.\d", d.find_element(By.ID, "fps").text), "the fps to show")
    assert float(browser.find_element(By.ID, "fps").text) > 0
    assert re.fullmatch(r"\d+", browser.find_element(By.ID, "latency").text)
    assert re.fullmatch(r"\d+", browser.find_element(By.ID, "dropped").text)
    bar = browser.find_element(By.CSS_SELECTOR, "#view-disparity .ticks").text
    assert "px" in bar and "m" in browser.find_element(By.CSS_SELECTOR, "#view-depth .ticks").text
    assert "m" in browser.find_element(By.CSS_SELECTOR, "#view-occupancy .info").text

    # A bad value: a clear message on the page, and the matcher keeps what it had.
    block = browser.find_element(By.CSS_SELECTOR, "#matcher-params input[name=blockSize]")
    original_block = block.get_attribute("value")
    block.clear()
    block.send_keys("4")
    browser.find_element(By.ID, "matcher-apply").click()
    message = browser.find_element(By.ID, "matcher-message")
    wait_for(browser, lambda d: "error" in message.get_attribute("class") and "blockSize" in message.text,
             "the error message")  # fmt: skip
    assert f"blockSize is still {original_block}" in message.text, message.text
    block.clear()
    block.send_keys(original_block)

    # A good value: the disparity changes within a few frames (each frame says which settings
    # computed it). A much wider window matches far fewer pixels of this scene.
    before = valid_fraction(browser)
    block.clear()
    block.send_keys("41")
    browser.find_element(By.ID, "matcher-apply").click()
    wait_for(browser, lambda d: "ok" in message.get_attribute("class"), "the change to be applied")
    wait_for(browser, lambda d: frame_params(d).get("blockSize") == 41, "a frame computed with the new setting")
    after = valid_fraction(browser)
    assert after < 0.75 * before, (before, after)

    # The map download loads as a map_server map.
    browser.find_element(By.ID, "download-map").click()
    zip_path = browser.downloads / "stereors_map.zip"
    wait_for(
        browser, lambda d: zip_path.is_file() and not list(browser.downloads.glob("*.crdownload")), "the map download"
    )
    with zipfile.ZipFile(zip_path) as z:
        z.extractall(browser.downloads)
    grid = OccupancyGrid.load(browser.downloads / "stereors_map.yaml")
    assert grid.data.size > 0 and grid.resolution > 0
    # The synthetic source's camera mounting gives the floor: the map has known cells.
    assert int((grid.data >= 0).sum()) > 10, "the occupancy map is all unknown"

    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    shot = ARTIFACTS / "station.png"
    assert browser.save_screenshot(str(shot)) and shot.stat().st_size > 10_000
    assert time.monotonic() - t0 < 60

    # Stopped (SIGTERM, as Ctrl-C), the server leaves the session's settings and map behind.
    server.stop()
    assert server.proc.returncode == 0
    assert StereoBM.load(server.output / "matcher.yml").getBlockSize() == 41
    assert OccupancyGrid.load(server.output / "map.yaml").data.size > 0
    assert (server.output / "snapshot.png").stat().st_size > 10_000
