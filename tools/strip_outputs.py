"""Strip notebook outputs, keeping only the small text outputs that nbval compares.

A code cell keeps its outputs only if its source contains ``# NBVAL_CHECK_OUTPUT`` and all of
them are plain text streams or ``text/plain`` results (no images, HTML or widgets). Execution
counts, widget state and volatile metadata are removed everywhere. With ``--check`` nothing is
written and the exit status says whether any notebook would change (used by the tests).

Usage: ``python tools/strip_outputs.py [--check] [--execute] notebooks/*.ipynb``; ``--execute``
first runs each notebook (in its folder) to refresh the kept outputs.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

MARK = "NBVAL_CHECK_OUTPUT"
KEEP_MIME = {"text/plain"}


def _keep(output: dict) -> bool:
    if output.get("output_type") == "stream":
        return True
    if output.get("output_type") in ("execute_result", "display_data"):
        return set(output.get("data", {})) <= KEEP_MIME
    return False


def strip(nb: dict) -> dict:
    nb.get("metadata", {}).pop("widgets", None)
    n_code = 0
    for cell in nb.get("cells", []):
        cell.get("metadata", {}).pop("execution", None)
        cell.get("metadata", {}).pop("collapsed", None)
        if cell.get("cell_type") != "code":
            cell.pop("outputs", None)
            cell.pop("execution_count", None)
            continue
        n_code += 1
        src = "".join(cell.get("source", ""))
        outs = cell.get("outputs", [])
        if MARK in src and outs and all(_keep(o) for o in outs):
            # nbval compares only cells that carry an execution count: number them by position (stable)
            for o in outs:
                if "execution_count" in o:
                    o["execution_count"] = n_code
            cell["outputs"] = outs
            cell["execution_count"] = n_code
        else:
            cell["outputs"] = []
            cell["execution_count"] = None
    return nb


def dumps(nb: dict) -> str:
    return json.dumps(nb, indent=1, ensure_ascii=False) + "\n"


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true")
    ap.add_argument("--execute", action="store_true")
    ap.add_argument("paths", nargs="+", type=Path)
    args = ap.parse_args(argv)
    changed = []
    for path in args.paths:
        if args.execute:
            subprocess.run(
                [
                    sys.executable,
                    "-m",
                    "jupyter",
                    "nbconvert",
                    "--to",
                    "notebook",
                    "--execute",
                    "--inplace",
                    "--ExecutePreprocessor.timeout=600",
                    path.name,
                ],
                cwd=path.parent,
                check=True,
            )
        text = path.read_text()
        new = dumps(strip(json.loads(text)))
        if new != text:
            changed.append(path)
            if not args.check:
                path.write_text(new)
    for p in changed:
        print(("would strip " if args.check else "stripped ") + str(p))
    return 1 if (args.check and changed) else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
