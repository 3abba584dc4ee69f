"""Screenshots of what a user sees: a run's HTML report, a comparison and the documentation site's home page,
opened over http in headless Chromium (Debian's chromium and chromium-driver, driven by selenium).

    python docs/screenshots.py          regenerate docs/figures/screens/*.png (from the repository's root)

The browser test (tests/test_browser.py) uses the same helpers and writes its screenshots to a temporary
folder; both also check that every image of a page loads and that the browser logs no error.
"""

from __future__ import annotations

import contextlib
import functools
import http.server
import shutil
import subprocess
import sys
import tempfile
import threading
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "docs" / "figures" / "screens"


def browser_missing() -> str | None:
    """Why no browser test can run here, or None."""
    for exe in ("chromium", "chromedriver"):
        if shutil.which(exe) is None:
            return f"{exe} not found (apt-get install chromium chromium-driver)"
    try:
        import selenium  # noqa: F401
    except ImportError:
        return "selenium not installed (pip install -e '.[dev]')"
    return None


@contextlib.contextmanager
def serve(folder: Path):
    """A local http server on 127.0.0.1 for ``folder``; yields its base URL."""

    class Quiet(http.server.SimpleHTTPRequestHandler):
        def log_message(self, *args) -> None:  # the test's output stays readable
            pass

    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), functools.partial(Quiet, directory=str(folder)))
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        yield f"http://127.0.0.1:{server.server_address[1]}"
    finally:
        server.shutdown()
        server.server_close()


@contextlib.contextmanager
def browser(width: int = 1280, height: int = 1000):
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    opts = webdriver.ChromeOptions()
    opts.binary_location = shutil.which("chromium")
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                f"--window-size={width},{height}", "--hide-scrollbars"):  # fmt: skip
        opts.add_argument(arg)
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(shutil.which("chromedriver")), options=opts)
    try:
        yield driver
    finally:
        driver.quit()


def open_page(driver, url: str) -> dict:
    """Load ``url``; returns its images (``src``, loaded or not) and the browser's error log lines."""
    driver.get(url)
    driver.execute_script("return document.readyState")
    images = driver.execute_script(
        "return Array.from(document.images).map(i => ({src: i.currentSrc.slice(0, 80), alt: i.alt,"
        " loaded: i.complete && i.naturalWidth > 0}));"
    )
    errors = [e["message"] for e in driver.get_log("browser") if e.get("level") == "SEVERE"]
    return {"images": images, "errors": errors, "title": driver.title}


def make_pages(work: Path) -> dict[str, Path]:
    """A run's report, a comparison of two runs and the built site, under ``work``; name -> file to open."""
    scen = ROOT / "scenarios"
    a, b = work / "runs" / "lti_switched_12bit", work / "runs" / "mpc_ukf_switched_12bit"
    for scenario, out in ((scen / "lti_switched_12bit.yaml", a), (scen / "mpc_ukf_switched_12bit.yaml", b)):
        subprocess.run(["cosim", "run", str(scenario), "--quiet", "--figures", "--out", str(out)], check=False)
    subprocess.run(["cosim", "report", str(a), str(b), "--out", str(work / "runs" / "comparison.html")], check=True)
    subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(work / "site")],
        cwd=ROOT,
        check=True,
        capture_output=True,
    )
    return {
        "report": b / "report.html",
        "comparison": work / "runs" / "comparison.html",
        "docs_home": work / "site" / "index.html",
    }


def shoot(pages: dict[str, Path], work: Path, out: Path) -> dict[str, dict]:
    """Open every page over http, screenshot it into ``out``; returns what :func:`open_page` saw per page."""
    out.mkdir(parents=True, exist_ok=True)
    seen = {}
    with serve(work) as base, browser() as driver:
        for name, path in pages.items():
            seen[name] = open_page(driver, f"{base}/{path.relative_to(work).as_posix()}")
            driver.save_screenshot(str(out / f"{name}.png"))
    return seen


def main() -> int:
    why = browser_missing()
    if why:
        print(f"screenshots: {why}", file=sys.stderr)
        return 2
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        seen = shoot(make_pages(work), work, OUT)
    for name, s in seen.items():
        bad = [i["src"] for i in s["images"] if not i["loaded"]]
        print(f"{name}: {len(s['images'])} images, {len(bad)} not loaded, {len(s['errors'])} console errors")
    print(f"wrote {OUT}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
