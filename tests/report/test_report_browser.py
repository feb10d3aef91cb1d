"""``report.html`` opened in a real browser: headless Chromium (Debian's ``chromium`` package,
driven by Playwright) loads it from disk with no console error, decodes every figure to a
non-zero size and lays out every table.

``.ci/run`` installs the browser when ``/usr/bin/chromium`` is missing; where it cannot, these
tests skip, naming what is missing. A page with a broken and a missing image shows that the
check sees both.
"""
import base64
import re
import shutil
from pathlib import Path

import pytest

from bellerophon import cli
from synthetic import make_campaign_dir

CHROMIUM = Path("/usr/bin/chromium")
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
        "--disable-component-update", "--disable-sync", "--no-first-run"]


@pytest.fixture(scope="module")
def browser():
    playwright = pytest.importorskip("playwright.sync_api", reason="Playwright for Python is not installed "
                                     "(pip install -e '.[test]')")
    if not CHROMIUM.exists():
        pytest.skip(f"no {CHROMIUM}: install Debian's chromium package (apt-get install chromium)")
    with playwright.sync_playwright() as p:
        chromium = p.chromium.launch(executable_path=str(CHROMIUM), args=ARGS)
        yield chromium
        chromium.close()


def open_page(browser, path):
    """Load ``path`` and return what the browser saw: console errors, uncaught page errors,
    failed requests, every image (source start, whether ``decode()`` succeeded, natural width
    and height) and every table (rows, rendered height)."""
    page = browser.new_page()
    seen = {"console": [], "page": [], "failed": []}
    page.on("console", lambda m: m.type == "error" and seen["console"].append(m.text))
    page.on("pageerror", lambda e: seen["page"].append(str(e)))
    page.on("requestfailed", lambda r: seen["failed"].append(r.url[:80]))
    page.goto(path.as_uri(), wait_until="load")
    seen["images"] = page.evaluate("""Promise.all([...document.images].map(i => i.decode().then(
        () => true, () => false).then(decoded => ({src: i.getAttribute("src").slice(0, 40), decoded,
        width: i.naturalWidth, height: i.naturalHeight}))))""")
    seen["tables"] = page.evaluate("""[...document.querySelectorAll("table")].map(t => ({
        rows: t.querySelectorAll("tbody tr").length, height: t.getBoundingClientRect().height}))""")
    page.close()
    return seen


def _broken(seen):
    return [i for i in seen["images"] if not (i["decoded"] and i["width"] > 0 and i["height"] > 0)]


@pytest.fixture(scope="module")
def report_html(tmp_path_factory):
    run_dir = tmp_path_factory.mktemp("browser") / "mc"
    make_campaign_dir(run_dir, n=60, history_runs=3)
    assert cli.main(["report", str(run_dir)]) == 0
    return run_dir / "report" / "report.html"


def test_the_report_opens_in_chromium_with_every_figure_decoded_and_every_table(browser, report_html):
    seen = open_page(browser, report_html)
    assert seen["console"] == [] and seen["page"] == [] and seen["failed"] == [], seen
    pngs = sorted(report_html.parent.glob("*.png"))
    assert len(seen["images"]) == len(pngs) > 10
    assert _broken(seen) == []
    text = report_html.read_text(encoding="utf-8")
    assert len(seen["tables"]) == text.count("<table") >= 3
    assert all(t["rows"] > 0 and t["height"] > 0 for t in seen["tables"]), seen["tables"]


def test_the_browser_check_sees_a_broken_and_a_missing_image(browser, report_html, tmp_path):
    """The same report with one figure's PNG cut inside its header and one image pointing at a
    file that does not exist: both are reported, the missing file also as a console error. (A PNG
    cut after its header is still drawn, partly, by Chromium: the browser calls it decoded.)"""
    shutil.copytree(report_html.parent, tmp_path / "report")
    page = tmp_path / "report" / "report.html"
    text = page.read_text(encoding="utf-8")
    uris = re.findall(r'src="(data:image/png;base64,[^"]+)"', text)
    cut = base64.b64encode(base64.b64decode(uris[0].split(",", 1)[1])[:20]).decode()
    text = text.replace(uris[0], "data:image/png;base64," + cut).replace(uris[1], "no-such-figure.png")
    page.write_text(text, encoding="utf-8")
    seen = open_page(browser, page)
    assert len(_broken(seen)) == 2, seen["images"]
    assert any("ERR_FILE_NOT_FOUND" in line for line in seen["console"]), seen["console"]
