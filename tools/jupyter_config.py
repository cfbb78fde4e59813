"""Keep nbgrader's Jupyter extensions off in the venv (idempotent; run by ``make setup``).

The book uses nbgrader only for its ``ClearSolutions`` preprocessor (``tools/student.py``).
Installing nbgrader also switches on four Jupyter server extensions and a JupyterLab extension
(course and assignment panels) that the course's JupyterLab does not need; this writes the
venv-level settings that turn them off, so ``make lab`` and the browser tests see the same Lab
as before. An instructor who wants nbgrader's formgrader removes these two files.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

SERVER_EXTENSIONS = ("formgrader", "validate_assignment", "assignment_list", "course_list")
LAB_EXTENSION = "@jupyter/nbgrader"


def write(prefix: Path) -> list[Path]:
    etc = prefix / "etc" / "jupyter"
    server = etc / "jupyter_server_config.json"
    page = etc / "labconfig" / "page_config.json"
    cfg = json.loads(server.read_text()) if server.exists() else {}
    exts = cfg.setdefault("ServerApp", {}).setdefault("jpserver_extensions", {})
    exts.update({f"nbgrader.server_extensions.{name}": False for name in SERVER_EXTENSIONS})
    server.parent.mkdir(parents=True, exist_ok=True)
    server.write_text(json.dumps(cfg, indent=2) + "\n")
    pcfg = json.loads(page.read_text()) if page.exists() else {}
    pcfg.setdefault("disabledExtensions", {})[LAB_EXTENSION] = True
    page.parent.mkdir(parents=True, exist_ok=True)
    page.write_text(json.dumps(pcfg, indent=2) + "\n")
    return [server, page]


if __name__ == "__main__":
    for path in write(Path(sys.prefix)):
        print(f"wrote {path}")
