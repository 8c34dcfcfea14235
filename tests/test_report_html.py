"""report.html in a real browser: headless Chromium (Debian's chromium + chromium-driver) driven by Selenium.

The page comes from a smoke-suite run of ``python -m eval`` (plots and GIFs on; ``smoke["a"]`` of
tests/smoke_runs.py, which tests/test_eval.py reads too).  Checked: no SEVERE
console entry, every <img> decoded (naturalWidth > 0), every table has body rows, a click on a numeric
column header sorts the rows by it (ascending, then descending), and a screenshot is not blank (its
grey levels vary).  ``make test`` installs the browser first (tests/install_browser.sh); where it cannot
be installed the test skips and says so.
"""
import io
import shutil

import numpy as np
import pytest



def _browser():
    chrome, driver = shutil.which("chromium"), shutil.which("chromedriver")
    if not (chrome and driver):
        pytest.skip("Chromium not installed (needs Debian's chromium and chromium-driver): run "
                    "`sh tests/install_browser.sh` as root, or `make test`, which does")
    webdriver = pytest.importorskip("selenium.webdriver", reason="selenium missing: pip install -r requirements.txt")
    from selenium.webdriver.chrome.service import Service
    opts = webdriver.ChromeOptions()
    opts.binary_location = chrome
    for a in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--window-size=1400,1000",
              "--allow-file-access-from-files"):
        opts.add_argument(a)
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    return webdriver.Chrome(service=Service(driver), options=opts)


@pytest.fixture(scope="module")
def page(smoke):
    out = smoke["dir"] / "a"   # the smoke run with plots and GIFs (tests/smoke_runs.py), shared with test_eval
    driver = _browser()
    driver.get((out / "report.html").as_uri())
    yield driver, out
    driver.quit()


def test_report_html_is_self_contained(page):
    _, out = page
    text = (out / "report.html").read_text()
    assert "http://" not in text and "https://" not in text      # no CDN, no network
    assert 'src="plots/' in text and 'src="gifs/' in text         # the figures beside it, linked relatively
    assert (out / "report.md").read_text().split("\n## ")[1].startswith("Who wins")


def test_no_console_errors(page):
    driver, _ = page
    severe = [e for e in driver.get_log("browser") if e["level"] == "SEVERE"]
    assert severe == []


def test_every_image_loads(page):
    driver, out = page
    imgs = driver.execute_script(
        "return Array.from(document.images).map(i => [i.getAttribute('src'), i.complete, i.naturalWidth]);")
    assert len(imgs) >= 6, imgs          # trajectories, bars per scenario, the aggregates, GIFs per controller
    assert [i for i in imgs if not (i[1] and i[2] > 0)] == []


def test_every_table_has_rows(page):
    driver, _ = page
    rows = driver.execute_script(
        "return Array.from(document.querySelectorAll('table')).map(t => t.tBodies.length ? t.tBodies[0].rows.length : 0);")
    assert len(rows) >= 4 and min(rows) >= 1, rows


def _column(driver, t, col):
    return driver.execute_script(
        "return Array.from(document.querySelectorAll('table')[arguments[0]].tBodies[0].rows)"
        ".map(r => r.cells[arguments[1]].textContent);", t, col)


def test_clicking_a_header_sorts_the_table(page):
    from selenium.webdriver.common.by import By
    driver, _ = page
    tables = driver.find_elements(By.TAG_NAME, "table")
    # the first table with a column of numbers (2+ rows) that is not already sorted
    for t, table in enumerate(tables):
        heads = table.find_elements(By.CSS_SELECTOR, "thead th")
        for col, th in enumerate(heads):
            vals = _column(driver, t, col)
            try:
                nums = [float(v.replace("*", "").split()[0]) for v in vals]
            except (ValueError, IndexError):
                continue
            if len(nums) >= 2 and nums != sorted(nums) and len(set(nums)) > 1:
                break
        else:
            continue
        break
    else:
        pytest.fail("no table with a numeric, unsorted column of 2+ rows to sort")
    th.click()
    up = [float(v.replace("*", "").split()[0]) for v in _column(driver, t, col)]
    assert up == sorted(nums)
    th.click()
    down = [float(v.replace("*", "").split()[0]) for v in _column(driver, t, col)]
    assert down == sorted(nums, reverse=True)


def test_screenshot_is_not_blank(page):
    from PIL import Image
    driver, out = page
    driver.execute_script("window.scrollTo(0, 0);")
    png = driver.get_screenshot_as_png()
    (out / "report_screenshot.png").write_bytes(png)
    grey = np.asarray(Image.open(io.BytesIO(png)).convert("L"), dtype=float)
    assert grey.shape[0] >= 500 and grey.shape[1] >= 1000
    # a white page has std 0; text on white about 20-40 grey levels: measured 30+ on this report
    assert grey.std() > 10.0, grey.std()
    assert (grey < 128).mean() > 0.01        # dark pixels: text drawn, not only a background colour
