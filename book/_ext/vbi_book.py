"""Sphinx extension of the vbi-oma book: every script once per page.

With jupyter-book 1.x on Sphinx 7.4 some extensions register their scripts twice (the
thebe configuration ``const THEBE_JS_URL = ...`` and MathJax itself), which a browser
reports as console errors ("Identifier 'THEBE_JS_URL' has already been declared", MathJax
"Cannot set property Package").  This hook keeps the first copy of each script (same file,
or same inline body) when a page is written.  Loaded through ``sphinx.local_extensions``
in ``_config.yml``.
"""
from __future__ import annotations


def _dedupe_scripts(app, pagename, templatename, context, doctree):
    """Drop repeated entries of ``script_files`` (same src, or same inline body)."""
    scripts = context.get("script_files")
    if not scripts:
        return
    seen, kept = set(), []
    for js in scripts:
        name = str(getattr(js, "filename", js) or "")  # "" for an inline script
        body = (getattr(js, "attributes", None) or {}).get("body", "")
        key = ("src", name.split("?")[0]) if name else ("body", body)
        if key in seen:
            continue
        seen.add(key)
        kept.append(js)
    context["script_files"] = kept


def setup(app):
    """Register the page hook (late, after the extensions have added their scripts)."""
    app.connect("html-page-context", _dedupe_scripts, priority=900)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
