"""One-click launch: the launch cell, Binder's files, and the launch buttons of a build with REPO_URL.

* ``tools/launch_cell.py`` inserts one guarded install cell at the top of a notebook, idempotently,
  stored as ``tools/strip_outputs.py`` stores notebooks; every notebook of the book has it.
* A simulated launch: a fresh venv where ``import twolink`` fails, a chapter copied outside the
  repository, its launch cell installing the package from a local copy named by
  ``TWOLINK_PIP_SOURCE``; the chapter's first cells then run against the installed package.
  (The venv reaches the main venv's other packages through a ``.pth`` line, which does not run
  the editable twolink finder, so the install is the one thing it lacks; pip works offline.)
* A reduced build with ``REPO_URL`` (execution off): Binder, Colab and JupyterHub buttons on
  every chapter, pointing at that chapter's notebook in the repository.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import nbformat
import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))
import build_book  # noqa: E402
import launch_cell  # noqa: E402

URL = "https://github.com/you/twolink-book"
HUB = "https://hub.example.edu"


def book_notebooks() -> list[Path]:
    return sorted([*(ROOT / "notebooks").glob("*.ipynb"), *(ROOT / "book").glob("*.ipynb")])


def copy_repo(dest: Path) -> Path:
    files = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True).stdout.split()
    for f in files:
        if (ROOT / f).is_file():
            (dest / f).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(ROOT / f, dest / f)
    return dest


def test_launch_cell_is_inserted_once_and_updated(tmp_path):
    src = ROOT / "notebooks" / "02_joint_pid.ipynb"
    nb_path = tmp_path / src.name
    shutil.copy2(src, nb_path)
    assert launch_cell.main(["--repo-url", URL, str(nb_path)]) == 0
    once = nb_path.read_text()
    assert launch_cell.main(["--repo-url", URL, str(nb_path)]) == 0
    assert nb_path.read_text() == once, "running the tool twice changed the notebook"
    assert launch_cell.main(["--check", "--repo-url", URL, str(nb_path)]) == 0
    nb = json.loads(once)
    first = nb["cells"][0]
    assert sum(launch_cell._is_launch_cell(c) for c in nb["cells"]) == 1
    assert first["metadata"]["tags"] == ["remove-cell", "launch-install"]
    assert launch_cell.install_source_of(nb_path) == f"git+{URL}"
    other = json.loads(src.read_text())["cells"]
    assert [c["source"] for c in nb["cells"][1:]] == [c["source"] for c in other if not launch_cell._is_launch_cell(c)]
    strip = subprocess.run(
        [sys.executable, str(ROOT / "tools" / "strip_outputs.py"), "--check", str(nb_path)], capture_output=True
    )
    assert strip.returncode == 0, "the tool must store the notebook stripped"
    assert launch_cell.main(["--repo-url", "https://github.com/fork/twolink-book", str(nb_path)]) == 0
    assert launch_cell.install_source_of(nb_path) == "git+https://github.com/fork/twolink-book"
    assert sum(launch_cell._is_launch_cell(c) for c in json.loads(nb_path.read_text())["cells"]) == 1
    with pytest.raises(ValueError, match="OWNER/REPO"):
        launch_cell.cell_source("not a url")


def test_every_notebook_has_the_launch_cell():
    """Run ``make launch-cells`` (``tools/launch_cell.py``) if this fails."""
    proc = subprocess.run([sys.executable, str(ROOT / "tools" / "launch_cell.py"), "--check"], capture_output=True, text=True)
    assert proc.returncode == 0, f"notebooks without an up-to-date launch cell (run `make launch-cells`):\n{proc.stdout}"


def test_binder_installs_the_package_and_lists_the_runtime_dependencies():
    import tomllib

    env = yaml.safe_load((ROOT / "binder" / "environment.yml").read_text())
    names = {re.split(r"[<>=!\[ ]", d, maxsplit=1)[0] for d in env["dependencies"] if isinstance(d, str)}
    runtime = {
        re.split(r"[<>=!\[ ;]", d, maxsplit=1)[0]
        for d in tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["dependencies"]
    }
    assert runtime <= names and "jupyterlab" in names
    post = (ROOT / "binder" / "postBuild").read_text()
    assert "pip install" in post and "--no-deps" in post and os.access(ROOT / "binder" / "postBuild", os.X_OK)


@pytest.mark.slow
def test_a_launch_installs_twolink_and_runs_the_first_cells(tmp_path):
    source = copy_repo(tmp_path / "repo")
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    py = venv / "bin" / "python"
    site = Path(
        subprocess.run(
            [py, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"], capture_output=True, text=True, check=True
        ).stdout.strip()
    )
    (site / "main-venv.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")  # a path line: .pth files there do not run
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env.update(TWOLINK_PIP_SOURCE=str(source), PIP_NO_INDEX="1", PIP_NO_BUILD_ISOLATION="0", PIP_DISABLE_PIP_VERSION_CHECK="1")
    env.pop("TWOLINK_STATIC_BUILD", None)
    missing = subprocess.run([py, "-c", "import twolink"], env=env, cwd=tmp_path, capture_output=True)
    assert missing.returncode != 0, "the fresh venv must not see twolink"

    nb = nbformat.read(ROOT / "notebooks" / "02_joint_pid.ipynb", as_version=4)
    nb = nbformat.from_dict(launch_cell.apply(json.loads(nbformat.writes(nb)), URL))
    code = [c for c in nb.cells if c.cell_type == "code"]
    nb.cells = [c for c in nb.cells if c.cell_type == "markdown"][:1] + code[:3]
    nb.cells.append(nbformat.v4.new_code_cell("import twolink\nprint('TWOLINK_AT', twolink.__file__)"))
    run_dir = tmp_path / "launched"
    run_dir.mkdir()
    nbformat.write(nb, run_dir / "chapter.ipynb")
    proc = subprocess.run(
        [
            py,
            "-m",
            "nbconvert",
            "--to",
            "notebook",
            "--execute",
            "--ExecutePreprocessor.timeout=300",
            "--output",
            "out.ipynb",
            "chapter.ipynb",
        ],
        cwd=run_dir,
        env=env,
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    out = nbformat.read(run_dir / "out.ipynb", as_version=4)
    printed = "".join(o.get("text", "") for c in out.cells if c.cell_type == "code" for o in c.outputs)
    where = re.search(r"TWOLINK_AT (\S+)", printed)
    assert where and where.group(1).startswith(str(venv)), f"twolink was not installed into the fresh venv: {printed[-2000:]}"


def _reduced_build(tmp_path: Path) -> Path:
    """Build the chapters with REPO_URL and a JupyterHub, execution off, from a copy (seconds, not minutes)."""
    src = copy_repo(tmp_path / "repo")
    for nb in [*(src / "notebooks").glob("*.ipynb"), *(src / "book").glob("*.ipynb")]:
        nb.write_text(launch_cell.dumps(launch_cell.apply(json.loads(nb.read_text()), URL)))
    toc = yaml.safe_load((src / "_toc.yml").read_text())  # the chapters only: the buttons are theirs to check
    toc["parts"] = [part for part in toc["parts"] if any("notebooks/" in ch["file"] for ch in part["chapters"])]
    (src / "_toc.yml").write_text(yaml.safe_dump(toc, sort_keys=False))
    cfg = build_book.effective_config(URL, offline=False, jupyterhub_url=HUB)
    cfg["execute"] = {"execute_notebooks": "off"}
    cfg["sphinx"]["local_extensions"] = {"twolink_sphinx": str(src / "tools")}
    cfg_path = src / "_build_config.yml"
    cfg_path.write_text(yaml.safe_dump(cfg, sort_keys=False))
    jb = Path(sys.executable).parent / "jupyter-book"
    proc = subprocess.run(
        [str(jb), "build", str(src), "--config", str(cfg_path), "--path-output", str(src), "--keep-going"],
        cwd=src,
        capture_output=True,
        text=True,
        env={**os.environ, "PYTHONPATH": str(src)},
    )
    html = src / "_build" / "html"
    assert (html / "index.html").exists(), proc.stdout[-3000:] + proc.stderr[-3000:]
    return html


@pytest.mark.slow
def test_build_with_repo_url_has_launch_buttons_to_each_notebook(tmp_path):
    html = _reduced_build(tmp_path)
    chapters = sorted((ROOT / "notebooks").glob("*.ipynb"))
    for nb in chapters:
        page = (html / "notebooks" / f"{nb.stem}.html").read_text()
        links = set(re.findall(r'href="([^"]+)"', page))
        rel = f"notebooks/{nb.name}"
        want = {
            "Binder": f"https://mybinder.org/v2/gh/you/twolink-book/main?urlpath=lab/tree/{rel}",
            "Colab": f"https://colab.research.google.com/github/you/twolink-book/blob/main/{rel}",
        }
        for name, url in want.items():
            assert url in links, f"{nb.stem}: no {name} button to {url}"
        hub = [u for u in links if u.startswith(f"{HUB}/hub/user-redirect/git-pull?")]
        assert hub and f"urlpath=lab/tree/twolink-book/{rel}&" in hub[0].replace("&amp;", "&"), (
            f"{nb.stem}: JupyterHub button missing or wrong: {hub}"
        )
        assert "launch-install" not in page and "TWOLINK_PIP_SOURCE" not in page, f"{nb.stem}: the launch cell shows"
