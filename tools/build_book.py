"""Build the book strictly into ``_build/html``, executing the chapters in parallel, and slim the site.

Writes the effective configuration to ``_build/_config.yml`` from ``_config.yml`` plus what is
decided at build time:

* the offline assets staged by ``tools/offline_assets.py`` (MathJax, require.js, the
  widget manager), when present;
* the repository URL in the environment variable ``TWOLINK_REPO_URL`` (``make book
  REPO_URL=https://github.com/you/twolink-book``): with it, the repository, Binder, Colab
  and (with ``TWOLINK_JUPYTERHUB_URL``, ``make book JUPYTERHUB_URL=...``) JupyterHub buttons
  appear; without it, none of them does (no dead buttons). The notebooks' launch cell must
  install from the same repository (``tools/launch_cell.py``); the build checks it.

Execution: the notebooks are executed first, two at a time (longest first), into the
jupyter-cache that jupyter-book's ``execute_notebooks: cache`` mode reads; Sphinx then renders
from the cache. The cache is emptied whenever a file of the ``twolink`` package changes, so a
changed parameter always re-executes every chapter; an unchanged notebook is not executed twice.

The PNGs of the executed outputs (figures, animation frames) get a palette before they are cached
(same look, about a third of the size); after the build ``slim_site`` does the same for any
PNG left (pages executed by Sphinx itself) and removes source maps and unused translations.
``_build/build-report.json`` records the execution times and the site's sizes.

Extra ``jupyter-book build`` arguments may follow on the command line.
"""

from __future__ import annotations

import base64
import hashlib
import json
import os
import re
import shutil
import subprocess
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
SITE = ROOT / "_assets" / "site"
OUT = ROOT / "_build"
CACHE = OUT / ".jupyter_cache"
REPORT = OUT / "build-report.json"
JOBS = int(os.environ.get("TWOLINK_BUILD_JOBS", "2"))
TIMEOUT = 600
PAGE_LIMIT = 2_000_000  # bytes: no page heavier (tests/test_site_size.py)
SITE_LIMIT = 25_000_000  # bytes: the whole site


def effective_config(repo_url: str | None, offline: bool, jupyterhub_url: str | None = None) -> dict:
    cfg = yaml.safe_load((ROOT / "_config.yml").read_text())
    local = cfg.setdefault("sphinx", {}).get("local_extensions") or {}
    cfg["sphinx"]["local_extensions"] = {name: str(ROOT / path) for name, path in local.items()}  # the config moves to _build/
    sphinx = cfg["sphinx"].setdefault("config", {})
    html = cfg.setdefault("html", {})
    execute = cfg.setdefault("execute", {})
    execute["execute_notebooks"] = "cache"
    execute["cache"] = str(CACHE)
    if offline:
        sphinx["html_static_path"] = list(sphinx.get("html_static_path", [])) + ["_assets/site"]
        sphinx["mathjax_path"] = "mathjax/tex-chtml.js"
        sphinx["nb_ipywidgets_js"] = {
            "require.min.js": {},
            "html-manager/embed-amd.js": {"data-jupyter-widgets-cdn": "html-manager/", "data-jupyter-widgets-cdn-only": "true"},
        }
    if repo_url:
        cfg["repository"] = {"url": repo_url, "path_to_book": "", "branch": cfg.get("repository", {}).get("branch", "main")}
        html.update(use_repository_button=True, use_issues_button=True, use_edit_page_button=False)
        cfg["launch_buttons"] = {
            "notebook_interface": "jupyterlab",
            "binderhub_url": "https://mybinder.org",
            "colab_url": "https://colab.research.google.com",
            "jupyterhub_url": jupyterhub_url or "",
        }
    else:
        html.update(use_repository_button=False, use_issues_button=False, use_edit_page_button=False)
        cfg["launch_buttons"] = {"binderhub_url": "", "colab_url": "", "jupyterhub_url": "", "thebe": False}
    return cfg


# ---------------------------------------------------------------------------------------- execution


def toc_notebooks(toc_path: Path = ROOT / "_toc.yml") -> list[Path]:
    """The .ipynb pages of the table of contents, in its order."""
    toc = yaml.safe_load(toc_path.read_text())
    files = [toc["root"]]

    def walk(node):
        for key in ("parts", "chapters", "sections"):
            for child in node.get(key, []):
                if "file" in child:
                    files.append(child["file"])
                walk(child)

    walk(toc)
    return [toc_path.parent / f"{f}.ipynb" for f in files if (toc_path.parent / f"{f}.ipynb").exists()]


