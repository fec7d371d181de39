"""The report's tests' real headless browser (Debian's chromium driven by
chromium-driver through selenium), which opens a page and says what it saw.

With CI=true a missing browser, driver or selenium FAILS the test, since `make test`
installs them (as `support.engines.need` does for the engines); elsewhere the test skips.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from contextlib import contextmanager
from pathlib import Path

import pytest

CHROMIUM = "/usr/bin/chromium"
CHROMEDRIVER = "/usr/bin/chromedriver"
# no network here: without these chromium keeps trying to reach its services, and the
# refused connections show as errors
FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
         "--no-first-run", "--disable-background-networking", "--disable-component-update",
         "--disable-sync")
WINDOW = (1400, 1000)  # px


def browser_missing() -> str | None:
    """Why the browser test cannot run here, or None."""
    try:
        import selenium  # noqa: F401
    except ImportError:
        return "selenium is not installed (pip install selenium; the test extra)"
    for path, package in ((CHROMIUM, "chromium"), (CHROMEDRIVER, "chromium-driver")):
        if shutil.which(path) is None:
            return f"{path} not found (Debian package {package}; make test installs it)"
    return None


def need_browser():
    why = browser_missing()
    if why is None:
        return
    if os.environ.get("CI") == "true":
        pytest.fail(f"CI=true but the browser test cannot run: {why}")
    pytest.skip(why)


@contextmanager
def chromium():
    """A headless chromium with a new, empty profile, logging the page's console."""
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    with tempfile.TemporaryDirectory(prefix="bedload-chromium-") as profile:
        options = webdriver.ChromeOptions()
        options.binary_location = CHROMIUM
        for flag in FLAGS:
            options.add_argument(flag)
        options.add_argument(f"--user-data-dir={profile}")
        options.add_argument(f"--window-size={WINDOW[0]},{WINDOW[1]}")
        options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
        driver = webdriver.Chrome(service=Service(CHROMEDRIVER), options=options)
        try:
            yield driver
        finally:
            driver.quit()


IMAGES = """return Array.from(document.images).map(
    i => ({src: i.src.slice(0, 40), complete: i.complete, width: i.naturalWidth}));"""
PAGE_HEIGHT = "return document.documentElement.scrollHeight;"


def open_page(driver, page: Path, screenshot: Path) -> dict:
    """Load `page` (a file), wait for it, and return what the browser saw: the title,
    the images (loaded, natural width), the console log, the sections' ids, the page
    height; writes a PNG of the whole page to `screenshot`."""
    import base64

    driver.get(Path(page).resolve().as_uri())
    driver.execute_script("return document.readyState")
    images = driver.execute_script(IMAGES)
    height = driver.execute_script(PAGE_HEIGHT)
    shot = driver.execute_cdp_cmd("Page.captureScreenshot",
                                  {"format": "png", "captureBeyondViewport": True})
    screenshot.write_bytes(base64.b64decode(shot["data"]))
    sections = driver.execute_script(
        "return Array.from(document.querySelectorAll('main > section')).map(s => s.id);")
    return dict(title=driver.title, images=images, log=driver.get_log("browser"),
                sections=sections, height=height)
