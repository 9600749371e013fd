"""The project's own documents (docs/*.md) as HTML pages: a class opens "A 10-minute class" as a page, not as
raw Markdown.

Rendered by markdown-it-py (CommonMark and its tables; raw HTML in a document is escaped, not passed through),
every heading given the id GitHub gives it (so ``/doc/conventions.html#hints-and-refusals`` lands on its
section), links between the served documents pointed at their pages.
"""
from __future__ import annotations

import html
import re

from markdown_it import MarkdownIt

_SLUG_DROP = re.compile(r"[^\w\- ]")


def slug(text: str) -> str:
    """A heading's anchor as GitHub makes it: lower case, punctuation dropped, spaces to hyphens."""
    return _SLUG_DROP.sub("", text.strip().lower()).replace(" ", "-")


def render_doc(markdown: str, title: str, served: tuple[str, ...]) -> str:
    """A self-contained page of ``markdown`` (the site's style sheet, its navigation)."""
    md = MarkdownIt("commonmark", {"html": False}).enable("table")
    tokens = md.parse(markdown)
    seen: dict[str, int] = {}
    for i, tok in enumerate(tokens):
        if tok.type == "heading_open":
            anchor = slug(tokens[i + 1].content)
            n = seen.get(anchor, 0)
            seen[anchor] = n + 1
            tok.attrSet("id", anchor if n == 0 else f"{anchor}-{n}")
        for child in tok.children or []:
            href = child.attrGet("href") if child.type == "link_open" else None
            if isinstance(href, str):
                target, _, frag = href.partition("#")
                name = target.rsplit("/", 1)[-1]
                if name in served and (target == name or target.startswith(("docs/", "./", "/doc/"))):
                    child.attrSet("href", f"/doc/{name[:-3]}.html" + (f"#{frag}" if frag else ""))
    body = md.renderer.render(tokens, md.options, {})
    return ("<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<title>cablelink: {html.escape(title)}</title>"
            "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">"
            "<link rel=\"stylesheet\" href=\"/style.css\"><link rel=\"icon\" href=\"data:,\"></head>\n<body>\n"
            "<nav><a href=\"/\">cablelink</a><a href=\"/doc/classroom.html\">a 10-minute class</a>"
            "<a href=\"/doc/conventions.html\">conventions</a><a href=\"/calibrate.html\">calibration</a></nav>\n"
            f"<main>\n{body}</main>\n</body></html>\n")
