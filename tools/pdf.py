"""The whole book as one PDF (``make pdf``): the built pages printed by Chromium, then merged.

Serves ``_build/html`` on a loopback port, opens every page of the table of contents in
headless Chromium (Debian's, as the browser tests use), waits for MathJax to typeset, and prints
it with ``page.pdf()``: the math is typeset, equation numbers and figures are those of the
site, each precomputed slider and each animation prints as the frame it shows first, and the
theme's print style hides the sidebars (``tools/static/twolink.css`` wraps long code lines).
pypdf then merges the pages behind a title page and a table of contents with page numbers,
and writes the PDF outline (bookmarks): one entry per page, one per level-2 section. The API
reference stays on the site only (``SKIP``).

The PDF is tagged (accessible to screen readers and reflow): Chromium prints each page with
``tagged=True``, a structure tree made from the page's HTML (headings, paragraphs, lists,
tables, links, figures with their alt text). pypdf's page merge keeps none of it (it copies
pages, not the catalog's ``/StructTreeRoot``, and drops each page's ``/StructParents``), so
:class:`TaggedMerge` joins the trees itself: one ``/Document`` with one ``/Part`` per printed
page, the parent trees renumbered into one, ``/MarkInfo`` and ``/Lang`` set.

Usage: ``python tools/pdf.py [--html _build/html] [--out _build/pdf/twolink-book.pdf]``.
"""

from __future__ import annotations

import argparse
import html
import io
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
CHROMIUM = os.environ.get("TWOLINK_CHROMIUM", "/usr/bin/chromium")
ARGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
        "--disable-component-update", "--disable-sync", "--disable-dev-shm-usage"]  # fmt: skip
# The API reference is generated from the docstrings and stays on the site (in print it would be
# half of the pages); everything else of the table of contents is in the PDF.
SKIP = {"book/api.html"}
PDF_OPTIONS = dict(
    format="A4",
    print_background=True,
    tagged=True,
    margin={"top": "16mm", "bottom": "16mm", "left": "14mm", "right": "14mm"},
)
LANG = "en"


def toc_pages(toc_path: Path = ROOT / "_toc.yml") -> list[tuple[str, str | None]]:
    """(page.html, part caption or None) for every file of the table of contents, in order."""
    toc = yaml.safe_load(toc_path.read_text())
    pages = [(toc["root"] + ".html", None)]
    for part in toc.get("parts", [{"chapters": toc.get("chapters", [])}]):
        for ch in part.get("chapters", []):
            pages.append((ch["file"] + ".html", part.get("caption")))
            pages.extend((s["file"] + ".html", part.get("caption")) for s in ch.get("sections", []))
    return pages


