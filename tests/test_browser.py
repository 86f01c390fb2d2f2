"""The HTML reports in a real browser (headless Chromium): no console errors, every picture decoded, the tables
there, nothing wider than a 1366 px laptop screen, summary before pictures before tables; screenshots kept."""
from __future__ import annotations

import pytest
from browser import open_page
from demo_run import flown_demo, smoke_batch

pytestmark = [pytest.mark.flight, pytest.mark.browser, pytest.mark.slow]

@pytest.fixture(scope="module")
def flight(tmp_path_factory):
    return flown_demo(tmp_path_factory)


@pytest.fixture(scope="module")
def batch(tmp_path_factory):
    return smoke_batch(tmp_path_factory)


def check_page(result, images: int, tables: int):
    assert result.console_errors == []
    assert len(result.image_sizes) == images and result.incomplete_images == []
    assert all(w > 0 and h > 0 for w, h in result.image_sizes), result.image_sizes
    assert result.table_count >= tables
    assert result.overflow_px == 0, f"page is {result.overflow_px} px wider than the screen"
    assert result.screenshot.stat().st_size > 10_000


def test_flight_report_in_chromium(flight):
    result = open_page(flight / "report.html", flight / "report-screenshot.png")
    check_page(result, images=3, tables=5)           # map + a height profile per glider; summary, legs, thermals
    order = result.order
    assert order[0] == "Summary" and order[1] == "table"
    assert order.index("Map and height profiles") < order.index("img:report_map.png") < order.index("Glider g1")
    assert all(item.startswith("img:") for item in order[order.index("Map and height profiles") + 1:][:3])
    assert "img:" not in "".join(order[order.index("Glider g1"):])


def test_batch_report_in_chromium(batch):
    result = open_page(batch / "batch-report.html", batch / "batch-report-screenshot.png")
    check_page(result, images=1, tables=2)
    assert result.order == ["Summary", "table", "Risk picture", "table", "Distributions", "img:distributions", "Worst runs",
                            "table"]
