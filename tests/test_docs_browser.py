"""The built documentation as a reader sees it: headless Chromium, no network.

Each top-level page of ``docs/_build/html`` is served from 127.0.0.1 and
opened in Debian's Chromium through Selenium and Debian's chromedriver, with
every host name but the local one unresolvable, so a page that needs the
network (a CDN's MathJax, a web font) fails here as it would for a reader
offline. Checked on each page: its formulas are typeset (MathJax output in
every formula, no raw ``\\(`` or ``\\[`` left, no MathJax error), no error is
painted by the theme (Furo's CSS writes an ``ERROR: ...`` box before a
``.. contents::``) or left by docutils, no script error or failed load is
logged, and nothing was fetched from elsewhere. A screenshot of each page is
kept in ``docs/_build/screenshots/`` (CI artefacts).

Skipped when the docs are not built, or Selenium, Chromium or chromedriver is
missing; ``.ci/run`` sets ``PPFCTL_DOCS_BROWSER=required``, which turns those
skips into failures. ``PPFCTL_CHROMIUM`` and ``PPFCTL_CHROMEDRIVER`` override
the binaries.
"""
from __future__ import annotations

import functools
import http.server
import os
import shutil
import threading
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
HTML = Path(os.environ.get("PPFCTL_DOCS_HTML", DOCS / "_build" / "html"))
SHOTS = HTML.parent / "screenshots"
REQUIRED = os.environ.get("PPFCTL_DOCS_BROWSER", "").strip().lower() == "required"


def _unavailable(reason: str) -> None:
    if REQUIRED:
        pytest.fail(f"PPFCTL_DOCS_BROWSER=required but {reason}", pytrace=False)
    pytest.skip(reason, allow_module_level=True)


def _binary(env: str, *names: str) -> str | None:
    if os.environ.get(env):
        return os.environ[env]
    return next((shutil.which(n) for n in names if shutil.which(n)), None)


if not (HTML / "index.html").is_file():
    _unavailable(f"documentation not built ({HTML} has no index.html)")
try:
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service
except ImportError:
    _unavailable("selenium is not installed (pip install '.[docs]')")
CHROMIUM = _binary("PPFCTL_CHROMIUM", "chromium", "chromium-browser")
CHROMEDRIVER = _binary("PPFCTL_CHROMEDRIVER", "chromedriver")
if CHROMIUM is None or CHROMEDRIVER is None:
    _unavailable("Chromium or chromedriver not found "
                 "(apt-get install chromium chromium-driver)")


def top_level_pages() -> list[str]:
    """Docnames a reader reaches from the landing page's table of contents."""
    docs = sorted(p.stem for p in DOCS.iterdir() if p.suffix in (".rst", ".md"))
    return docs + ["user_guide/index", "auto_examples/index"]


# Run in the page once it has loaded: waits for MathJax's typesetting, then
# reports what the reader sees.
_INSPECT = r"""
const done = arguments[arguments.length - 1];
const report = () => {
  const formulas = Array.from(document.querySelectorAll('.math'));
  const text = (() => {
    const body = document.body.cloneNode(true);
    body.querySelectorAll('pre, code, script, style, mjx-container')
        .forEach(e => e.remove());
    return body.textContent;
  })();
  const painted = [];
  for (const el of document.querySelectorAll('body *')) {
    for (const pseudo of ['::before', '::after']) {
      const c = getComputedStyle(el, pseudo).content;
      if (c && /ERROR|WARNING/.test(c)) painted.push(c.slice(0, 120));
    }
  }
  done({
    mathjax: typeof window.MathJax === 'object' && !!window.MathJax.startup,
    formulas: formulas.length,
    typeset: formulas.filter(e => e.querySelector('mjx-container')).length,
    merror: document.querySelectorAll('mjx-merror').length,
    raw: (text.match(/\\[(\[]/g) || []).length,
    painted: painted,
    messages: Array.from(document.querySelectorAll('.system-message, .problematic'))
                   .map(e => e.textContent.trim().slice(0, 120)),
    resources: performance.getEntriesByType('resource').map(r => r.name),
  });
};
if (window.MathJax && MathJax.startup && MathJax.startup.promise) {
  MathJax.startup.promise.then(report, report);
} else {
  report();
}
"""


class _Quiet(http.server.SimpleHTTPRequestHandler):
    def log_message(self, *args):
        pass


@pytest.fixture(scope="module")
def site():
    server = http.server.ThreadingHTTPServer(
        ("127.0.0.1", 0), functools.partial(_Quiet, directory=str(HTML)))
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{server.server_address[1]}/"
    server.shutdown()
    server.server_close()


@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    opts = webdriver.ChromeOptions()
    opts.binary_location = CHROMIUM
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-quic",
                "--no-first-run", "--disable-background-networking",
                "--disable-component-update", "--disable-sync",
                "--disable-dev-shm-usage", "--window-size=1280,1800",
                f"--user-data-dir={tmp_path_factory.mktemp('chromium-profile')}",
                # the network is off: only the local server resolves
                "--host-resolver-rules=MAP * ~NOTFOUND, EXCLUDE 127.0.0.1"):
        opts.add_argument(arg)
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(executable_path=CHROMEDRIVER), options=opts)
    driver.set_script_timeout(60)
    driver.set_page_load_timeout(60)
    SHOTS.mkdir(parents=True, exist_ok=True)
    yield driver
    driver.quit()


@pytest.mark.parametrize("doc", top_level_pages())
def test_page_renders_offline(doc, site, browser):
    page = HTML / f"{doc}.html"
    assert page.is_file(), f"{doc}: not built"
    browser.get_log("browser")  # drop what the previous page logged
    browser.get(site + f"{doc}.html")
    seen = browser.execute_async_script(_INSPECT)
    browser.save_screenshot(str(SHOTS / f"{doc.replace('/', '--')}.png"))
    log = [e["message"] for e in browser.get_log("browser")
           if e["level"] in ("SEVERE", "WARNING") and "favicon.ico" not in e["message"]]

    if seen["formulas"]:
        assert seen["mathjax"], f"{doc}: {seen['formulas']} formulas but MathJax did not load"
    assert seen["typeset"] == seen["formulas"], \
        f"{doc}: {seen['formulas'] - seen['typeset']} of {seen['formulas']} formulas not typeset"
    assert seen["raw"] == 0, f"{doc}: {seen['raw']} raw LaTeX delimiters in the text"
    assert seen["merror"] == 0, f"{doc}: {seen['merror']} MathJax errors"
    assert not seen["painted"], f"{doc}: the theme paints {seen['painted']}"
    assert not seen["messages"], f"{doc}: docutils messages {seen['messages']}"
    assert not log, f"{doc}: console: {log}"
    elsewhere = [r for r in seen["resources"] if not r.startswith(site)]
    assert not elsewhere, f"{doc}: fetched from elsewhere: {elsewhere}"


def test_landing_page_shows_findings_before_the_contents(site, browser):
    browser.get(site + "index.html")
    order = browser.execute_script(r"""
        const main = document.querySelector('article') || document.body;
        const img = main.querySelector('img');
        const toc = main.querySelector('.toctree-wrapper');
        const rel = (a, b) => a && b && !!(a.compareDocumentPosition(b)
                                           & Node.DOCUMENT_POSITION_FOLLOWING);
        return {img: !!img, toc: !!toc, loaded: !!img && img.complete && img.naturalWidth > 0,
                before: rel(img, toc)};
    """)
    assert order["img"] and order["toc"], order
    assert order["loaded"], "the landing page's figure did not load"
    assert order["before"], "the figure comes after the table of contents"
