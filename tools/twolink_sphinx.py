"""Local Sphinx extension of the book.

* Drops sphinx-thebe's scripts from every page: the book has no live-code (thebe) button,
  and jupyter-book 1.x registers thebe's inline configuration twice, which is a JavaScript
  error ("Identifier 'THEBE_JS_URL' has already been declared") on every page.
* Shows the split of every chapter in the sidebar: under each chapter's entry, a "Core path"
  link (to its first section) and one link per level-2 section whose title starts with
  "Going further" (the theme itself lists pages only, never their sections).
* Adds ``static/twolink.css`` (the sidebar split's look, and print rules for ``make pdf``).
* Accessibility (WCAG 2.1 AA, checked by axe-core in ``tests/browser/test_site.py``): each fix is
  made where the markup is written, and leaves the rest of it as the theme or extension wrote it:

  - the theme's search field button and colour-mode button (pydata-sphinx-theme components)
    are the theme's own templates, included through ``templates/`` and passed through a Jinja
    filter that drops only the accessible name that hid their visible text ("Search Ctrl+K"
    was named "Search"; the colour-mode button, named "Color mode", showed an icon titled
    "System Settings"): WCAG 2.5.3 "label in name";
  - myst-nb's "Show code cell source" summaries lose their ``aria-label="Toggle hidden
    content"``: their name becomes the text they show;
  - the references' citation entries (docutils, for sphinxcontrib-bibtex) get the role
    ``listitem`` their ``role="list"`` container requires, in place of the deprecated
    ``doc-biblioentry``.
"""

from __future__ import annotations

import re
from pathlib import Path

from docutils import nodes
from markupsafe import Markup

FURTHER = "Going further"
STATIC = Path(__file__).resolve().parent / "static"
TEMPLATES = Path(__file__).resolve().parent / "templates"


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


# ---------------------------------------------------------------------------------------- accessibility

_START_TAG = re.compile(r"<(button|i)\b[^>]*>")


def label_in_name(html: str) -> Markup:
    """A theme button's HTML without the names that hide its visible text (WCAG 2.5.3, "label in name").

    A button that shows text is named by that text (its ``aria-label`` goes, and with it the
    mismatch); the icons of a button named by its ``aria-label`` lose their ``title`` (Font
    Awesome makes a titled icon an image named by the title, which the visible name then lacks).

    Examples
    --------
    >>> str(label_in_name('<button class="b" aria-label="Search"><span>Search</span> Ctrl+K</button>'))
    '<button class="b"><span>Search</span> Ctrl+K</button>'
    >>> str(label_in_name('<button aria-label="Color mode"><i class="fa" title="Light"></i></button>'))
    '<button aria-label="Color mode"><i class="fa"></i></button>'
    """
    shows_text = bool(re.sub(r"<[^>]*>|\s+", "", html.replace("&nbsp;", "")))

    def fix(m: re.Match) -> str:
        tag = m.group(0)
        if m.group(1) == "button" and shows_text:
            return re.sub(r'\s+aria-label="[^"]*"', "", tag)
        if m.group(1) == "i":
            return re.sub(r'\s+title="[^"]*"', "", tag)
        return tag

    return Markup(_START_TAG.sub(fix, str(html)))


def _rewriting(visit, old: str, new: str):
    """A node visitor that runs ``visit``, then replaces ``old`` by ``new`` in the HTML it wrote."""

    def wrapped(self, node):
        start = len(self.body)
        visit(self, node)
        self.body[start:] = [part.replace(old, new) for part in self.body[start:]]

    return wrapped


def _depart_citation(self, node):
    type(self).depart_citation(self, node)


def _accessible_markup(app):
    """Register the filter of the theme templates and the two visitors (every extension is set up by now)."""
    templates = getattr(app.builder, "templates", None)
    if templates is not None and hasattr(templates, "environment"):
        templates.environment.filters["label_in_name"] = label_in_name
    # citation entries: the role their role="list" container requires, not the deprecated doc-biblioentry
    visit_citation = _rewriting(
        lambda self, node: type(self).visit_citation(self, node), 'role="doc-biblioentry"', 'role="listitem"'
    )
    app.add_node(nodes.citation, override=True, html=(visit_citation, _depart_citation))
    try:
        from myst_nb.sphinx_ import HideCodeCellNode, depart_HideCellInput, visit_HideCellInput
    except ImportError:
        return
    # "Show code cell source" summaries: named by the text they show
    summary_by_text = _rewriting(visit_HideCellInput, '<summary aria-label="Toggle hidden content">', "<summary>")
    app.add_node(HideCodeCellNode, override=True, html=(summary_by_text, depart_HideCellInput))


def _add_static(app, config):
    config.html_static_path = [*config.html_static_path, str(STATIC)]
    # first, so that the filtered theme components (templates/) stand in for the theme's own
    config.templates_path = [str(TEMPLATES), *config.templates_path]


def setup(app):
    app.connect("config-inited", _add_static)
    app.connect("builder-inited", _accessible_markup)
    app.add_css_file("twolink.css")
    app.connect("html-page-context", _drop_thebe, priority=900)
    app.connect("html-page-context", _sidebar_split, priority=900)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
