"""Local Sphinx extension of the book.

* Drops sphinx-thebe's scripts from every page: the book has no live-code (thebe) button,
  and jupyter-book 1.x registers thebe's inline configuration twice, which is a JavaScript
  error ("Identifier 'THEBE_JS_URL' has already been declared") on every page.
* Shows the split of every chapter in the sidebar: under each chapter's entry, a "Core path"
  link (to its first section) and one link per level-2 section whose title starts with
  "Going further" (the theme itself lists pages only, never their sections).
* Adds ``static/twolink.css`` (the sidebar split's look, and print rules for ``make pdf``).
"""

from __future__ import annotations

from pathlib import Path

from docutils import nodes

FURTHER = "Going further"
STATIC = Path(__file__).resolve().parent / "static"


def _drop_thebe(app, pagename, templatename, context, doctree):
    files = context.get("script_files")
    if not files:
        return
    keep = []
    for js in files:
        name = str(getattr(js, "filename", js) or "")
        body = str(getattr(js, "attributes", {}).get("body", "")) if hasattr(js, "attributes") else ""
        if "thebe" in name or "THEBE_JS_URL" in body:
            continue
        keep.append(js)
    context["script_files"] = keep


def chapter_sections(env, docname: str) -> list[tuple[str, str]]:
    """(title, anchor) of the level-2 sections of a page, in order."""
    toc = env.tocs.get(docname)
    if toc is None or not len(toc) or len(toc[0]) < 2:
        return []
    out = []
    for item in toc[0][1].children:
        if isinstance(item, nodes.list_item) and len(item):
            ref = next(iter(item[0].findall(nodes.reference)), None)
            if ref is not None:
                out.append((ref.astext(), ref.get("anchorname", "")))
    return out


def split_entries(sections: list[tuple[str, str]]) -> list[tuple[str, str, str]]:
    """(css class, label, anchor) of a chapter's sidebar split; empty when it has no "Going further" section.

    Examples
    --------
    >>> split_entries([("Frames", "#frames"), ("Going further: chaos", "#chaos")])
    [('twolink-core', 'Core path', '#frames'), ('twolink-further', 'Going further: chaos', '#chaos')]
    """
    further = [(t, a) for t, a in sections if t.startswith(FURTHER)]
    if not further:
        return []
    core = next(((t, a) for t, a in sections if not t.startswith(FURTHER)), None)
    out = [("twolink-core", "Core path", core[1])] if core else []
    return out + [("twolink-further", t, a) for t, a in further]


def _sidebar_split(app, pagename, templatename, context, doctree):
    original = context.get("generate_toctree_html")
    pathto = context.get("pathto")
    if original is None or pathto is None:
        return
    chapters = {}
    for docname in sorted(app.env.found_docs):
        entries = split_entries(chapter_sections(app.env, docname))
        if entries:
            chapters[pathto(docname)] = entries

    def with_split(kind, *args, **kwargs):
        soup = original(kind, *args, **kwargs)
        if kind != "sidebar" or isinstance(soup, str) or not chapters:
            return soup
        for a in soup.select("li.toctree-l1 > a.reference.internal"):
            href = a.get("href", "")
            page = href.split("#")[0] or pathto(pagename)
            entries = chapters.get(page) if href != "#" else chapters.get(pathto(pagename))
            if not entries:
                continue
            if href.startswith("#"):  # this page's own entry: its sections are anchors on the page itself
                page = ""
            ul = soup.new_tag("ul", attrs={"class": "twolink-split"})
            for css, label, anchor in entries:
                li = soup.new_tag("li", attrs={"class": css})
                link = soup.new_tag("a", attrs={"class": "reference internal", "href": f"{page}{anchor}"})
                link.string = label
                li.append(link)
                ul.append(li)
            a.insert_after(ul)
        return soup

    context["generate_toctree_html"] = with_split


def _add_static(app, config):
    config.html_static_path = [*config.html_static_path, str(STATIC)]


def setup(app):
    app.connect("config-inited", _add_static)
    app.add_css_file("twolink.css")
    app.connect("html-page-context", _drop_thebe, priority=900)
    app.connect("html-page-context", _sidebar_split, priority=900)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
