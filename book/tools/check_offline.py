"""Fail if the built book would load anything from another host.

Usage: python book/tools/check_offline.py book/_build/html

Checks every .html file for resources the browser fetches by itself
(<script src>, <link href> with a loading rel, <img>/<source>/<iframe>/<video>/
<audio>/<embed>/<object>/<track> src/srcset/data, inline style url()/@import) and
every .css file for url(...) / @import. Plain <a href> links are not fetched and
are allowed. Absolute http(s):// and protocol-relative // URLs are reported.
"""

from __future__ import annotations

import re
import sys
from html.parser import HTMLParser
from pathlib import Path

EXTERNAL = re.compile(r"^\s*(?:[a-zA-Z][a-zA-Z0-9+.-]*:)?//", re.ASCII)
LOCAL_SCHEMES = ("data:", "blob:", "about:", "javascript:", "#")
# <link rel=...> values that make the browser fetch the href.
LOADING_RELS = {
    "stylesheet", "preload", "prefetch", "preconnect", "dns-prefetch",
    "modulepreload", "icon", "shortcut", "apple-touch-icon", "manifest", "prerender",
}
CSS_URL = re.compile(r"""url\(\s*(['"]?)([^'")]+)\1\s*\)|@import\s+(['"])([^'"]+)\3""")


def is_external(url: str) -> bool:
    url = url.strip()
    if not url or url.startswith(LOCAL_SCHEMES):
        return False
    return bool(EXTERNAL.match(url))


def css_urls(text: str) -> list[str]:
    return [m.group(2) or m.group(4) for m in CSS_URL.finditer(text)]


class Scanner(HTMLParser):
    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.found: list[tuple[int, str, str]] = []
        self._in_style = False

    def _add(self, what: str, url: str) -> None:
        if is_external(url):
            self.found.append((self.getpos()[0], what, url))

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        a = {k: (v or "") for k, v in attrs}
        if tag == "script" and "src" in a:
            self._add("<script src>", a["src"])
        elif tag == "link" and "href" in a:
            rels = set(a.get("rel", "").lower().split())
            if rels & LOADING_RELS:
                self._add(f"<link rel={a.get('rel')}>", a["href"])
        elif tag in {"img", "source", "iframe", "video", "audio", "embed", "track", "input"}:
            for key in ("src", "poster"):
                if key in a:
                    self._add(f"<{tag} {key}>", a[key])
            if "srcset" in a:
                for part in a["srcset"].split(","):
                    self._add(f"<{tag} srcset>", part.strip().split(" ")[0])
        elif tag == "object" and "data" in a:
            self._add("<object data>", a["data"])
        if "style" in a:
            for url in css_urls(a["style"]):
                self._add(f"<{tag} style>", url)
        if tag == "style":
            self._in_style = True

    def handle_endtag(self, tag: str) -> None:
        if tag == "style":
            self._in_style = False

    def handle_data(self, data: str) -> None:
        if self._in_style:
            for url in css_urls(data):
                self._add("<style>", url)


def main(argv: list[str]) -> int:
    root = Path(argv[1] if len(argv) > 1 else "book/_build/html")
    if not root.is_dir():
        print(f"check_offline: {root} is not a directory", file=sys.stderr)
        return 2
    problems: list[str] = []
    n_html = n_css = 0
    for path in sorted(root.rglob("*.html")):
        n_html += 1
        scanner = Scanner()
        scanner.feed(path.read_text(encoding="utf-8", errors="replace"))
        for line, what, url in scanner.found:
            problems.append(f"{path.relative_to(root)}:{line}: {what} {url}")
    for path in sorted(root.rglob("*.css")):
        n_css += 1
        text = path.read_text(encoding="utf-8", errors="replace")
        text = re.sub(r"/\*.*?\*/", "", text, flags=re.S)  # drop comments
        for url in css_urls(text):
            if is_external(url):
                problems.append(f"{path.relative_to(root)}: url/@import {url}")
    if problems:
        print("check_offline: the built book loads resources from other hosts:", file=sys.stderr)
        for p in problems:
            print("  " + p, file=sys.stderr)
        return 1
    print(f"check_offline: OK, no external resources in {n_html} HTML and {n_css} CSS files")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
