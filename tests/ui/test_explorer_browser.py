"""The explorer of notebooks/11_explorer.ipynb in a real browser: JupyterLab in headless Chromium runs the
notebook's widget cell, a person drags the φ slider and types a value into its readout, and the figure follows.

Kernel-side tests (tests/interfaces/test_explorer.py) see the Output widget's data change; only a browser sees whether the
front end shows it (issue 15: the figure once stayed at φ = 2.5 while the status line moved on).
"""
from __future__ import annotations

import base64
import json
import pathlib
import time

ROOT = pathlib.Path(__file__).resolve().parents[2]
NOTEBOOK = ROOT / "notebooks" / "11_explorer.ipynb"


def _widget_cell_source() -> str:
    """The source of the notebook's cell that builds the explorer (run as it is, not a copy of it)."""
    nb = json.loads(NOTEBOOK.read_text())
    cells = ["".join(c["source"]) for c in nb["cells"] if c["cell_type"] == "code" and "explorer(" in "".join(c["source"])]
    assert len(cells) == 1, "notebook 11 should have one cell that calls explorer(...)"
    return cells[0]


def _write_notebook(folder, source: str) -> str:
    """A notebook with only ``source`` and no stored outputs or widget state (a stored figure could pass for a
    drawn one)."""
    nb = {"cells": [{"cell_type": "code", "execution_count": None, "id": "explorer", "metadata": {}, "outputs": [],
                     "source": source}],
          "metadata": {"kernelspec": {"display_name": "Python 3", "language": "python", "name": "python3"}},
          "nbformat": 4, "nbformat_minor": 5}
    (folder / "explorer.ipynb").write_text(json.dumps(nb))
    return "explorer.ipynb"


def _figure(cell) -> str:
    return cell.locator(".jp-OutputArea-output img").first.get_attribute("src") or ""


def _wait_for_new_figure(page, cell, old: str, timeout_s: float = 60.0) -> str:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        imgs = cell.locator(".jp-OutputArea-output img")
        if imgs.count() == 1:
            src = imgs.first.get_attribute("src") or ""
            if src.startswith("data:image/png;base64,") and src != old:
                return src
        page.wait_for_timeout(200)
    raise AssertionError(f"the figure did not change within {timeout_s:.0f} s")


def _run_cell(page, cell, attempts: int = 3, wait_s: float = 20.0) -> None:
    """Run the cell as a person does (click into it, Shift+Enter), and again if the keypress was lost: a page still
    loading its kernel can drop it, and then the prompt stays "[ ]:" (a fresh clone's first run saw no figure in
    120 s). Once the prompt shows "[*]:" or a count the cell has run."""
    for _ in range(attempts):
        cell.locator(".cm-content").click()
        page.keyboard.press("Shift+Enter")
        end = time.monotonic() + wait_s
        while time.monotonic() < end:
            prompt = cell.locator(".jp-InputPrompt").first.inner_text().strip()
            if prompt not in ("", "[ ]:"):
                return
            page.wait_for_timeout(200)
    raise AssertionError(f"the cell did not start running after {attempts} tries (prompt {prompt!r})")


def _errors(cell) -> list[str]:
    err = cell.locator('[data-mime-type="application/vnd.jupyter.stderr"], [data-mime-type="application/vnd.jupyter.error"]')
    return [err.nth(i).inner_text() for i in range(err.count())]


def test_the_explorer_redraws_when_a_slider_moves(browser, lab, shots):
    base, token, root = lab
    name = _write_notebook(root, _widget_cell_source())
    page = browser.new_page()
    page_errors = []
    page.on("pageerror", lambda exc: page_errors.append(str(exc)))
    page.goto(f"{base}/lab/tree/{name}?token={token}")
    cell = page.locator(".jp-Notebook .jp-CodeCell").first
    _run_cell(page, cell)

    first = _wait_for_new_figure(page, cell, old="", timeout_s=120)
    phi = cell.locator(".widget-hslider", has_text="φ")
    readout = phi.locator(".widget-readout")
    assert readout.inner_text().strip() == "2.50"
    message = cell.locator(".widget-html").first
    assert "ms" in message.inner_text() and not _errors(cell)
    page.screenshot(path=str(shots / "explorer-phi-2.5.png"))

    # drag the φ handle to the right, as with a mouse (the slider reports on release: continuous_update=False)
    handle = phi.locator(".noUi-handle")
    box = handle.bounding_box()
    x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    page.mouse.move(x, y)
    page.mouse.down()
    for step in range(1, 11):
        page.mouse.move(x + 6 * step, y)
    page.mouse.up()
    dragged = _wait_for_new_figure(page, cell, old=first)
    moved_to = float(readout.inner_text())
    assert moved_to > 2.5, f"the drag should have raised φ, the readout says {moved_to}"
    assert not _errors(cell) and "cannot solve" not in message.inner_text()
    page.screenshot(path=str(shots / f"explorer-phi-{moved_to:g}.png"))

    # type the first value back into the readout: the very figure of φ = 2.5 comes back, byte for byte
    readout.click()
    page.keyboard.press("Control+A")
    page.keyboard.type("2.5")
    page.keyboard.press("Enter")
    back = _wait_for_new_figure(page, cell, old=dragged)
    assert back == first, "φ = 2.5 again should draw the same figure as at the start"
    assert len(base64.b64decode(first.split(",", 1)[1])) > 10_000  # a drawn figure, not an empty image
    assert cell.locator(".jp-OutputArea-output img").count() == 1 and not _errors(cell), _errors(cell)
    assert not page_errors, page_errors
    page.close()
