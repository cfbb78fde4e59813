"""Local Sphinx extension of the book.

* Drops sphinx-thebe's scripts from every page: the book has no live-code (thebe) button,
  and jupyter-book 1.x registers thebe's inline configuration twice, which is a JavaScript
  error ("Identifier 'THEBE_JS_URL' has already been declared") on every page.
"""

from __future__ import annotations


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


def setup(app):
    app.connect("html-page-context", _drop_thebe, priority=900)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
