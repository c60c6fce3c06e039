"""index.html: the claims first, then each table beside its figures; readable on a phone."""

from __future__ import annotations

import html
import re
from pathlib import Path

STYLE = """
body{font-family:system-ui,sans-serif;max-width:1400px;margin:1em auto;padding:0 1em;
line-height:1.4;color:#222}
h1{font-size:1.6em}h2{margin-top:1.6em;border-bottom:1px solid #ddd}
.scroll{overflow-x:auto;max-width:100%}
table{border-collapse:collapse;margin:.6em 0;font-size:.9em}
td,th{border:1px solid #ccc;padding:3px 7px;vertical-align:top}th{background:#f4f4f4}
.pair{display:flex;flex-wrap:wrap;gap:1.5em;align-items:flex-start}
.pair>.text{flex:1 1 520px;min-width:0}.pair>.figs{flex:1 1 420px;min-width:0}
figure{margin:0 0 1em}img{max-width:100%;height:auto}figcaption{font-size:.85em;color:#555}
@media (max-width:700px){body{padding:0 .5em}table{font-size:.8em}}
"""

_INLINE = [
    (re.compile(r"\*\*(.+?)\*\*"), r"<strong>\1</strong>"),
    (re.compile(r"(?<![\w*])\*(?!\s)(.+?)(?<!\s)\*(?![\w*])"), r"<em>\1</em>"),
    (re.compile(r"`([^`]+)`"), r"<code>\1</code>"),
    (re.compile(r"\[([^\]]+)\]\(([^)\s]+)\)"), r"<a href='\2'>\1</a>"),
]


def inline_markdown(text: str) -> str:
    """Escape ``text`` for HTML, then render **bold**, *emphasis*, `code` and [links](url)."""
    out = html.escape(text, quote=False)
    for pattern, repl in _INLINE:
        out = pattern.sub(repl, out)
    return out


def markdown_html(md: str) -> str:
    """The Markdown our tables are written in (headings, paragraphs, bullets, pipe tables) as
    HTML; a table sits in a horizontally scrolling box so a narrow screen never cuts it."""
    parts: list[str] = []
    in_table = in_list = False
    for line in md.splitlines():
        if in_table and not line.startswith("|"):
            parts.append("</table></div>")
            in_table = False
        if in_list and not line.startswith("- "):
            parts.append("</ul>")
            in_list = False
        if line.startswith("|"):
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            if set("".join(cells)) <= set("-: "):
                continue
            tag = "td" if in_table else "th"
            if not in_table:
                parts.append("<div class='scroll'><table>")
                in_table = True
            parts.append("<tr>" + "".join(f"<{tag}>{inline_markdown(c)}</{tag}>"
                                          for c in cells) + "</tr>")
        elif line.startswith("- "):
            if not in_list:
                parts.append("<ul>")
                in_list = True
            parts.append(f"<li>{inline_markdown(line[2:])}</li>")
        elif line.startswith("#"):
            level = min(len(line) - len(line.lstrip("#")) + 1, 4)
            parts.append(f"<h{level}>{inline_markdown(line.lstrip('#').strip())}</h{level}>")
        elif line.strip():
            parts.append(f"<p>{inline_markdown(line)}</p>")
    parts.append("</table></div>" if in_table else "")
    parts.append("</ul>" if in_list else "")
    return "\n".join(p for p in parts if p)


def page_html(title: str, intro: str, summary_md: str,
              blocks: list[tuple[str, str, list[Path]]]) -> str:
    """The whole page: ``summary_md`` (the claims) first, then each (heading, Markdown,
    figures) block with its figures beside its text (below it on a narrow screen)."""
    out = ["<!doctype html><html lang='en'><head><meta charset='utf-8'>",
           "<meta name='viewport' content='width=device-width, initial-scale=1'>",
           f"<title>{html.escape(title)}</title><style>{STYLE}</style></head><body>",
           f"<h1>{html.escape(title)}</h1>", f"<p>{inline_markdown(intro)}</p>",
           "<h2>The paper's claims and our verdicts</h2>", markdown_html(summary_md)]
    for heading, md, figs in blocks:
        out.append(f"<h2>{html.escape(heading)}</h2><section class='pair'>"
                   f"<div class='text'>{markdown_html(md)}</div><div class='figs'>")
        out += [f"<figure><img src='{f.as_posix()}' alt='{html.escape(f.stem)}' loading='lazy'>"
                f"<figcaption>{html.escape(f.stem)}</figcaption></figure>" for f in figs]
        out.append("</div></section>")
    out.append("</body></html>")
    return "\n".join(out) + "\n"
