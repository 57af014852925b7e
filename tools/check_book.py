"""Check the built book in a real browser, offline.

Serves ``_build/html`` on localhost, opens every page in headless Chromium (Debian's
``chromium`` package, driven by Playwright) and fails if a page has

* a JavaScript error (an uncaught exception or a console error),
* a failed request, or any request that leaves localhost (the book must work offline),
* unrendered math: TeX left as text, or a MathJax error,
* a broken image,
* an internal link to nowhere (a missing page or a missing anchor),
* a figure in a chapter without a caption,
* a visible code cell that holds only checks (``assert`` lines: those cells are ``remove-cell``),
* at a phone's width (390 px), content wider than the page: the page itself scrolls sideways
  (a table or a figure must wrap, shrink or scroll inside its own box).

It saves full-page screenshots of each chapter at 1400 px and at 390 px under
``_build/screenshots``. Usage::

    python tools/check_book.py [_build/html] [--chromium /usr/bin/chromium]

Exit status 0 if every page passes, 1 otherwise (each problem is printed on its own line).
"""

from __future__ import annotations

import argparse
import functools
import http.server
import re
import sys
import threading
from pathlib import Path
from urllib.parse import unquote, urldefrag, urljoin, urlparse

# Console messages of the themes themselves that are not errors of this book: pydata-sphinx-theme
# logs this on a browser's very first visit, before it has stored a colour mode (its inline
# script reads an empty localStorage entry); sphinx-book-theme offers no option to set one.
KNOWN_THEME_CONSOLE = ("Got invalid theme mode: . Resetting to auto.",)

SKIP_DIRS = {"_static", "_sources", "_images", "_sphinx_design_static", "_panels_static"}
CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--disable-default-apps", "--disable-extensions"]

MATH_CHECK = """
async () => {
  if (window.MathJax && MathJax.startup && MathJax.startup.promise) { await MathJax.startup.promise; }
  const out = {raw: [], errors: 0, math: 0, rendered: 0};
  for (const el of document.querySelectorAll('.math, span.math, div.math')) {
    out.math += 1;
    if (el.querySelector('mjx-container') || el.tagName.toLowerCase() === 'mjx-container') { out.rendered += 1; }
    else { out.raw.push(el.textContent.slice(0, 60)); }
  }
  out.errors = document.querySelectorAll('mjx-merror').length;
  const text = document.body ? document.body.innerText : '';
  const leftover = text.match(/\\\\\\(|\\\\\\[|\\$\\$/g);
  out.leftover = leftover ? leftover.length : 0;
  return out;
}
"""

IMAGES_CHECK = """
() => Array.from(document.images).filter(i => !(i.complete && i.naturalWidth > 0)).map(i => i.getAttribute('src'))
"""

FIGURES_CHECK = """
() => Array.from(document.querySelectorAll('main img, article img')).filter(i => {
  if (i.closest('.navbar, .bd-sidebar, header, footer, .sidebar-primary-items__start')) { return false; }
  const f = i.closest('figure');
  return !(f && f.querySelector('figcaption') && f.querySelector('figcaption').textContent.trim().length > 0);
}).map(i => (i.getAttribute('alt') || i.getAttribute('src') || '').slice(0, 60))
"""

ASSERT_ONLY_CHECK = """
() => Array.from(document.querySelectorAll('div.cell div.cell_input')).filter(el => {
  if (el.closest('details')) { return false; }
  const lines = el.innerText.split('\\n').map(l => l.trim()).filter(l => l && !l.startsWith('#'));
  return lines.length > 0 && lines.every(l => l.startsWith('assert') || l.startsWith(')') || l.startsWith(']'));
}).map(el => el.innerText.trim().split('\\n')[0].slice(0, 60))
"""

OVERFLOW_CHECK = """
() => {
  const de = document.documentElement;
  const width = de.clientWidth;
  if (de.scrollWidth <= width + 1) { return []; }
  const out = [];
  for (const el of document.querySelectorAll('main *')) {
    const r = el.getBoundingClientRect();
    if (r.right > width + 1 && r.width > 0) {
      let p = el.parentElement, clipped = false;
      while (p && p !== document.body) {
        const st = getComputedStyle(p);
        if (['auto', 'scroll', 'hidden'].includes(st.overflowX) && p.getBoundingClientRect().right <= width + 1) {
          clipped = true; break;
        }
        p = p.parentElement;
      }
      if (!clipped) { out.push(el.tagName.toLowerCase() + (el.className ? '.' + String(el.className).split(' ')[0] : '')); }
    }
    if (out.length >= 3) { break; }
  }
  return out.length ? out : ['the page'];
}
"""

LINKS = """
() => Array.from(document.querySelectorAll('a[href]')).map(a => a.getAttribute('href'))
"""


def pages(root: Path):
    for p in sorted(root.rglob("*.html")):
        rel = p.relative_to(root)
        if rel.parts[0] in SKIP_DIRS:
            continue
        yield rel


class _QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, *args):
        pass


def serve(root: Path):
    handler = functools.partial(_QuietHandler, directory=str(root))
    httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    threading.Thread(target=httpd.serve_forever, daemon=True).start()
    return httpd, f"http://127.0.0.1:{httpd.server_address[1]}/"


_ID = re.compile(r'\bid="([^"]+)"')


@functools.lru_cache(maxsize=None)
def ids_of(path: Path) -> frozenset:
    return frozenset(_ID.findall(path.read_text(encoding="utf-8", errors="replace")))