def _serve(directory: Path):
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    proc = subprocess.Popen(
        [sys.executable, "-m", "http.server", str(port), "--bind", "127.0.0.1", "--directory", str(directory)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.time() + 30
    while time.time() < deadline:
        with socket.socket() as s:
            if s.connect_ex(("127.0.0.1", port)) == 0:
                return proc, f"http://127.0.0.1:{port}"
        time.sleep(0.1)
    proc.terminate()
    raise TimeoutError("the local server did not start")


def print_pages(base: str, pages: list[str]) -> list[dict]:
    """Print each page; return per page its title, its level-2 section titles and the PDF bytes."""
    from playwright.sync_api import sync_playwright

    out = []
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, headless=True, args=ARGS)
        page = browser.new_page()
        for rel in pages:
            page.goto(f"{base}/{rel}", wait_until="load")
            page.evaluate("() => window.MathJax && MathJax.startup ? MathJax.startup.promise : null")
            page.evaluate("() => Promise.all([...document.images].map(i => i.decode().catch(() => null)))")
            page.emulate_media(media="print")
            info = page.evaluate("""() => ({
                title: (document.querySelector('main h1') || document.querySelector('h1') || {textContent: document.title}).textContent.replace('#', '').trim(),
                sections: [...document.querySelectorAll('main section > h2')].map(h => h.textContent.replace('#', '').trim())})""")
            info["pdf"] = page.pdf(**PDF_OPTIONS)
            info["rel"] = rel
            out.append(info)
        browser.close()
    return out


def _front_matter(title: str, entries: list[tuple[str, str | None, int]]) -> bytes:
    """Title page and table of contents as HTML (printed by the same browser)."""
    rows, last_part = [], object()
    for name, part, page_no in entries:
        if part != last_part and part:
            rows.append(f'<tr><td colspan="2" class="part">{html.escape(part)}</td></tr>')
        last_part = part
        rows.append(f'<tr><td>{html.escape(name)}</td><td class="n">{page_no}</td></tr>')
    return f"""<!doctype html><html><head><meta charset="utf-8"><style>
        body {{ font-family: sans-serif; margin: 0; }}
        .title {{ height: 240mm; display: flex; flex-direction: column; justify-content: center; text-align: center; }}
        .title h1 {{ font-size: 34pt; margin: 0 0 8mm 0; }}
        h2 {{ page-break-before: always; font-size: 20pt; }}
        table {{ width: 100%; border-collapse: collapse; font-size: 12pt; }}
        td {{ padding: 1.5mm 0; border-bottom: 1px dotted #bbb; }} td.n {{ text-align: right; width: 20mm; }}
        td.part {{ font-weight: bold; padding-top: 5mm; border: none; }}
        </style></head><body><div class="title"><h1>{html.escape(title)}</h1>
        <p>An executable course companion, printed from the book's website</p></div>
        <h2>Contents</h2><table>{"".join(rows)}</table></body></html>""".encode()


def _print_html(doc: bytes) -> bytes:
    from playwright.sync_api import sync_playwright

    with tempfile.TemporaryDirectory() as tmp, sync_playwright() as pw:
        path = Path(tmp) / "front.html"
        path.write_bytes(doc)
        browser = pw.chromium.launch(executable_path=CHROMIUM, headless=True, args=ARGS)
        page = browser.new_page()
        page.goto(path.as_uri())
        pdf = page.pdf(**PDF_OPTIONS)
        browser.close()
    return pdf


def _section_pages(reader, sections: list[str]) -> list[tuple[str, int]]:
    """(section, page index in this chapter's PDF) found by the section title in the page text."""
    texts = [" ".join((p.extract_text() or "").split()) for p in reader.pages]
    found, start = [], 0
    for sec in sections:
        words = " ".join(sec.split())
        for i in range(start, len(texts)):
            if words[:40] in texts[i]:
                found.append((sec, i))
                start = i
                break
    return found


def _number_tree(node) -> list[tuple[int, object]]:
    """(key, value) pairs of a PDF number tree (its ``/Nums``, and those of its ``/Kids``)."""
    node = node.get_object()
    nums = node.get("/Nums", [])
    pairs = [(int(nums[i]), nums[i + 1]) for i in range(0, len(nums), 2)]
    for kid in node.get("/Kids", []):
        pairs += _number_tree(kid)
    return pairs


class TaggedMerge:
    """Append tagged PDFs to a :class:`pypdf.PdfWriter` keeping their structure trees.

    Each appended PDF's tree becomes a ``/Part`` of one ``/Document``; its parent-tree keys
    (the pages' ``/StructParents`` and the annotations' ``/StructParent``) are shifted past
    those of the PDFs before it. Call :meth:`finish` once, after the last :meth:`append`.
    """

    def __init__(self, writer, lang: str = LANG):
        from pypdf.generic import ArrayObject, DictionaryObject, NameObject, TextStringObject

        self.writer, self.lang = writer, lang
        self.root = writer._add_object(DictionaryObject({NameObject("/Type"): NameObject("/StructTreeRoot")}))
        self.kids = ArrayObject()
        self.document = writer._add_object(
            DictionaryObject(
                {
                    NameObject("/Type"): NameObject("/StructElem"),
                    NameObject("/S"): NameObject("/Document"),
                    NameObject("/P"): self.root,
                    NameObject("/Lang"): TextStringObject(lang),
                    NameObject("/K"): self.kids,
                }
            )
        )
        self.nums: list[tuple[int, object]] = []
        self.next_key = 0
        self.untagged = 0

    def append(self, reader) -> int:
        """Add every page of ``reader`` and its structure tree; return the index of its first page."""
        from pypdf.generic import NameObject, NumberObject

        first = len(self.writer.pages)
        added = [self.writer.add_page(p) for p in reader.pages]
        src = reader.root_object.get("/StructTreeRoot")
        if src is None:
            self.untagged += 1
            return first
        tree = src.get_object().clone(self.writer)  # after the pages: its /Pg and /Obj point at the added copies
        off = self.next_key
        for page, copy in zip(reader.pages, added):
            if "/StructParents" in page:  # pypdf's add_page drops it
                copy[NameObject("/StructParents")] = NumberObject(int(page["/StructParents"]) + off)
            for annot in copy.get("/Annots", []):
                annot = annot.get_object()
                if "/StructParent" in annot:
                    annot[NameObject("/StructParent")] = NumberObject(int(annot["/StructParent"]) + off)
        pairs = _number_tree(tree["/ParentTree"]) if "/ParentTree" in tree else []
        self.nums += [(k + off, v) for k, v in pairs]
        self.next_key = off + max(int(tree.get("/ParentTreeNextKey", 0)), 1 + max((k for k, _ in pairs), default=-1))
        kids = tree.get("/K", [])
        for kid in kids if isinstance(kids, list) else [kids]:
            elem = kid.get_object()
            if elem.get("/S") == "/Document":
                elem[NameObject("/S")] = NameObject("/Part")
            elem[NameObject("/P")] = self.document
            self.kids.append(kid)
        return first

    def finish(self) -> None:
        """Write the joined structure tree and mark the document tagged."""
        from pypdf.generic import ArrayObject, BooleanObject, DictionaryObject, NameObject, NumberObject, TextStringObject

        w = self.writer
        nums = ArrayObject()
        for k, v in sorted(self.nums, key=lambda kv: kv[0]):
            nums += [NumberObject(k), v]
        self.root.get_object().update(
            {
                NameObject("/K"): self.document,
                NameObject("/ParentTree"): w._add_object(DictionaryObject({NameObject("/Nums"): nums})),
                NameObject("/ParentTreeNextKey"): NumberObject(self.next_key),
            }
        )
        catalog = w._root_object
        catalog[NameObject("/StructTreeRoot")] = self.root
        catalog[NameObject("/MarkInfo")] = DictionaryObject({NameObject("/Marked"): BooleanObject(True)})
        catalog[NameObject("/Lang")] = TextStringObject(self.lang)
        catalog[NameObject("/ViewerPreferences")] = DictionaryObject({NameObject("/DisplayDocTitle"): BooleanObject(True)})


def build_pdf(html_dir: Path, out: Path) -> Path:
    from pypdf import PdfReader, PdfWriter

    cfg = yaml.safe_load((ROOT / "_config.yml").read_text())
    toc = [(rel, part) for rel, part in toc_pages() if (html_dir / rel).exists() and rel not in SKIP]
    proc, base = _serve(html_dir)
    try:
        printed = print_pages(base, [rel for rel, _ in toc])
    finally:
        proc.terminate()
        proc.wait(10)
    readers = [PdfReader(io.BytesIO(p["pdf"])) for p in printed]
    # the front matter's own length decides the page numbers it prints: lay it out twice
    n_front = 2
    for _ in range(2):
        start, entries = n_front + 1, []
        for (_rel, part), info, reader in zip(toc, printed, readers):
            entries.append((info["title"], part, start))
            start += len(reader.pages)
        front = PdfReader(io.BytesIO(_print_html(_front_matter(cfg.get("title", "The book"), entries))))
        if len(front.pages) == n_front:
            break
        n_front = len(front.pages)
    writer = PdfWriter()
    tagged = TaggedMerge(writer)
    tagged.append(front)
    writer.add_outline_item(title="Contents", page_number=1)
    for (name, _part, first), info, reader in zip(entries, printed, readers):
        offset = tagged.append(reader)
        parent = writer.add_outline_item(title=name, page_number=offset)
        for sec, idx in _section_pages(reader, info["sections"]):
            writer.add_outline_item(title=sec, page_number=offset + idx, parent=parent)
        assert offset + 1 == first, (name, offset, first)
    tagged.finish()
    if tagged.untagged:
        print(f"WARNING: {tagged.untagged} printed page(s) came without a structure tree (this Chromium does not tag PDFs?)")
    writer.add_metadata({"/Title": cfg.get("title", ""), "/Author": cfg.get("author", "")})
    out.parent.mkdir(parents=True, exist_ok=True)
    with out.open("wb") as f:
        writer.write(f)
    return out


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--html", type=Path, default=ROOT / "_build" / "html")
    ap.add_argument("--out", type=Path, default=ROOT / "_build" / "pdf" / "twolink-book.pdf")
    args = ap.parse_args(argv)
    if not (args.html / "index.html").exists():
        print(f"{args.html} has no built book: run `make book` first", file=sys.stderr)
        return 2
    t0 = time.perf_counter()
    path = build_pdf(args.html, args.out)
    from pypdf import PdfReader

    n = len(PdfReader(path).pages)
    print(f"wrote {path} ({n} pages, {path.stat().st_size / 1e6:.1f} MB) in {time.perf_counter() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
