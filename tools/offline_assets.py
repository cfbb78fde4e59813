"""Fetch and stage the web assets the built book serves itself (read offline, no CDN).

Installs the pinned npm packages of ``_assets/package.json`` (MathJax 3, require.js, the
ipywidgets HTML manager) and copies the files the site needs into ``_assets/site/``, which
the book build adds to ``html_static_path``. Without npm the book still builds, but its pages
then load those assets from CDNs: this script says so plainly and exits 0.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
ASSETS = ROOT / "_assets"
SITE = ASSETS / "site"
NODE = ASSETS / "node_modules"
COPIES = {
    "mathjax": NODE / "mathjax" / "es5",
    "require.min.js": NODE / "requirejs" / "require.js",
    "html-manager": NODE / "@jupyter-widgets" / "html-manager" / "dist",
}
STAMP = SITE / ".complete"


def main() -> int:
    lock = ASSETS / "package-lock.json"
    if STAMP.exists() and STAMP.stat().st_mtime >= lock.stat().st_mtime:
        return 0
    npm = shutil.which("npm")
    if npm is None:
        print(
            "WARNING: npm was not found, so MathJax, require.js and the widget manager are not staged.\n"
            "         The book still builds, but its pages will load these assets from CDNs\n"
            "         (math shows as raw TeX when read offline). Install Node.js/npm and re-run.",
            file=sys.stderr,
        )
        return 0
    subprocess.run([npm, "ci", "--no-audit", "--no-fund", "--ignore-scripts", "--loglevel=error"], cwd=ASSETS, check=True)
    if SITE.exists():
        shutil.rmtree(SITE)
    SITE.mkdir(parents=True)
    for name, src in COPIES.items():
        dst = SITE / name
        if src.is_dir():
            shutil.copytree(src, dst, ignore=shutil.ignore_patterns("*.map", "*.LICENSE.txt", "*.md"))
        else:
            shutil.copy2(src, dst)
    STAMP.touch()
    print(f"staged offline web assets in {SITE.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