def check_link(root: Path, page: Path, href: str):
    """Problem text for an internal link that leads nowhere, else None."""
    if not href or href.startswith(("mailto:", "javascript:")):
        return None
    parsed = urlparse(href)
    if parsed.scheme in ("http", "https"):
        return None  # external links are not followed (the book must not *load* anything external)
    target, frag = urldefrag(href)
    if target:
        dest = (root / page.parent / unquote(target)).resolve()
        if dest.is_dir():
            dest = dest / "index.html"
    else:
        dest = (root / page).resolve()
    if not dest.exists():
        return f"{page}: link to a missing file: {href}"
    if frag and dest.suffix == ".html" and unquote(frag) not in ids_of(dest):
        return f"{page}: link to a missing anchor: {href}"
    return None


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("html", nargs="?", default="_build/html", help="the built book (default _build/html)")
    ap.add_argument("--chromium", default="/usr/bin/chromium", help="Chromium executable (default /usr/bin/chromium)")
    ap.add_argument("--screenshots", default=None, help="folder for the screenshots (default: next to the html folder)")
    args = ap.parse_args(argv)
    root = Path(args.html).resolve()
    if not (root / "index.html").exists():
        print(f"error: {root} has no index.html: build the book first", file=sys.stderr)
        return 2
    if not Path(args.chromium).exists():
        print(f"error: no Chromium at {args.chromium} (apt-get install chromium)", file=sys.stderr)
        return 2
    shots = Path(args.screenshots) if args.screenshots else root.parent / "screenshots"
    shots.mkdir(parents=True, exist_ok=True)

    from playwright.sync_api import sync_playwright

    httpd, base = serve(root)
    problems = []
    n_pages = n_math = 0
    try:
        with sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=args.chromium, headless=True, args=CHROMIUM_ARGS)
            context = browser.new_context(viewport={"width": 1400, "height": 900}, service_workers="block")
            for rel in pages(root):
                n_pages += 1
                page = context.new_page()
                url = urljoin(base, rel.as_posix())
                local = []

                def on_request(req, rel=rel):
                    host = urlparse(req.url).hostname
                    if req.url.startswith(("data:", "blob:", "about:")):
                        return
                    if host not in ("127.0.0.1", "localhost"):
                        local.append(f"{rel}: request outside the book: {req.url}")

                def route(r):
                    host = urlparse(r.request.url).hostname
                    if r.request.url.startswith(("data:", "blob:", "about:")) or host in ("127.0.0.1", "localhost"):
                        r.continue_()
                    else:
                        r.abort()

                page.route("**/*", route)
                page.on("request", on_request)
                page.on("pageerror", lambda exc, rel=rel: local.append(f"{rel}: JavaScript error: {exc}"))
                page.on("console", lambda msg, rel=rel: local.append(f"{rel}: console error: {msg.text}")
                        if msg.type == "error" and msg.text not in KNOWN_THEME_CONSOLE else None)
                page.on("requestfailed", lambda req, rel=rel: local.append(f"{rel}: failed request: {req.url} ({req.failure})")
                        if urlparse(req.url).hostname in ("127.0.0.1", "localhost") else None)
                page.on("response", lambda resp, rel=rel: local.append(f"{rel}: HTTP {resp.status}: {resp.url}")
                        if resp.status >= 400 else None)
                page.goto(url, wait_until="networkidle")
                if page.url != url:  # a redirect page (index.html -> the root chapter)
                    page.wait_for_load_state("networkidle")
                    rel = Path(unquote(urlparse(page.url).path).lstrip("/"))
                m = page.evaluate(MATH_CHECK)
                n_math += m["math"]
                if m["raw"]:
                    local.append(f"{rel}: {len(m['raw'])} math element(s) not rendered, e.g. {m['raw'][0]!r}")
                if m["errors"]:
                    local.append(f"{rel}: {m['errors']} MathJax error(s)")
                if m["leftover"]:
                    local.append(f"{rel}: {m['leftover']} TeX delimiter(s) left as text")
                for src in page.evaluate(IMAGES_CHECK):
                    local.append(f"{rel}: broken image: {src}")
                for href in page.evaluate(LINKS):
                    p = check_link(root, rel, href)
                    if p:
                        local.append(p)
                chapter = rel.parts[0] == "book" or rel.name == "index.html"
                if chapter:
                    for src in page.evaluate(FIGURES_CHECK):
                        local.append(f"{rel}: a figure without a caption: {src}")
                    for first in page.evaluate(ASSERT_ONLY_CHECK):
                        local.append(f"{rel}: a visible code cell holds only checks: {first!r}")
                    stem = rel.with_suffix("").as_posix().replace("/", "_")
                    page.screenshot(path=str(shots / f"{stem}.png"), full_page=True)
                    page.set_viewport_size({"width": 390, "height": 844})
                    page.wait_for_timeout(300)
                    for what in page.evaluate(OVERFLOW_CHECK):
                        local.append(f"{rel}: at 390 px the page scrolls sideways ({what} is wider than the page)")
                    page.screenshot(path=str(shots / f"{stem}_390px.png"), full_page=True)
                page.close()
                problems.extend(dict.fromkeys(local))  # each problem once
            browser.close()
    finally:
        httpd.shutdown()
    for p in problems:
        print(p)
    print(f"{n_pages} pages, {n_math} math elements checked; {len(problems)} problem(s); screenshots in {shots}")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
