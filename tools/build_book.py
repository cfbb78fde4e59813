"""Build the book strictly into ``_build/html``.

Writes the effective configuration to ``_build/_config.yml`` from ``_config.yml`` plus two
things decided at build time:

* the offline assets staged by ``tools/offline_assets.py`` (MathJax, require.js, the
  widget manager), when present;
* the repository URL in the environment variable ``TWOLINK_REPO_URL`` (``make book
  REPO_URL=https://github.com/you/twolink-book``): with it, the repository, Binder and Colab
  buttons appear; without it, none of them does (no dead buttons).

Extra ``jupyter-book build`` arguments may follow on the command line.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
SITE = ROOT / "_assets" / "site"
OUT = ROOT / "_build"


def effective_config(repo_url: str | None, offline: bool) -> dict:
    cfg = yaml.safe_load((ROOT / "_config.yml").read_text())
    local = cfg.setdefault("sphinx", {}).get("local_extensions") or {}
    cfg["sphinx"]["local_extensions"] = {name: str(ROOT / path) for name, path in local.items()}  # the config moves to _build/
    sphinx = cfg["sphinx"].setdefault("config", {})
    html = cfg.setdefault("html", {})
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
        }
    else:
        html.update(use_repository_button=False, use_issues_button=False, use_edit_page_button=False)
        cfg["launch_buttons"] = {"binderhub_url": "", "colab_url": "", "jupyterhub_url": "", "thebe": False}
    return cfg


def main(argv: list[str]) -> int:
    repo_url = os.environ.get("TWOLINK_REPO_URL") or None
    offline = (SITE / ".complete").exists()
    OUT.mkdir(exist_ok=True)
    cfg_path = OUT / "_config.yml"
    cfg_path.write_text(yaml.safe_dump(effective_config(repo_url, offline), sort_keys=False))
    os.environ["TWOLINK_STATIC_BUILD"] = "1"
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
    if rc == 0:
        print(f"\nThe book is in {OUT / 'html'}; open {OUT / 'html' / 'index.html'} in a browser.")
        if not offline:
            print("Note: offline assets were not staged (no npm): pages load MathJax and widget JS from CDNs.")
    return rc


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
