"""Document -> one self-contained HTML file.

Nothing is loaded from the network: the style sheet is inline, there are no
web fonts, and every image and script is a file under the output directory
referenced by a relative path. With a Document.viewer the 3D view's data is
inline (a JSON script element) and its scripts (classic scripts, which
browsers load from file://, unlike modules) follow the pages; each figure it
enhances carries `data-view`. The pictures stay: where scripts or WebGL are
missing the page is the picture manual it was. Printing the page gives one
sheet per manual page (CSS page breaks) with the pictures, not the views.
"""

from __future__ import annotations

import json
from html import escape
from pathlib import Path

from .document import (
    Animation,
    Contents,
    Document,
    Facts,
    Figure,
    Figures,
    Grid,
    Page,
    Para,
    Table,
    Viewer,
)

CSS = """
:root { --ink: #232323; --grey: #6e6e6e; --rule: #d7d7d7; }
* { box-sizing: border-box; }
body { font-family: "DejaVu Sans", Verdana, sans-serif; color: var(--ink); margin: 0;
       background: #f3f3f3; line-height: 1.45; }
main { max-width: 900px; margin: 0 auto; }
section.page { background: #fff; margin: 18px 0; padding: 28px 36px; border: 1px solid var(--rule);
               page-break-after: always; break-after: page; }
h1 { font-size: 1.7em; margin: 0 0 .2em; } h2 { font-size: 1.35em; margin: 0 0 .2em; }
.subtitle, .note, figcaption, .meta { color: var(--grey); font-size: .88em; }
p.lead { font-size: 1.15em; } p.warn { color: #b41e1e; font-weight: bold; }
p.done { color: #1e783c; font-weight: bold; }
.sw { display: inline-block; width: .95em; height: .95em; border: 1px solid rgba(0,0,0,.45);
      vertical-align: -.12em; margin-right: .4em; }
figure { margin: 10px 0; text-align: center; } figure img { max-width: 100%; height: auto; }
.figs { display: grid; gap: 12px; } .figs figure { margin: 0; }
.grid { display: grid; gap: 10px; }
.cell { border: 1px solid var(--rule); padding: 0 0 6px; }
.cell img { width: 100%; height: auto; display: block; }
.cell .title { font-weight: bold; padding: 4px 6px 0; } .cell .meta { padding: 0 6px; }
table { border-collapse: collapse; width: 100%; font-size: .9em; margin: 8px 0 14px; }
th, td { border: 1px solid var(--rule); padding: 3px 6px; text-align: left; vertical-align: top; }
th { background: #ececec; }
dl.facts { display: grid; grid-template-columns: 12em 1fr; gap: 2px 12px; margin: 8px 0 14px; }
dl.facts dt { color: var(--grey); font-weight: bold; } dl.facts dd { margin: 0; }
nav ol { padding-left: 1.4em; } nav a { color: inherit; }
figure.live > img { display: none; }
figure.live > canvas { display: block; width: 100%; background: #fff; cursor: grab;
                       touch-action: pan-y; outline: none; }
figure.live > canvas:focus-visible { box-shadow: 0 0 0 2px #4a78c2; }
figure.live.picture > img { display: inline; } figure.live.picture > canvas { display: none; }
.viewbar { display: flex; flex-wrap: wrap; gap: 6px 10px; align-items: center; justify-content: center;
           margin: 4px 0 2px; font-size: .85em; color: var(--grey); }
.viewbar button { font: inherit; color: var(--ink); background: #f4f4f4; border: 1px solid #c8c8c8;
                  border-radius: 3px; padding: 1px 8px; cursor: pointer; }
.viewbar label { display: inline-flex; align-items: center; gap: 4px; }
@media print { body { background: #fff; } section.page { border: 0; margin: 0; }
               figure.live > img { display: inline; } figure.live > canvas, .viewbar { display: none; } }
"""


def _rgb(c) -> str:
    return "#%02x%02x%02x" % tuple(int(v) for v in c)


def _img(src: str, alt: str) -> str:
    return f'<img src="{escape(src)}" alt="{escape(alt)}">'


def _fig(f: Figure, caption: str) -> str:
    view = f' data-view="{escape(f.view)}"' if f.view else ""
    return f"<figure{view}>{_img(f.src, f.alt)}{caption}</figure>"


