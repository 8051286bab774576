"""The book as a reader sees it: every page in headless Chromium at 1280 x 900.

The book is built from the notebooks' COMMITTED outputs (``execute_notebooks: off``, a copy
of ``book/`` in a temporary folder, so nothing is executed and ``book/_build`` is left
alone), served over HTTP on localhost, and every page is opened in Debian's ``chromium``
driven by Playwright (``executable_path``; Playwright's own browsers are never downloaded).
On every page:

- no console error and no uncaught exception;
- math rendered: MathJax output present where the page has math, no raw ``$`` (or TeX such
  as ``x_{...}``) left in the text outside code;
- every image loads and has real alt text, every figure has a caption, and every image in
  a notebook output is a captioned figure (no bare ``plt.show()``);
- no table, output or code block is wider than its container (nothing cut off at 1280 px);
- no broken internal link (target page and ``#anchor`` exist).

Without chromium or Playwright the module is skipped with one line saying why.
``KNOWN_EXCEPTIONS`` lists the (page, check) pairs of chapters not yet converted by their
owners; the coordinator empties it as they land.
"""
from __future__ import annotations

import functools
import http.server
import os
import re
import shutil
import subprocess
import sys
import threading
from pathlib import Path
from urllib.parse import unquote, urljoin, urlparse

import pytest

ROOT = Path(__file__).resolve().parents[1]
BOOK = ROOT / "book"
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
try:
    from playwright.sync_api import sync_playwright
except ImportError:  # pragma: no cover - playwright is in the lock
    sync_playwright = None

if CHROMIUM is None:
    pytest.skip("browser test skipped: no chromium on PATH (.ci/run installs Debian's chromium)",
                allow_module_level=True)
if sync_playwright is None:
    pytest.skip("browser test skipped: the playwright package is not installed",
                allow_module_level=True)

CHECKS = ("console", "math", "figures", "overflow", "links")
#: (page, check) pairs allowed to fail until their chapter is converted (documented; the
#: coordinator empties this as the chapters land).  Page names are the HTML file stems.
KNOWN_EXCEPTIONS: dict[tuple[str, str], str] = {
}
SKIP_PAGES = {"genindex", "search", "py-modindex"}
VIEWPORT = {"width": 1280, "height": 900}

# Collects, in the page, what the checks need (run after MathJax has typeset).
_PROBE = r"""
() => {
  const out = {math: [], figures: [], overflow: [], anchors: [], links: []};
  const main = document.querySelector("main") || document.body;
  const hasMath = main.querySelector(".math, span.math, div.math") !== null;
  const mjx = main.querySelectorAll("mjx-container").length;
  if (hasMath && mjx === 0) out.math.push("page has math but no MathJax output");
  // raw TeX in text outside code, math output and scripts
  const walker = document.createTreeWalker(main, NodeFilter.SHOW_TEXT);
  const skip = "pre, code, mjx-container, script, style, .math, .highlight, textarea";
  let node;
  while ((node = walker.nextNode())) {
    const el = node.parentElement;
    if (!el || el.closest(skip)) continue;
    const t = node.textContent;
    if (t.includes("$")) out.math.push("raw $ in text: " + t.trim().slice(0, 80));
    const m = t.match(/[A-Za-z\)]_\{|\\(frac|alpha|beta|left|right|mathrm)\b/);
    if (m) out.math.push("raw TeX in text: " + t.trim().slice(0, 80));
  }
  for (const img of main.querySelectorAll("img")) {
    const name = img.getAttribute("src") || "";
    if (!img.complete || img.naturalWidth === 0) out.figures.push("image does not load: " + name);
    const alt = (img.getAttribute("alt") || "").trim();
    if (!alt || /^[0-9a-f]{16,}(\.\w+)?$/i.test(alt) || alt === name.split("/").pop())
      out.figures.push("no real alt text: " + name + " (alt=" + JSON.stringify(alt) + ")");
    if (img.closest(".cell_output, .output") && !img.closest("figure"))
      out.figures.push("notebook image outside a captioned figure: " + name);
  }
  for (const fig of main.querySelectorAll("figure")) {
    const cap = fig.querySelector("figcaption");
    if (!cap || !cap.textContent.trim()) out.figures.push("figure without caption: " +
      (fig.id || (fig.querySelector("img") || {}).src || "?"));
  }
  const article = main.querySelector("article") || main;
  const limit = article.getBoundingClientRect().right + 1;
  const sel = "table, pre, div.cell_output, div.output, div.highlight, div.math, mjx-container[display=true]";
  for (const el of main.querySelectorAll(sel)) {
    const r = el.getBoundingClientRect();
    if (r.width === 0) continue;
    const scrolls = el.scrollWidth > el.clientWidth + 1;
    if (scrolls || r.right > limit) {
      const text = (el.innerText || "").trim().split("\n")[0].slice(0, 60);
      out.overflow.push(`${el.tagName.toLowerCase()}.${el.className.split(" ")[0]} ` +
        `${el.scrollWidth}px in ${el.clientWidth}px: ${JSON.stringify(text)}`);
    }
  }
  for (const el of document.querySelectorAll("[id]")) out.anchors.push(el.id);
  for (const a of document.querySelectorAll("a[href]")) out.links.push(a.getAttribute("href"));
  return out;
}
"""