def package_hash(root: Path = ROOT) -> str:
    """Hash of every file of the twolink package: outputs depend on it, the cache key does not."""
    h = hashlib.sha256()
    for f in sorted((root / "twolink").rglob("*.py")):
        h.update(str(f.relative_to(root)).encode() + b"\0" + f.read_bytes())
    return h.hexdigest()


def _execute(path: str) -> tuple[str, object, float, str | None]:
    """Worker: execute one notebook in its folder (as myst-nb would) and return it."""
    import nbformat
    from jupyter_cache.executors.utils import single_nb_execution

    nb = nbformat.read(path, as_version=4)
    t0 = time.perf_counter()
    result = single_nb_execution(nb, cwd=str(Path(path).parent), timeout=TIMEOUT, allow_errors=False, meta_override=True)
    err = None if result.err is None else (result.exc_string or repr(result.err))
    if err is None:
        compress_outputs(nb)
    return path, nb, time.perf_counter() - t0, err


def compress_outputs(nb) -> None:
    """Palette-compress the PNGs of an executed notebook's outputs in place (figures, animation frames)."""
    from twolink._player import compress_png

    for cell in nb.cells:
        for out in cell.get("outputs", []):
            data = out.get("data", {})
            if "image/png" in data:
                raw = base64.b64decode("".join(data["image/png"]))
                small = compress_png(raw)
                if small is not raw:
                    data["image/png"] = base64.b64encode(small).decode("ascii")
            html = data.get("text/html")
            if html and "data:image/png;base64," in "".join(html):
                data["text/html"] = _INLINE_PNG.sub(_shrink_b64, "".join(html))


def pre_execute(notebooks: list[Path], jobs: int = JOBS) -> dict[str, float]:
    """Execute the notebooks the cache does not hold, ``jobs`` at a time, longest first; return their times (s)."""
    import nbformat
    from jupyter_cache import get_cache
    from jupyter_cache.base import CacheBundleIn

    stamp = CACHE / "twolink-package.sha256"
    digest = package_hash()
    if CACHE.exists() and (not stamp.exists() or stamp.read_text() != digest):
        print("the twolink package changed: emptying the execution cache")
        shutil.rmtree(CACHE)
    cache = get_cache(str(CACHE))
    CACHE.mkdir(parents=True, exist_ok=True)
    stamp.write_text(digest)
    todo = []
    for nb_path in notebooks:
        try:
            cache.match_cache_notebook(nbformat.read(nb_path, as_version=4))
        except KeyError:
            todo.append(nb_path)
    times_file = OUT / "execution-times.json"  # outside the cache: it survives the cache being emptied
    before = json.loads(times_file.read_text()) if times_file.exists() else {}
    todo.sort(key=lambda p: -before.get(p.name, 60.0))
    times: dict[str, float] = {}
    if not todo:
        return times
    print(f"executing {len(todo)} notebook(s), {jobs} at a time: {', '.join(p.name for p in todo)}", flush=True)
    errors = []
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        futures = [pool.submit(_execute, str(p)) for p in todo]
        for fut in as_completed(futures):
            path, nb, seconds, err = fut.result()
            name = Path(path).name
            if err:
                errors.append(f"{path}:\n{err}")
                print(f"  {name}: FAILED after {seconds:.1f} s", flush=True)
                continue
            cache.cache_notebook_bundle(
                CacheBundleIn(nb, path, data={"execution_seconds": seconds}), check_validity=False, overwrite=True
            )
            times[name] = round(seconds, 1)
            print(f"  {name}: {seconds:.1f} s", flush=True)
    times_file.write_text(json.dumps({**before, **times}, indent=1))
    if errors:
        raise RuntimeError("notebook execution failed:\n\n" + "\n\n".join(errors))
    return times


# ---------------------------------------------------------------------------------------- slimming

_INLINE_PNG = re.compile(r"data:image/png;base64,([A-Za-z0-9+/=]+)")


def _shrink_b64(match: re.Match) -> str:
    from twolink._player import compress_png

    raw = base64.b64decode(match.group(1))
    small = compress_png(raw)
    if small is raw:
        return match.group(0)
    return "data:image/png;base64," + base64.b64encode(small).decode("ascii")