def _block(b, page_numbers: dict) -> str:
    if isinstance(b, Para):
        sw = f'<span class="sw" style="background:{_rgb(b.swatch)}"></span>' if b.swatch else ""
        return f'<p class="{escape(b.style)}">{sw}{escape(b.text)}</p>'
    if isinstance(b, Facts):
        rows = "".join(f"<dt>{escape(k)}</dt><dd>{escape(v)}</dd>" for k, v in b.rows)
        return f'<dl class="facts">{rows}</dl>'
    if isinstance(b, Table):
        head = "".join(f"<th>{escape(h)}</th>" for h in b.header)
        body = "".join(
            "<tr>" + "".join(f"<td>{escape(c)}</td>" for c in row) + "</tr>" for row in b.rows
        )
        return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"
    if isinstance(b, Figure):
        return _fig(b, f"<figcaption>{escape(b.caption)}</figcaption>" if b.caption else "")
    if isinstance(b, Animation):
        cap = f"<figcaption>{escape(b.caption)}</figcaption>" if b.caption else ""
        return f'<figure class="animation">{_img(b.src, b.alt)}{cap}</figure>'
    if isinstance(b, Figures):
        cols = max(1, min(b.columns, len(b.items)))
        figs = "".join(_fig(f, f"<figcaption>{escape(f.caption)}</figcaption>") for f in b.items)
        return f'<div class="figs" style="grid-template-columns: repeat({cols}, 1fr)">{figs}</div>'
    if isinstance(b, Grid):
        cells = "".join(
            f'<div class="cell">{_img(c.src, c.alt)}<div class="title">'
            f'<span class="sw" style="background:{_rgb(c.swatch)}"></span>{escape(c.title)}</div>'
            + "".join(f'<div class="meta">{escape(line)}</div>' for line in c.lines)
            + "</div>"
            for c in b.cells
        )
        return f'<div class="grid" style="grid-template-columns: repeat({b.columns}, 1fr)">{cells}</div>'
    if isinstance(b, Contents):
        items = "".join(
            f'<li><a href="#{escape(a)}">{escape(t)}</a> <span class="note">(page {n})</span></li>'
            for t, a, n in b.entries
        )
        return f"<nav><h2>Contents</h2><ol>{items}</ol></nav>"
    raise TypeError(f"unknown block {type(b).__name__}")


def _page(page: Page, page_numbers: dict) -> str:
    tag = "h1" if page.kind == "cover" else "h2"
    sub = f'<p class="subtitle">{escape(page.subtitle)}</p>' if page.subtitle else ""
    body = "\n".join(_block(b, page_numbers) for b in page.blocks)
    return (
        f'<section class="page {escape(page.kind)}" id="{escape(page.anchor)}">'
        f"<{tag}>{escape(page.title)}</{tag}>{sub}\n{body}</section>"
    )


def _viewer(v: Viewer | None) -> str:
    """The 3D view's data and scripts, after the pages. In the JSON, `<`, `>`
    and `&` are written as \\u escapes, so no text in it (a form's name) can end
    the script element."""
    if v is None:
        return ""
    data = (
        json.dumps(v.data, separators=(",", ":"), allow_nan=False)
        .replace("<", "\\u003c")
        .replace(">", "\\u003e")
        .replace("&", "\\u0026")
    )
    scripts = "".join(f'<script src="{escape(s)}"></script>\n' for s in v.scripts)
    return f'<script type="application/json" id="dissect-scene">{data}</script>\n{scripts}'


def write_html(doc: Document, out_dir: Path, name: str = "manual.html") -> Path:
    """Write `out_dir/name`; image and script paths in the document are relative to out_dir."""
    numbers = {p.anchor: i + 1 for i, p in enumerate(doc.pages)}
    pages = "\n".join(_page(p, numbers) for p in doc.pages)
    text = (
        f'<!DOCTYPE html>\n<html lang="{escape(doc.lang)}">\n<head>\n<meta charset="utf-8">\n'
        f'<meta name="viewport" content="width=device-width, initial-scale=1">\n'
        f"<title>{escape(doc.title)}</title>\n<style>{CSS}</style>\n</head>\n<body>\n<main>\n"
        f"{pages}\n</main>\n{_viewer(doc.viewer)}</body>\n</html>\n"
    )
    path = Path(out_dir) / name
    path.write_text(text, encoding="utf-8")
    return path
