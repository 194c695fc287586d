"""The documentation site (make docs → build/docs) as a reader's browser shows it: served over localhost, the
index, the physics page and notebooks 01 and 02 have their equations typeset by MathJax (served from the build
itself), display equations centred, and their figures loaded. Skipped, with the reason, when the site has not been built (.ci/run builds it first)."""
from __future__ import annotations

import functools
import http.server
import pathlib
import threading

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
SITE = ROOT / "build" / "docs"


@pytest.fixture(scope="module")
def site():
    if not (SITE / "index.html").exists():
        pytest.skip(f"no documentation site at {SITE} (make docs builds it)")
    handler = functools.partial(http.server.SimpleHTTPRequestHandler, directory=str(SITE))
    handler.log_message = lambda *a: None
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    yield f"http://127.0.0.1:{server.server_address[1]}"
    server.shutdown()


def _typeset(page) -> dict:
    """Wait for MathJax to finish the page; count what it typeset, what it could not, and what is left raw."""
    page.wait_for_function("() => window.MathJax && window.MathJax.Hub && window.MathJax.isReady", timeout=30_000)
    page.evaluate("() => new Promise(done => MathJax.Hub.Queue(() => done(true)))")
    return page.evaluate("""() => ({
        typeset: document.querySelectorAll('.MathJax, .MathJax_Display, .MathJax_CHTML, .MathJax_SVG').length,
        errors: document.querySelectorAll('.MathJax_Error, merror, [data-mjx-error]').length,
        // a display equation of the text is centred on its line (the theme's layout is made for MathJax 3;
        // a notebook's LaTeX output is left-aligned, as in JupyterLab)
        offcentre: [...document.querySelectorAll('div.math:not(.output) .MathJax_Display > .MathJax')].filter(e => {
              const r = e.getBoundingClientRect(), p = e.closest('div.math').getBoundingClientRect();
              return Math.abs((r.left + r.right) - (p.left + p.right)) / 2 > 0.05 * p.width; }).length,
        raw: [...document.querySelectorAll('.math')].filter(e => /\\\\\\(|\\\\\\[/.test(e.textContent)
              && !e.querySelector('.MathJax, .MathJax_Display, .MathJax_CHTML, script')).length})""")


def _figures(page) -> list[dict]:
    """Every image of the page's article: its file and whether it loaded (naturalWidth > 0)."""
    page.wait_for_load_state("load")
    return page.evaluate("""() => [...document.querySelectorAll('article img, main img')].map(
        i => ({src: i.getAttribute('src'), loaded: i.complete && i.naturalWidth > 0, width: i.naturalWidth}))""")


@pytest.mark.parametrize("path, min_math, needs_figure", [
    ("index.html", 1, False), ("notebooks/02_profile.html", 5, True),
    ("physics.html", 50, False),                  # the display equations of the model and the methods
    ("notebooks/01_derivation.html", 20, False),  # SymPy's results, shown as LaTeX outputs
])
def test_a_page_has_its_equations_typeset_and_its_figures_loaded(browser, site, shots, path, min_math, needs_figure):
    page = browser.new_page()
    failed = []
    page.on("requestfailed", lambda req: failed.append(req.url))
    page.goto(f"{site}/{path}")
    math = _typeset(page)
    figures = _figures(page)
    page.screenshot(path=str(shots / f"docs-{pathlib.Path(path).stem}.png"), full_page=False)
    assert math["typeset"] >= min_math and not math["errors"] and not math["raw"] and not math["offcentre"], math
    assert all(f["loaded"] for f in figures), [f["src"] for f in figures if not f["loaded"]]
    if needs_figure:
        assert any(f["width"] > 300 for f in figures), figures  # a notebook figure, not an icon
        big = next(i for i, f in enumerate(figures) if f["width"] > 300)
        page.locator("article img, main img").nth(big).scroll_into_view_if_needed()
        page.screenshot(path=str(shots / f"docs-{pathlib.Path(path).stem}-figure.png"))
    # every file of the site itself was there; but MathJax's TeX web fonts, which jupyter-server-mathjax does
    # not ship: the hidden MathML it adds for screen readers names them (the visible equations use STIX-Web)
    missing = [u for u in failed if u.startswith(site) and "/_static/mathjax/fonts/HTML-CSS/TeX/" not in u]
    assert not missing, missing
    page.close()