def slim_site(html_dir: Path) -> None:
    """Palette-compress the site's PNGs (inline and written) and drop what no page loads."""
    from twolink._player import compress_png

    for page in html_dir.rglob("*.html"):
        text = page.read_text()
        if "data:image/png;base64," in text:
            new = _INLINE_PNG.sub(_shrink_b64, text)
            if new != text:
                page.write_text(new)
    for png in (html_dir / "_images").glob("*.png"):
        data = png.read_bytes()
        small = compress_png(data)
        if small is not data:
            png.write_bytes(small)
    static = html_dir / "_static"
    for junk in static.rglob("*.map"):
        junk.unlink()
    shutil.rmtree(static / "locales", ignore_errors=True)  # translations of the theme; the book is in English


def site_sizes(html_dir: Path) -> dict:
    """Total size of the site and the heaviest pages (bytes)."""
    files = [f for f in html_dir.rglob("*") if f.is_file()]
    pages = {str(f.relative_to(html_dir)): f.stat().st_size for f in files if f.suffix == ".html"}
    heavy = dict(sorted(pages.items(), key=lambda kv: -kv[1])[:8])
    return {"total_bytes": sum(f.stat().st_size for f in files), "pages": heavy}


# ---------------------------------------------------------------------------------------- main


def check_launch_cells(repo_url: str) -> list[str]:
    """Notebooks whose launch cell would install from another repository than ``repo_url``."""
    sys.path.insert(0, str(Path(__file__).parent))
    from launch_cell import install_source_of

    bad = []
    for nb in sorted((ROOT / "notebooks").glob("*.ipynb")):
        src = install_source_of(nb)
        if src != f"git+{repo_url}":
            bad.append(f"{nb.name}: {src}")
    return bad


def main(argv: list[str]) -> int:
    t_start = time.perf_counter()
    repo_url = os.environ.get("TWOLINK_REPO_URL") or None
    hub_url = os.environ.get("TWOLINK_JUPYTERHUB_URL") or None
    offline = (SITE / ".complete").exists()
    OUT.mkdir(exist_ok=True)
    if repo_url:
        bad = check_launch_cells(repo_url)
        if bad:
            print(
                f"The notebooks' launch cells do not install from {repo_url}: run `make launch-cells REPO_URL={repo_url}` "
                "and commit the notebooks.\n  " + "\n  ".join(bad),
                file=sys.stderr,
            )
            return 2
    cfg_path = OUT / "_config.yml"
    cfg_path.write_text(yaml.safe_dump(effective_config(repo_url, offline, hub_url), sort_keys=False))
    os.environ["TWOLINK_STATIC_BUILD"] = "1"
    os.environ.pop("TWOLINK_QUICK", None)  # the book is always built in full
    sys.path.insert(0, str(ROOT))
    try:
        exec_times = pre_execute(toc_notebooks())
    except RuntimeError as exc:
        print(exc, file=sys.stderr)
        return 1
    t_exec = time.perf_counter() - t_start
    cmd = [
        str(Path(sys.executable).parent / "jupyter-book"),
        "build",
        str(ROOT),
        "--config",
        str(cfg_path),
        "--path-output",
        str(ROOT),
        "-W",
        "-n",
        "--keep-going",
        "--all",
        *argv,
    ]
    rc = subprocess.run(cmd, cwd=ROOT).returncode
    if rc != 0:
        return rc
    html = OUT / "html"
    slim_site(html)
    sizes = site_sizes(html)
    times_file = OUT / "execution-times.json"  # outside the cache: it survives the cache being emptied
    report = {
        "executed_seconds": exec_times,
        "last_execution_seconds": json.loads(times_file.read_text()) if times_file.exists() else {},
        "execution_wall_seconds": round(t_exec, 1),
        "build_wall_seconds": round(time.perf_counter() - t_start, 1),
        "site_bytes": sizes["total_bytes"],
        "heaviest_pages_bytes": sizes["pages"],
        "limits_bytes": {"site": SITE_LIMIT, "page": PAGE_LIMIT},
    }
    REPORT.write_text(json.dumps(report, indent=1))
    heaviest = next(iter(sizes["pages"].items()))
    print(
        f"\nThe book is in {html}; open {html / 'index.html'} in a browser.\n"
        f"Build report ({REPORT.relative_to(ROOT)}): {report['build_wall_seconds']:.0f} s in all, "
        f"{report['execution_wall_seconds']:.0f} s executing {len(exec_times)} notebook(s); "
        f"site {sizes['total_bytes'] / 1e6:.1f} MB, heaviest page {heaviest[0]} {heaviest[1] / 1e6:.2f} MB."
    )
    if not offline:
        print("Note: offline assets were not staged (no npm): pages load MathJax and widget JS from CDNs.")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
