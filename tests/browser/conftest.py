"""Shared fixtures of the real-browser tests (Playwright driving Debian's Chromium).

Outside CI a missing browser skips these tests with a message; with ``CI=true`` it is a failure.
The JupyterLab tests share one server per test process (``lab_server``) and run only a chapter's
slider cell and the cells it depends on (``slider_notebook``): the whole chapter is executed by
nbval already, and running it again in the browser cost a minute per chapter.
"""

from __future__ import annotations

import json
import math
import os
import re
import shutil
import socket
import subprocess
import sys
import time
import urllib.request
from collections.abc import Callable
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

    ``box`` is the live explorer (:func:`twolink.widgets.explore`) whose slider is labelled ``label``,
    scrolled into view; ``img`` its figure, once drawn. Every new image ``img`` shows from now on is
    logged in the page (:func:`images`).
    """
    run_all_cells(page, lab, slider_notebook(lab, notebook, marker))
    name = page.locator(".widget-label", has_text=re.compile(rf"^\s*{re.escape(label)}\s*$"))
    box = page.locator(".twolink-explore").filter(has=name).first
    box.wait_for(timeout=300_000)
    box.scroll_into_view_if_needed()
    img = box.locator("img").first
    img.wait_for(timeout=image_timeout)
    box.evaluate(_WATCH_IMAGES)
    return box, img


# Log every image the explorer shows: when it arrived (ms since the epoch, the clock time.time() reads), its alt
# text (it names the slider values the image was drawn for) and a hash of its data: URL (each move replaces the <img>)
_WATCH_IMAGES = """(box) => {
  const log = (window.__twolinkImages = []);
  let last = null;
  const seen = () => {
    const img = box.querySelector("img");
    if (!img || img.src === last) return;
    last = img.src;
    let h = 2166136261 >>> 0;
    for (let i = 0; i < last.length; i++) { h ^= last.charCodeAt(i); h = Math.imul(h, 16777619) >>> 0; }
    log.push({t: Date.now(), alt: img.alt, hash: h.toString(16) + ":" + last.length});
  };
  seen();
  new MutationObserver(seen).observe(box, {childList: true, subtree: true, attributes: true, attributeFilter: ["src"]});
}"""

# Log every value a slider's readout shows (it follows the handle at once, before the kernel hears of it)
_WATCH_READOUT = """(el) => {
  const log = (window.__twolinkReadouts = [{t: Date.now(), text: el.textContent}]);
  new MutationObserver(() => log.push({t: Date.now(), text: el.textContent})).observe(
    el, {childList: true, characterData: true, subtree: true});
}"""


def number(text: str) -> float:
    """A slider readout as a float (ipywidgets writes negative numbers with a Unicode minus)."""
    return float(text.replace("\u2212", "-"))


def shows(alt: str, value: float) -> bool:
    """Whether an image's alt text (the slider values filled in) names ``value``."""
    return any(math.isclose(float(x), value, rel_tol=1e-9, abs_tol=1e-9) for x in re.findall(r"-?\d+(?:\.\d+)?(?:e-?\d+)?", alt))


def images(page) -> list[dict]:
    """The images logged since :func:`open_slider`: ``{"t": ms since the epoch, "alt": ..., "hash": ...}``, oldest first."""
    return page.evaluate("window.__twolinkImages.map((e) => Object.assign({}, e))")


def wait_for_image(page, after: int, timeout: float = 60.0) -> dict:
    """The first image logged after the first ``after`` ones."""
    deadline = time.time() + timeout
    while time.time() < deadline:
        log = images(page)
        if len(log) > after:
            return log[after]
        time.sleep(0.01)
    raise TimeoutError(f"no new image after {timeout} s")


def key_latency(page, handle, readout, presses: int = 3) -> list[float]:
    """Press ArrowRight on the slider ``presses`` times, each once the last one's image came.

    Returns, for each press, the seconds from the readout showing the new value to the image drawn for it.
    """
    out = []
    handle.focus()
    for _ in range(presses):
        readout.evaluate(_WATCH_READOUT)
        n = len(images(page))
        handle.press("ArrowRight")
        image = wait_for_image(page, n)
        changed = [r["t"] / 1e3 for r in page.evaluate("window.__twolinkReadouts")[1:] if shows(image["alt"], number(r["text"]))]
        assert changed, f"the image after a key press shows {image['alt']!r}, not the readout's new value"
        out.append(image["t"] / 1e3 - changed[0])
        time.sleep(0.3)  # let the printed line follow
    return out


