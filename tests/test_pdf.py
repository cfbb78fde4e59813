"""``make pdf``: the whole book in one PDF, with every chapter, typeset math, an outline and tags.

Reads ``_build/pdf/twolink-book.pdf`` (``make pdf``) or makes it from the built site when it is
missing or older than the site, in a subprocess: Playwright's sync API allows one instance per
process, and the browser tests' session fixture may hold it already. Text comes from poppler's
``pdftotext``.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from tests.browser.conftest import CHROMIUM, IN_CI

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))
import pdf  # noqa: E402

HTML = ROOT / "_build" / "html"
PDF = ROOT / "_build" / "pdf" / "twolink-book.pdf"
pytestmark = [pytest.mark.browser, pytest.mark.slow]


def _need(what: bool, msg: str):
    if not what:
        if IN_CI:
            pytest.fail(msg)
        pytest.skip(msg)


@pytest.fixture(scope="module")
def book_pdf() -> Path:
    _need((HTML / "index.html").exists(), "the book is not built: run `make book` first")
    _need(Path(CHROMIUM).exists() or shutil.which(CHROMIUM) is not None, f"no Chromium at {CHROMIUM}")
    _need(shutil.which("pdftotext") is not None, "pdftotext missing (apt-get install poppler-utils)")
    built = max(f.stat().st_mtime for f in HTML.rglob("*.html"))  # index.html is a redirect a rebuild may leave alone
    if not PDF.exists() or PDF.stat().st_mtime < built:
        cmd = [sys.executable, str(ROOT / "tools" / "pdf.py"), "--html", str(HTML), "--out", str(PDF)]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    return PDF


def text_of(path: Path) -> str:
    return subprocess.run(["pdftotext", "-layout", str(path), "-"], capture_output=True, text=True, check=True).stdout


def test_pdf_holds_every_chapter_with_typeset_math(book_pdf):
    from pypdf import PdfReader

    reader = PdfReader(book_pdf)
    text = text_of(book_pdf)
    outline = [getattr(o, "title", None) for o in reader.outline if not isinstance(o, list)]
    pages = [rel for rel, _ in pdf.toc_pages() if rel not in pdf.SKIP]
    assert len(outline) == len(pages) + 1, f"outline {outline} vs pages {pages}"  # + "Contents"
    flat = " ".join(text.split())
    for title in outline[1:]:
        assert " ".join(title.split())[:30] in flat, f"chapter {title!r} is not in the PDF text"
    for raw in ("$$", "\\begin", "\\frac"):
        assert raw not in text, f"raw TeX {raw!r} in the PDF: math was not typeset"
    assert len(reader.pages) > 5 * len(pages) // 2
    assert "Contents" in text[:3000], "no table of contents page"


def test_pdf_has_figures_and_equation_numbers(book_pdf):
    from pypdf import PdfReader

    reader = PdfReader(book_pdf)
    images = sum(len(p.images) for p in reader.pages[: min(len(reader.pages), 80)])
    assert images >= 10, f"only {images} images in the first pages"
    text = text_of(book_pdf)
    assert any(f"({n})" in text for n in range(1, 20)), "no numbered equation (n) in the text"


def test_pdf_outline_has_sections(book_pdf):
    from pypdf import PdfReader

    nested = [o for o in PdfReader(book_pdf).outline if isinstance(o, list)]
    assert nested and sum(len(n) for n in nested) >= 10, "the chapters' sections are not in the PDF outline"


def test_pdf_is_tagged_with_one_structure_tree(book_pdf):
    """Tagged PDF: /MarkInfo, /Lang and one /StructTreeRoot whose parent tree reaches every page (tools/pdf.py: TaggedMerge)."""
    from pypdf import PdfReader

    reader = PdfReader(book_pdf)
    catalog = reader.trailer["/Root"]
    assert catalog.get("/MarkInfo", {}).get("/Marked") == True, "the PDF is not marked as tagged"  # noqa: E712 (a BooleanObject)
    assert str(catalog.get("/Lang", "")).startswith("en"), "the PDF has no /Lang"
    assert "/StructTreeRoot" in catalog, "no structure tree: the merge dropped the tags"
    tree = catalog["/StructTreeRoot"].get_object()
    nums = tree["/ParentTree"].get_object()["/Nums"]
    keys = {int(nums[i]) for i in range(0, len(nums), 2)}
    missing = [i for i, p in enumerate(reader.pages) if p.get("/StructParents") is None or int(p["/StructParents"]) not in keys]
    assert not missing, f"pages {missing[:10]} have no entry in the structure tree's parent tree"
    pages = {p.indirect_reference.idnum for p in reader.pages}
    roles, stray, alt, stack = {}, 0, 0, [tree["/K"]]
    while stack:
        elem = stack.pop().get_object()
        if not hasattr(elem, "get"):
            continue  # a marked-content id
        role = str(elem.get("/S", ""))
        roles[role] = roles.get(role, 0) + 1
        alt += role == "/Figure" and "/Alt" in elem
        if "/Pg" in elem and elem.raw_get("/Pg").idnum not in pages:
            stray += 1
        kids = elem.get("/K")
        stack.extend(kids if isinstance(kids, list) else [] if kids is None else [kids])
    chapters = len([rel for rel, _ in pdf.toc_pages() if rel not in pdf.SKIP])
    assert roles.get("/Document") == 1 and roles.get("/Part") == chapters + 1, roles  # + the front matter
    assert stray == 0, f"{stray} structure elements point at pages that are not in the PDF"
    assert roles.get("/H1", 0) >= chapters and roles.get("/H2", 0) >= 10, roles
    assert alt >= 10, f"only {alt} figures carry their alt text"
