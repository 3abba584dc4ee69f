"""Reports and the documentation site as a user's browser shows them: served over http, opened in headless
Chromium; every image loads and the browser logs no error. Skipped, with the reason, where no browser is found."""

import importlib.util
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _shots():
    spec = importlib.util.spec_from_file_location("screenshots", ROOT / "docs" / "screenshots.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


SHOTS = _shots()
pytestmark = pytest.mark.skipif(SHOTS.browser_missing() is not None, reason=str(SHOTS.browser_missing()))


@pytest.fixture(scope="module")
def seen(tmp_path_factory):
    work = tmp_path_factory.mktemp("browser")
    return SHOTS.shoot(SHOTS.make_pages(work), work, work / "screens"), work


@pytest.mark.parametrize("page", ["report", "comparison", "docs_home"])
def test_every_image_loads_and_the_console_is_clean(seen, page):
    s = seen[0][page]
    assert s["errors"] == []
    assert s["images"], "no image on the page"
    assert all(i["loaded"] for i in s["images"]), [i["src"] for i in s["images"] if not i["loaded"]]
    if page != "docs_home":
        assert all(len(i["alt"]) > 20 for i in s["images"])  # every figure says what it shows
    assert (seen[1] / "screens" / f"{page}.png").stat().st_size > 10_000


def test_the_check_sees_a_broken_image(tmp_path):
    (tmp_path / "broken.html").write_text("<!doctype html><html><body><img alt='x' src='missing.png'></body></html>")
    with SHOTS.serve(tmp_path) as base, SHOTS.browser() as driver:
        s = SHOTS.open_page(driver, f"{base}/broken.html")
    assert s["images"] and not s["images"][0]["loaded"]
    assert any("missing.png" in e for e in s["errors"])  # the 404 is a console error
