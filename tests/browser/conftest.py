"""Shared fixtures of the real-browser tests (Playwright driving Debian's Chromium).

Outside CI a missing browser skips these tests with a message; with ``CI=true`` it is a failure.
The JupyterLab tests share one server per test process (``lab_server``) and run only a chapter's
slider cell and the cells it depends on (``slider_notebook``): the whole chapter is executed by
nbval already, and running it again in the browser cost a minute per chapter.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import socket
import subprocess
import sys
import time
import urllib.request
from dataclasses import dataclass
from pathlib import Path

import pytest

from tests.nbdeps import needed_cells

ROOT = Path(__file__).resolve().parents[2]
CHROMIUM = os.environ.get("TWOLINK_CHROMIUM", "/usr/bin/chromium")
CHROMIUM_ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-dev-shm-usage",
]
IN_CI = os.environ.get("CI", "").lower() in ("1", "true", "yes")


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_for_port(port: int, timeout: float = 60.0) -> None:
    deadline = time.time() + timeout
    while time.time() < deadline:
        with socket.socket() as s:
            if s.connect_ex(("127.0.0.1", port)) == 0:
                return
        time.sleep(0.2)
    raise TimeoutError(f"nothing listens on 127.0.0.1:{port} after {timeout} s")


@pytest.fixture(scope="session")
def browser():
    if not (Path(CHROMIUM).exists() or shutil.which(CHROMIUM)):
        msg = f"Chromium not found at {CHROMIUM} (apt-get install -y chromium)"
        if IN_CI:
            pytest.fail(msg)
        pytest.skip(msg)
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=CHROMIUM, headless=True, args=CHROMIUM_ARGS)
        yield b
        b.close()


@pytest.fixture(scope="session")
def built_site():
    """The built book (``_build/html``); ``make test`` builds it before running pytest."""
    html = ROOT / "_build" / "html"
    if not (html / "index.html").exists():
        msg = "the book is not built (_build/html/index.html missing): run `make book` first"
        if IN_CI:
            pytest.fail(msg)
        pytest.skip(msg)
    return html


@pytest.fixture(scope="session")
def site_server(built_site):
    """Serve the built book on a loopback port; yields the base URL."""
    port = free_port()
    proc = subprocess.Popen(
        [sys.executable, "-m", "http.server", str(port), "--bind", "127.0.0.1", "--directory", str(built_site)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        wait_for_port(port)
        yield f"http://127.0.0.1:{port}"
    finally:
        proc.terminate()
        proc.wait(10)


@dataclass(frozen=True)
class Lab:
    """A running JupyterLab: its base URL and the folder it serves (a copy of ``notebooks/``)."""

    url: str
    root: Path


@pytest.fixture(scope="session")
def lab_server(tmp_path_factory):
    """A JupyterLab server over a copy of the notebooks (one per test process); yields a :class:`Lab`."""
    tmp_path = tmp_path_factory.mktemp("lab")
    nb_dir = tmp_path / "notebooks"
    shutil.copytree(ROOT / "notebooks", nb_dir, ignore=shutil.ignore_patterns(".ipynb_checkpoints", "_build"))
    settings = tmp_path / "settings"
    notif = settings / "@jupyterlab" / "apputils-extension"
    notif.mkdir(parents=True)
    (notif / "notification.jupyterlab-settings").write_text(json.dumps({"fetchNews": "false", "checkForUpdates": False}))
    env = dict(
        os.environ,
        JUPYTERLAB_SETTINGS_DIR=str(settings),
        JUPYTERLAB_WORKSPACES_DIR=str(tmp_path / "workspaces"),
        JUPYTER_RUNTIME_DIR=str(tmp_path / "runtime"),
    )
    port = free_port()
    log = (tmp_path / "lab.log").open("w")
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "jupyterlab",
            "--no-browser",
            "--allow-root",
            f"--port={port}",
            "--ServerApp.ip=127.0.0.1",
            "--IdentityProvider.token=",
            "--ServerApp.password=",
            f"--ServerApp.root_dir={nb_dir}",
            "--ServerApp.disable_check_xsrf=True",
            "--LabApp.news_url=",
            "--ServerApp.port_retries=0",
        ],
        env=env,
        stdout=log,
        stderr=subprocess.STDOUT,
        cwd=nb_dir,
    )
    try:
        wait_for_port(port, timeout=90)
        yield Lab(f"http://127.0.0.1:{port}", nb_dir)
    finally:
        try:  # shut the kernels and the server down cleanly, then make sure
            _api(f"http://127.0.0.1:{port}", "/api/shutdown", "POST")
            proc.wait(20)
        except Exception:
            proc.terminate()
            try:
                proc.wait(20)
            except subprocess.TimeoutExpired:
                proc.kill()
        log.close()


def _api(url: str, path: str, method: str = "GET"):
    req = urllib.request.Request(url + path, method=method, data=b"" if method == "POST" else None)
    with urllib.request.urlopen(req, timeout=10) as r:
        body = r.read()
    return json.loads(body) if body else None


@pytest.fixture()
def lab(lab_server):
    """The session's JupyterLab for one test; the test's kernels are shut down after it."""
    yield lab_server
    for kernel in _api(lab_server.url, "/api/kernels") or []:
        try:
            _api(lab_server.url, f"/api/kernels/{kernel['id']}", "DELETE")
        except Exception:
            pass


def slider_notebook(lab: Lab, notebook: str, marker: str) -> str:
    """Write a notebook of the chapter's slider cell (the code cell containing ``marker``) and what it needs.

    The cells the slider cell depends on are found by :func:`tests.nbdeps.needed_cells`; the
    slider cell is the last one, so the kernel is idle once its widget shows. Returns the new
    notebook's name, next to the chapter in ``lab.root``.
    """
    nb = json.loads((lab.root / notebook).read_text())
    code = [c for c in nb["cells"] if c["cell_type"] == "code"]
    sources = ["".join(c["source"]) for c in code]
    hits = [i for i, src in enumerate(sources) if marker in src]
    assert len(hits) == 1, f"{notebook}: {len(hits)} code cells contain {marker!r}, expected exactly one"
    nb["cells"] = [code[i] for i in needed_cells(sources[: hits[0] + 1], [hits[0]])]
    name = notebook.replace(".ipynb", "-slider.ipynb")
    (lab.root / name).write_text(json.dumps(nb))
    return name


def run_all_cells(page, lab: Lab, notebook: str) -> None:
    """Open ``notebook`` in the JupyterLab ``lab``, wait for the kernel to be idle, and run all cells.

    The caller then waits for the output it needs before it touches a slider.
    """
    # ?reset: a fresh workspace, without the tabs of the tests before (the server is shared)
    page.goto(f"{lab.url}/lab/tree/{notebook}?reset", wait_until="domcontentloaded", timeout=120_000)
    page.locator(".jp-StatusBar-Widget, #jp-main-statusbar").filter(has_text="Idle").first.wait_for(timeout=120_000)
    page.locator(".jp-Notebook >> visible=true").first.click()
    page.locator(".lm-MenuBar-itemLabel", has_text=re.compile(r"^Run$")).click()
    page.locator(".lm-Menu-itemLabel", has_text=re.compile(r"^Run All Cells$")).click()


def open_slider(page, lab: Lab, notebook: str, marker: str, label: str, *, image_timeout: float = 60_000):
    """Run a chapter's slider cell (``marker``, see :func:`slider_notebook`) in ``lab`` and return ``(box, img)``.

    ``box`` is the ipywidgets interact whose slider is labelled ``label``, scrolled into view;
    ``img`` its figure, once drawn.
    """
    run_all_cells(page, lab, slider_notebook(lab, notebook, marker))
    name = page.locator(".widget-label", has_text=re.compile(rf"^\s*{re.escape(label)}\s*$"))
    box = page.locator(".widget-interact").filter(has=name).first
    box.wait_for(timeout=300_000)
    box.scroll_into_view_if_needed()
    img = box.locator("img").first
    img.wait_for(timeout=image_timeout)
    return box, img
