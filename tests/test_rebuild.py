"""An instructor changes a parameter in one place and rebuilds: every page must still execute.

The test copies the repository, changes one default of ``RobotParams`` in ``twolink/params.py``
(m2 = 2 kg instead of 1 kg), and executes every notebook of the book against that copy.
Course-specific numbers are then allowed to change (nbval compares them only at the defaults);
errors and failed physics assertions are not.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def notebooks() -> list[Path]:
    return sorted((ROOT / "notebooks").glob("*.ipynb")) + sorted((ROOT / "book").glob("*.ipynb"))


@pytest.mark.slow
def test_book_executes_with_a_heavier_second_link(tmp_path):
    files = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True).stdout.split()
    for f in files:
        if (ROOT / f).is_file():
            (tmp_path / f).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(ROOT / f, tmp_path / f)
    params = tmp_path / "twolink" / "params.py"
    src = params.read_text()
    assert "    m2: float = 1.0\n" in src
    params.write_text(src.replace("    m2: float = 1.0\n", "    m2: float = 2.0\n"))
    env = dict(os.environ, PYTHONPATH=str(tmp_path), TWOLINK_STATIC_BUILD="1")
    check = [sys.executable, "-c", "from twolink import RobotParams; assert RobotParams().m2 == 2.0"]
    subprocess.run(check, env=env, check=True, cwd=tmp_path)

    def run(nb: Path) -> tuple[str, int, str]:
        target = tmp_path / nb.relative_to(ROOT)
        cmd = [
            sys.executable,
            "-m",
            "jupyter",
            "nbconvert",
            "--to",
            "notebook",
            "--execute",
            "--ExecutePreprocessor.timeout=600",
            "--output",
            str(tmp_path / (target.stem + ".out.ipynb")),
            target.name,
        ]
        proc = subprocess.run(cmd, cwd=target.parent, env=env, capture_output=True, text=True)
        return nb.name, proc.returncode, proc.stderr[-3000:]

    with ThreadPoolExecutor(max_workers=2) as pool:
        results = list(pool.map(run, notebooks()))
    failed = [f"{name}:\n{err}" for name, rc, err in results if rc != 0]
    assert not failed, "\n\n".join(failed)
