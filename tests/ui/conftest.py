"""Fixtures of the real-browser tests: Debian's Chromium driven by Playwright, and a JupyterLab server.

These tests are not part of ``make test`` (pyproject's addopts ignore tests/ui); ``make test-ui`` runs them
after installing what they need (tests/ui/run.sh). Run alone, a test whose browser is missing is skipped
with the reason; under make test-ui, which has installed it, it fails instead. Screenshots go to
``$MTLIB_UI_SHOTS`` (default: build/ui-shots, gitignored).
"""
from __future__ import annotations

import json
import os
import pathlib
import secrets
import shutil
import socket
import subprocess
import sys
import time
import urllib.request

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
CHROMIUM = os.environ.get("MTLIB_CHROMIUM", "/usr/bin/chromium")
#: without the networking flags Chromium hangs on a closed network (it keeps calling home)
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync"]


@pytest.fixture(scope="session")
def shots() -> pathlib.Path:
    """Where the screenshots go (kept after the run, to be looked at)."""
    out = pathlib.Path(os.environ.get("MTLIB_UI_SHOTS", ROOT / "build" / "ui-shots"))
    out.mkdir(parents=True, exist_ok=True)
    return out


@pytest.fixture(scope="session")
def browser(tmp_path_factory):
    """A fresh headless Chromium (its own empty profile); skipped, with the reason, when there is none."""
    missing = pytest.fail if os.environ.get("MTLIB_UI_REQUIRE") == "1" else pytest.skip  # set by make test-ui
    try:
        from playwright import sync_api
    except ImportError:
        missing("playwright is not installed (make test-ui installs it from environment-ui.txt)")
    if not shutil.which(CHROMIUM):
        missing(f"no Chromium at {CHROMIUM} (make test-ui installs Debian's chromium as root)")
    with sync_api.sync_playwright() as p:
        ctx = p.chromium.launch_persistent_context(
            str(tmp_path_factory.mktemp("chromium-profile")), executable_path=CHROMIUM, headless=True,
            args=CHROMIUM_ARGS, viewport={"width": 1400, "height": 1000})
        ctx.set_default_timeout(60_000)
        yield ctx
        ctx.close()


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _wait_for(url: str, proc: subprocess.Popen, log: pathlib.Path, timeout: float = 90.0) -> None:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if proc.poll() is not None:
            raise RuntimeError(f"JupyterLab exited with {proc.returncode}:\n{log.read_text()[-3000:]}")
        try:
            with urllib.request.urlopen(url, timeout=2) as r:
                if r.status == 200:
                    return
        except OSError:
            time.sleep(0.3)
    raise RuntimeError(f"JupyterLab did not answer {url} within {timeout:.0f} s:\n{log.read_text()[-3000:]}")


@pytest.fixture(scope="session")
def lab(tmp_path_factory):
    """A JupyterLab server from this venv on a free localhost port, with a token, serving a temporary folder
    and with its own config, data and runtime folders (nothing read from or written to ~/.jupyter).
    Yields (base_url, token, root_dir)."""
    top = tmp_path_factory.mktemp("lab")
    root, conf = top / "notebooks", top / "config"
    root.mkdir()
    (conf / "labconfig").mkdir(parents=True)
    # the news toast asks a question over the page; the update check calls out of a closed network
    (conf / "labconfig" / "page_config.json").write_text(json.dumps(
        {"disabledExtensions": {"@jupyterlab/apputils-extension:announcements": True}}))
    env = dict(os.environ, JUPYTER_CONFIG_DIR=str(conf), JUPYTER_RUNTIME_DIR=str(top / "runtime"),
               IPYTHONDIR=str(top / "ipython"), JUPYTER_PLATFORM_DIRS="1")
    env.pop("MPLBACKEND", None)  # the kernel draws with the inline backend, as for a person
    # the kernel imports this checkout's mtlib, whatever the venv's editable install points at
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT), env.get("PYTHONPATH")]))
    port, token = _free_port(), secrets.token_hex(16)
    log = top / "lab.log"
    cmd = [sys.executable, "-m", "jupyterlab", "--no-browser", "--ServerApp.ip=127.0.0.1",
           f"--ServerApp.port={port}", "--ServerApp.port_retries=0", f"--IdentityProvider.token={token}",
           f"--ServerApp.root_dir={root}", "--LabApp.check_for_updates_class=jupyterlab.NeverCheckForUpdate",
           "--LabApp.extension_manager=readonly"] + (["--allow-root"] if os.geteuid() == 0 else [])
    with open(log, "wb") as fh:
        proc = subprocess.Popen(cmd, stdout=fh, stderr=subprocess.STDOUT, env=env, cwd=root)
    base = f"http://127.0.0.1:{port}"
    try:
        _wait_for(f"{base}/api/status?token={token}", proc, log)
        yield base, token, root
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            proc.kill()
