"""Setup hygiene: environment.yml and pyproject.toml agree; CI pins cover every dependency; notebooks are stripped."""

from __future__ import annotations

import re
import subprocess
import sys
import tomllib
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
CONDA_ONLY = {"python", "pip", "nodejs"}
CONDA_TO_PIP = {"pinocchio": "pin"}  # conda-forge names that differ from the PyPI ones


def _name(req: str) -> str:
    return re.split(r"[<>=!\[ ;]", req.strip(), maxsplit=1)[0].lower().replace("_", "-")


def pyproject_deps() -> set[str]:
    proj = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    deps = {_name(d) for d in proj["dependencies"]}
    for extra in proj["optional-dependencies"].values():
        deps |= {_name(d) for d in extra}
    return deps


def test_environment_yml_and_pyproject_list_the_same_packages():
    env = yaml.safe_load((ROOT / "environment.yml").read_text())
    names = set()
    for dep in env["dependencies"]:
        if isinstance(dep, dict):
            names |= {_name(d) for d in dep["pip"]}
        else:
            names.add(CONDA_TO_PIP.get(_name(dep), _name(dep)))
    assert names - CONDA_ONLY == pyproject_deps()


def test_constraints_pin_every_dependency():
    pins = {}
    for line in (ROOT / "requirements" / "constraints.txt").read_text().splitlines():
        if "==" in line:
            name, version = line.split("==")
            pins[_name(name)] = version
    missing = pyproject_deps() - set(pins)
    assert not missing, f"not pinned in requirements/constraints.txt: {missing}"


def test_jupyter_book_pin_agrees():
    pins = (ROOT / "requirements" / "constraints.txt").read_text()
    assert "jupyter-book==1.0.4.post1" in pins and "jupyter-book==1.0.4.post1" in (ROOT / "pyproject.toml").read_text()


def test_notebooks_are_stripped():
    nbs = sorted(str(p) for p in [*(ROOT / "notebooks").glob("*.ipynb"), *(ROOT / "book").glob("*.ipynb")])
    assert nbs
    proc = subprocess.run(
        [sys.executable, str(ROOT / "tools" / "strip_outputs.py"), "--check", *nbs], capture_output=True, text=True
    )
    assert proc.returncode == 0, proc.stdout


def test_the_wheel_holds_no_answers(tmp_path):
    """The package a student installs has the checks but not the instructor's solutions (``instructor/``)."""
    import zipfile

    src = tmp_path / "src"
    files = subprocess.run(
        ["git", "ls-files", "--cached", "--others", "--exclude-standard"], cwd=ROOT, capture_output=True, text=True
    )
    for rel in files.stdout.split():
        if rel.startswith(("twolink/", "instructor/")) or rel in ("pyproject.toml", "README.md"):
            (src / rel).parent.mkdir(parents=True, exist_ok=True)
            (src / rel).write_bytes((ROOT / rel).read_bytes())
    out = subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "--no-deps",
            "--no-build-isolation",
            "--no-index",
            "-q",
            "-w",
            str(tmp_path),
            str(src),
        ],
        capture_output=True,
        text=True,
    )
    assert out.returncode == 0, out.stderr[-2000:]
    (wheel,) = tmp_path.glob("twolink-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    assert any(n.startswith("twolink/exercises/") for n in names)
    assert not [n for n in names if n.startswith("instructor/") or "/solutions" in n], names
    assert not any("def solution(" in zipfile.ZipFile(wheel).read(n).decode() for n in names if n.endswith(".py"))
