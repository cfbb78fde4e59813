"""Insert or update the launch cell at the top of every notebook (idempotent).

A notebook opened from a launch button (Binder, Colab, a JupyterHub) runs where ``twolink``
may not be installed. The launch cell installs it then, and only then::

    # Launch set-up (Binder, Colab, JupyterHub): install the book's helper package if it is missing.
    import importlib.util
    import os

    if importlib.util.find_spec("twolink") is None:
        _source = os.environ.get("TWOLINK_PIP_SOURCE", "git+https://github.com/you/twolink-book")
        %pip install --quiet $_source
        importlib.invalidate_caches()

``TWOLINK_PIP_SOURCE`` overrides where pip installs from (a local path, a wheel, a fork; the
launch test uses a local copy). The cell is tagged ``remove-cell`` (the site and the PDF do not
show it) and ``launch-install`` (how this tool finds it again). Where the package is installed,
as in ``make test`` and the book build, it does nothing.

Usage: ``python tools/launch_cell.py [--repo-url URL] [--check] [NOTEBOOK ...]``
(``make launch-cells REPO_URL=...``). The URL defaults to ``TWOLINK_REPO_URL``, else to
``repository.url`` of ``_config.yml``. With no notebook, all of ``notebooks/`` and ``book/``.
``--check`` writes nothing and exits 1 if a notebook would change.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import sys
from pathlib import Path

import yaml

sys.path.insert(0, str(Path(__file__).resolve().parent))
from strip_outputs import strip  # noqa: E402  (the kept outputs' execution counts follow the cells' positions)

ROOT = Path(__file__).resolve().parents[1]
TAG = "launch-install"
TAGS = ["remove-cell", TAG]
HEADER = "# Launch set-up (Binder, Colab, JupyterHub): install the book's helper package if it is missing."
_SOURCE = re.compile(r'os\.environ\.get\("TWOLINK_PIP_SOURCE", "([^"]*)"\)')


def default_repo_url() -> str:
    url = os.environ.get("TWOLINK_REPO_URL")
    if url:
        return url
    return yaml.safe_load((ROOT / "_config.yml").read_text())["repository"]["url"]


def cell_source(repo_url: str) -> str:
    """The launch cell's code for a repository URL (pip's ``git+`` form)."""
    if not re.match(r"^https://[\w.-]+/[\w.-]+/[\w.-]+/?$", repo_url):
        raise ValueError(f"repository URL must look like https://github.com/OWNER/REPO, got {repo_url!r}")
    return "\n".join(
        [
            HEADER,
            "import importlib.util",
            "import os",
            "",
            'if importlib.util.find_spec("twolink") is None:',
            f'    _source = os.environ.get("TWOLINK_PIP_SOURCE", "git+{repo_url.rstrip("/")}")',
            "    %pip install --quiet $_source",
            "    importlib.invalidate_caches()",
        ]
    )


def _is_launch_cell(cell: dict) -> bool:
    src = "".join(cell.get("source", ""))
    return cell.get("cell_type") == "code" and (TAG in cell.get("metadata", {}).get("tags", []) or src.startswith(HEADER))


def apply(nb: dict, repo_url: str) -> dict:
    """``nb`` with exactly one launch cell, first, for ``repo_url``; stored as ``tools/strip_outputs.py`` stores it."""
    cells = [c for c in nb.get("cells", []) if not _is_launch_cell(c)]
    old = next((c for c in nb.get("cells", []) if _is_launch_cell(c)), None)
    cell = {
        "cell_type": "code",
        "execution_count": None,
        "metadata": {"tags": list(TAGS)},
        "outputs": [],
        "source": cell_source(repo_url).splitlines(keepends=True),
    }
    if old is not None and "id" in old:
        cell["id"] = old["id"]
    elif nb.get("nbformat", 4) >= 4 and nb.get("nbformat_minor", 0) >= 5:
        cell["id"] = "launch-install"
    nb["cells"] = [cell, *cells]
    return strip(nb)


def install_source_of(path: Path) -> str | None:
    """The default pip source of a notebook's launch cell (``None`` if it has none)."""
    nb = json.loads(Path(path).read_text())
    for cell in nb.get("cells", []):
        if _is_launch_cell(cell):
            m = _SOURCE.search("".join(cell["source"]))
            return m.group(1) if m else None
    return None


def dumps(nb: dict) -> str:
    return json.dumps(nb, indent=1, ensure_ascii=False) + "\n"


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repo-url", default=None)
    ap.add_argument("--check", action="store_true")
    ap.add_argument("paths", nargs="*", type=Path)
    args = ap.parse_args(argv)
    url = args.repo_url or default_repo_url()
    paths = args.paths or sorted([*(ROOT / "notebooks").glob("*.ipynb"), *(ROOT / "book").glob("*.ipynb")])
    changed = []
    for path in paths:
        text = path.read_text()
        updated = apply(json.loads(text), url)
        if updated != json.loads(text):  # compare contents, not key order (nbformat's writer orders keys its own way)
            changed.append(path)
            if not args.check:
                path.write_text(dumps(updated))
    for p in changed:
        print(("would update " if args.check else "updated ") + str(p))
    return 1 if (args.check and changed) else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
