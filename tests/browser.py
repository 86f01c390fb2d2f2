"""Opening our HTML pages in a real browser (headless Chromium driven by Playwright) for the browser tests.

The browser is Debian's ``chromium`` package: Playwright's own browser download needs a host this project cannot
reach, so ``.ci/run`` installs the package and this helper finds it. A missing browser fails the test with the
command that installs it rather than skipping, so that CI cannot pass without having looked at the pages.
"""
from __future__ import annotations

import os
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path

import pytest

VIEWPORT = {"width": 1366, "height": 768}          # a common laptop screen
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync"]
IMAGES = "Array.from(document.images).map(i => [i.complete, i.naturalWidth, i.naturalHeight, i.alt])"
ORDER = ("Array.from(document.querySelectorAll('h2, img, table')).map("
         "e => e.tagName === 'H2' ? e.textContent : e.tagName === 'IMG' ? 'img:' + e.alt : 'table')")


def chromium_path() -> str:
    """The Chromium executable: ``$CHROMIUM``, ``/usr/bin/chromium``, or ``chromium`` on PATH; else the test
    fails saying how to install it."""
    for candidate in (os.environ.get("CHROMIUM"), "/usr/bin/chromium", shutil.which("chromium"),
                      shutil.which("chromium-browser")):
        if candidate and os.access(candidate, os.X_OK):
            return candidate
    pytest.fail("no Chromium found for the browser tests: run `apt-get install chromium` (Debian; .ci/run does "
                "this) or set CHROMIUM to a Chromium executable", pytrace=False)


def _playwright():
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        pytest.fail("the browser tests need Playwright: pip install -e '.[test]'", pytrace=False)
    return sync_playwright


@dataclass(frozen=True)
class PageCheck:
    console_errors: list[str]
    image_sizes: list[tuple[int, int]]
    incomplete_images: list[str]
    table_count: int
    screenshot: Path
    overflow_px: int             # how far the page is wider than the viewport (0: no horizontal scrolling)
    order: list[str]             # h2 headings, images (by alt) and tables ("table"), in document order


def open_page(path: str | Path, screenshot: str | Path | None = None) -> PageCheck:
    """Load a local HTML file at 1366x768 and report console errors (and page errors and failed loads), the
    natural size of every image, the number of tables; save a full-page screenshot beside it (or at
    ``screenshot``)."""
    path = Path(path).resolve()
    shot = Path(screenshot) if screenshot else path.with_suffix(".png")
    errors: list[str] = []
    with _playwright()() as p, tempfile.TemporaryDirectory(prefix="chromium-profile-") as profile:
        context = p.chromium.launch_persistent_context(profile, executable_path=chromium_path(), headless=True,
                                                       args=ARGS, viewport=VIEWPORT)
        try:
            page = context.new_page()
            page.on("console", lambda m: errors.append(f"console: {m.text}") if m.type == "error" else None)
            page.on("pageerror", lambda e: errors.append(f"page error: {e}"))
            page.on("requestfailed", lambda r: errors.append(f"failed to load {r.url}: {r.failure}"))
            page.goto(path.as_uri(), wait_until="load")
            images = page.evaluate(IMAGES)
            tables = page.evaluate("document.querySelectorAll('table').length")
            overflow = page.evaluate("document.documentElement.scrollWidth - window.innerWidth")
            order = page.evaluate(ORDER)
            page.screenshot(path=str(shot), full_page=True)
        finally:
            context.close()
    return PageCheck(errors, [(w, h) for _, w, h, _ in images], [alt for done, _, _, alt in images if not done],
                     int(tables), shot, max(int(overflow), 0), list(order))