def _build(dest: Path) -> Path:
    """Build a copy of book/ with execution off; return the HTML folder."""
    src = dest / "book"
    shutil.copytree(BOOK, src, ignore=shutil.ignore_patterns("_build", ".ipynb_checkpoints"))
    config = src / "_config.yml"
    text = config.read_text(encoding="utf-8")
    text, n = re.subn(r"execute_notebooks:\s*\S+", 'execute_notebooks: "off"', text)
    assert n == 1, "book/_config.yml: execute_notebooks not found"
    config.write_text(text, encoding="utf-8")
    exe = Path(sys.executable).with_name("jupyter-book")
    proc = subprocess.run([str(exe), "build", "--all", "--warningiserror", "--keep-going",
                           "--quiet", str(src)], capture_output=True, text=True, cwd=dest)
    assert proc.returncode == 0, "book build failed:\n" + (proc.stdout + proc.stderr)[-4000:]
    return src / "_build" / "html"


class _Quiet(http.server.SimpleHTTPRequestHandler):
    def log_message(self, *args):  # noqa: D401 - no request log on stderr
        pass


def collect_findings(workdir: Path) -> dict[str, dict[str, list[str]]]:
    """Build the book in `workdir`, open every page: {page: {check: [problems]}}."""
    html = _build(workdir)
    pages = sorted(p for p in html.glob("*.html") if p.stem not in SKIP_PAGES
                   and 'http-equiv="Refresh"' not in p.read_text("utf-8")[:2000])
    handler = functools.partial(_Quiet, directory=str(html))
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    base = f"http://127.0.0.1:{server.server_address[1]}/"
    result: dict[str, dict[str, list[str]]] = {}
    anchors: dict[str, set[str]] = {}
    links: dict[str, list[str]] = {}
    try:
        with sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])
            page = browser.new_page(viewport=VIEWPORT)
            errors: list[str] = []
            page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
            page.on("pageerror", lambda e: errors.append(str(e)))
            page.on("requestfailed", lambda r: errors.append(f"request failed: {r.url}"))
            page.on("response", lambda r: errors.append(f"HTTP {r.status}: {r.url}")
                    if r.status >= 400 else None)
            for p in pages:
                errors.clear()
                page.goto(base + p.name, wait_until="load")
                page.evaluate("() => (window.MathJax && MathJax.startup && MathJax.startup.promise)"
                              " ? MathJax.startup.promise : null")
                page.wait_for_timeout(200)
                probe = page.evaluate(_PROBE)
                result[p.stem] = {"console": list(errors), "math": probe["math"],
                                  "figures": probe["figures"], "overflow": probe["overflow"],
                                  "links": []}
                anchors[p.name] = set(probe["anchors"])
                links[p.name] = probe["links"]
            browser.close()
    finally:
        server.shutdown()
    for name, hrefs in links.items():
        for href in hrefs:
            url = urlparse(urljoin(base + name, href))
            if not url.geturl().startswith(base) or url.scheme not in ("http", "https"):
                continue
            target = unquote(url.path).lstrip("/") or "index.html"
            if not (html / target).exists():
                result[Path(name).stem]["links"].append(f"{href}: no such file")
            elif url.fragment and target.endswith(".html"):
                ids = anchors.get(target)
                if ids is None:
                    ids = set(re.findall(r'id="([^"]+)"', (html / target).read_text("utf-8")))
                if unquote(url.fragment) not in ids:
                    result[Path(name).stem]["links"].append(f"{href}: no #{url.fragment}")
    return result


@pytest.fixture(scope="module")
def findings(tmp_path_factory):
    """{page: {check: [problems]}} for every page of the built book."""
    return collect_findings(tmp_path_factory.mktemp("browser"))


@pytest.mark.slow
@pytest.mark.parametrize("check", CHECKS)
def test_every_page(findings, check):
    problems = {page: found[check] for page, found in findings.items()
                if found[check] and (page, check) not in KNOWN_EXCEPTIONS}
    assert not problems, "\n".join(f"{page}: {msg}" for page, msgs in problems.items()
                                   for msg in msgs[:8])


def test_known_exceptions_are_named_pages():
    """The exception list names real chapters and checks (no stale typos)."""
    stems = {p.stem for p in BOOK.glob("*.ipynb")} | {p.stem for p in BOOK.glob("*.md")}
    for page, check in KNOWN_EXCEPTIONS:
        assert page in stems and check in CHECKS, (page, check)