@dataclass(frozen=True)
class Drag:
    """What a drag of a slider showed: the images logged while the button was down, and their latencies.

    A latency is the time from the readout first showing a value to the image drawn for that value
    (found by its alt text); images for values the readout showed only after the release are left out.
    """

    during: list[dict]
    latencies: list[float]
    values: int  # how many values the readout showed during the drag

    @property
    def distinct(self) -> int:
        return len({e["hash"] for e in self.during})


def drag(page, handle, readout, *, steps: int = 12, dx: float = 12.0, pause: float = 0.2) -> Drag:
    """Drag ``handle`` to the right in ``steps`` moves of ``dx`` pixels, ``pause`` s apart, then release it.

    ``readout`` is the slider's readout. The browser sends a new value only once the kernel answered
    the last one, so under a fast drag some values never get an image of their own.
    """
    readout.evaluate(_WATCH_READOUT)
    box = handle.bounding_box()
    x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    n0 = len(images(page))
    page.mouse.move(x, y)
    page.mouse.down()
    for k in range(1, steps + 1):
        page.mouse.move(x + k * dx, y)
        time.sleep(pause)
    t_up = time.time()
    page.mouse.up()
    log = images(page)[n0:]
    during = [e for e in log if e["t"] / 1e3 < t_up]
    shown = [(r["t"] / 1e3, number(r["text"])) for r in page.evaluate("window.__twolinkReadouts") if r["text"].strip()]
    shown = [(t, v) for t, v in shown if t < t_up]
    latencies = []
    for e in during:
        first = [t for t, v in shown if shows(e["alt"], v)]
        if first:
            latencies.append(e["t"] / 1e3 - first[0])
    return Drag(during, latencies, len({v for _, v in shown}))


def readouts(box) -> list[float]:
    """The values of all sliders of an explorer, in order."""
    return [number(t) for t in box.locator(".widget-readout").all_text_contents()]


def wait_for_text(box, expected: Callable[[list[float]], list[str]], differs_from=None, timeout: float = 60.0):
    """Wait until the printed line is ``expected(values)`` for the sliders' values (and they differ from ``differs_from``).

    Returns the values; the caller asserts.
    """
    deadline = time.time() + timeout
    while True:
        values = readouts(box)
        text = box.text_content() or ""
        if (differs_from is None or values != differs_from) and all(s in text for s in expected(values)):
            return values
        if time.time() > deadline:
            return values
        time.sleep(0.05)


@dataclass(frozen=True)
class LiveCheck:
    """What :func:`check_live_slider` measured: seconds from a key press to its image, and the drag."""

    key_latencies: list[float]
    drag: Drag

    def summary(self) -> str:
        lat = sorted(self.drag.latencies)
        drag = f"{1e3 * lat[len(lat) // 2]:.0f} ms (median of {len(lat)})" if lat else "none matched"
        keys = ", ".join(f"{1e3 * s:.0f}" for s in self.key_latencies)
        return (
            f"key press -> new image {keys} ms; while dragging {self.drag.distinct} distinct images for "
            f"{self.drag.values} values, drag step -> its image {drag}"
        )


def check_live_slider(page, box, expected: Callable[[list[float]], list[str]], *, min_images: int = 3) -> LiveCheck:
    """Exercise the first slider of the explorer ``box`` (from :func:`open_slider`) as a reader would.

    ``expected(values)`` gives the strings the printed line must hold for the sliders' values,
    computed independently by the test. Checks them at the start, after key presses (each one's
    image timed) and after a drag with the mouse, during which at least ``min_images`` distinct
    images must arrive while the button is still down: the figure follows the drag, not only the
    release.
    """
    values0 = readouts(box)
    text = box.text_content()
    for s in expected(values0):
        assert s in text, f"printed {text!r} does not hold {s!r} for {values0}"
    handle = box.locator(".widget-slider .noUi-handle").first
    readout = box.locator(".widget-readout").first
    keys = key_latency(page, handle, readout)
    values1 = wait_for_text(box, expected, differs_from=values0)
    assert values1[0] > values0[0], "the key presses did not move the slider"
    text = box.text_content()
    for s in expected(values1):
        assert s in text, f"after the key presses printed {text!r} does not hold {s!r} for {values1}"

    moved = drag(page, handle, readout)
    assert moved.values >= min_images, f"the drag showed only {moved.values} values"
    assert moved.distinct >= min_images, (
        f"{moved.distinct} distinct images arrived while dragging ({len(moved.during)} in all, {moved.values} values): "
        "the figure must follow the drag"
    )
    values2 = wait_for_text(box, expected, differs_from=values1)
    assert values2[0] > values1[0], "the drag did not move the slider"
    text = box.text_content()
    for s in expected(values2):
        assert s in text, f"after the drag printed {text!r} does not hold {s!r} for {values2}"
    check = LiveCheck(keys, moved)
    print(check.summary())
    return check
