"""Document -> PDF with fpdf2 (A4 portrait, millimetres).

Text is set in DejaVu Sans from matplotlib (dissect.render.draw.font_path), so any
Unicode the manual uses (the minus sign, arrows, non-ASCII form names) prints
without system fonts. Each Page of the document is exactly one PDF page; the
layout keeps every block inside the page (figures shrink to the room left).
The creation date is fixed so the same inputs give the same bytes. Words
longer than MAX_WORD and texts longer than MAX_TEXT characters (a form named
by 5000 characters) are shortened with an ellipsis in the PDF only, so that
every table row and title fits its page; the HTML keeps them whole. DejaVu
covers Latin, Greek and Cyrillic; `missing_glyphs` lists what it cannot set
(CJK, emoji), which the manual reports as a warning.
"""

from __future__ import annotations

import dataclasses
import logging
import unicodedata
from datetime import datetime, timezone
from pathlib import Path

from fpdf import FPDF, XPos, YPos
from fpdf.fonts import FontFace

from dissect.render.draw import font_path

from .document import (
    Animation,
    Cell,
    Contents,
    Document,
    Facts,
    Figure,
    Figures,
    Grid,
    Page,
    Para,
    Table,
)

FIXED_DATE = datetime(2026, 1, 1, tzinfo=timezone.utc)
MAX_WORD = 48
MAX_TEXT = 400
FONT = "DejaVu"
INK = (35, 35, 35)
GREY = (110, 110, 110)
STYLES = {  # style -> (size pt, bold, colour)
    "body": (10.5, False, INK),
    "lead": (12.5, False, INK),
    "note": (9, False, GREY),
    "warn": (10.5, True, (180, 30, 30)),
    "done": (11, True, (30, 120, 60)),
}


class _ManualPDF(FPDF):
    def __init__(self, title: str):
        super().__init__(orientation="P", unit="mm", format="A4")
        self.manual_title = title
        self.set_margins(15, 14, 15)
        self.set_auto_page_break(True, margin=16)
        self.set_creation_date(FIXED_DATE)
        self.set_title(title)
        self.set_creator("dissect manual")
        self.set_producer("dissect (fpdf2)")
        regular = Path(font_path())
        bold = regular.with_name("DejaVuSans-Bold.ttf")
        self.add_font(FONT, "", str(regular))
        self.add_font(FONT, "B", str(bold if bold.exists() else regular))

    def footer(self):
        self.set_y(-12)
        self.set_font(FONT, "", 8)
        self.set_text_color(*GREY)
        self.cell(0, 5, f"{self.manual_title}  ·  page {self.page_no()} of {{nb}}", align="C")


def _style(pdf: FPDF, style: str) -> float:
    size, bold, rgb = STYLES.get(style, STYLES["body"])
    pdf.set_font(FONT, "B" if bold else "", size)
    pdf.set_text_color(*rgb)
    return size * 0.3528 * 1.45  # line height in mm


def _swatch(pdf: FPDF, x: float, y: float, rgb, size: float = 4.0) -> None:
    pdf.set_fill_color(*rgb)
    pdf.set_draw_color(*(int(c * 0.55) for c in rgb))
    pdf.set_line_width(0.2)
    pdf.rect(x, y, size, size, style="DF")


def _para(pdf: FPDF, b: Para) -> None:
    lh = _style(pdf, b.style)
    x0 = pdf.l_margin
    if b.swatch is not None:
        _swatch(pdf, x0, pdf.get_y() + (lh - 4.0) / 2, b.swatch)
        pdf.set_x(x0 + 6)
        pdf.multi_cell(pdf.epw - 6, lh, b.text, align="L", new_x=XPos.LMARGIN, new_y=YPos.NEXT)
    else:
        pdf.multi_cell(0, lh, b.text, align="L", new_x=XPos.LMARGIN, new_y=YPos.NEXT)
    pdf.ln(1.6)


def _facts(pdf: FPDF, b: Facts) -> None:
    key_w = 44
    for label, value in b.rows:
        y = pdf.get_y()
        pdf.set_font(FONT, "B", 9.5)
        pdf.set_text_color(*GREY)
        pdf.multi_cell(key_w, 5.0, label, align="L", new_x=XPos.RIGHT, new_y=YPos.TOP)
        pdf.set_font(FONT, "", 9.5)
        pdf.set_text_color(*INK)
        pdf.set_xy(pdf.l_margin + key_w, y)
        pdf.multi_cell(pdf.epw - key_w, 5.0, value, align="L", new_x=XPos.LMARGIN, new_y=YPos.NEXT)
    pdf.ln(2)


def _table(pdf: FPDF, b: Table) -> None:
    pdf.set_font(FONT, "", 8.5)
    pdf.set_text_color(*INK)
    pdf.set_draw_color(190, 190, 190)
    pdf.set_line_width(0.2)
    pdf.set_fill_color(255, 255, 255)  # the table fills rows with the current fill colour
    widths = tuple(b.widths) if b.widths else None
    heading = FontFace(emphasis="BOLD", fill_color=(236, 236, 236))
    with pdf.table(
        col_widths=widths,
        text_align="LEFT",
        line_height=4.6,
        headings_style=heading,
        padding=0.9,
        width=pdf.epw,
        cell_fill_mode="NONE",
    ) as t:
        r = t.row()
        for h in b.header:
            r.cell(h)
        for row in b.rows:
            r = t.row()
            for c in row:
                r.cell(c)
    pdf.ln(3)


def _room(pdf: FPDF) -> float:
    return pdf.page_break_trigger - pdf.get_y()


def _figure(pdf: FPDF, out_dir: Path, f: Figure, reserve: float) -> None:
    w = pdf.epw
    h = w * f.aspect
    room = _room(pdf) - reserve - (6 if f.caption else 0)
    if h > room:
        h = max(room, 30.0)
        w = h / f.aspect
    x = pdf.l_margin + (pdf.epw - w) / 2
    pdf.image(str(out_dir / f.src), x=x, y=pdf.get_y(), w=w, h=h, alt_text=f.alt)
    pdf.set_y(pdf.get_y() + h + 1)
    if f.caption:
        _style(pdf, "note")
        pdf.multi_cell(0, 4.2, f.caption, align="C", new_x=XPos.LMARGIN, new_y=YPos.NEXT)
    pdf.ln(2)


def _figures(pdf: FPDF, out_dir: Path, b: Figures) -> None:
    cols = max(1, min(b.columns, len(b.items)))
    gap = 4.0
    w = (pdf.epw - gap * (cols - 1)) / cols
    for start in range(0, len(b.items), cols):
        row = b.items[start : start + cols]
        y = pdf.get_y()
        h = max(w * f.aspect for f in row)
        for j, f in enumerate(row):
            x = pdf.l_margin + j * (w + gap)
            pdf.image(str(out_dir / f.src), x=x, y=y, w=w, h=w * f.aspect, alt_text=f.alt)
        y_text = y + h + 1
        bottom = y_text
        for j, f in enumerate(row):
            pdf.set_xy(pdf.l_margin + j * (w + gap), y_text)
            _style(pdf, "note")
            pdf.multi_cell(w, 4.2, f.caption, align="C", new_x=XPos.LEFT, new_y=YPos.NEXT)
            bottom = max(bottom, pdf.get_y())
        pdf.set_xy(pdf.l_margin, bottom + 2)


def _grid(pdf: FPDF, out_dir: Path, b: Grid) -> None:
    cols = b.columns
    gap = 3.0
    w = (pdf.epw - gap * (cols - 1)) / cols
    for start in range(0, len(b.cells), cols):
        row: list[Cell] = b.cells[start : start + cols]
        y = pdf.get_y()
        h = max(w * c.aspect for c in row)
        bottom = y
        for j, c in enumerate(row):
            x = pdf.l_margin + j * (w + gap)
            pdf.set_draw_color(215, 215, 215)
            pdf.set_line_width(0.2)
            pdf.rect(x, y, w, h)
            pdf.image(str(out_dir / c.src), x=x, y=y, w=w, h=w * c.aspect, alt_text=c.alt)
            _swatch(pdf, x + 0.5, y + h + 1.5, c.swatch, 3.6)
            pdf.set_xy(x + 5, y + h + 1)
            pdf.set_font(FONT, "B", 9.5)
            pdf.set_text_color(*INK)
            pdf.cell(w - 5, 5, c.title, new_x=XPos.LEFT, new_y=YPos.NEXT)
            pdf.set_x(x)
            pdf.set_font(FONT, "", 7.8)
            pdf.set_text_color(*GREY)
            for line in c.lines:
                pdf.set_x(x)
                pdf.cell(w, 3.6, line, new_x=XPos.LEFT, new_y=YPos.NEXT)
            bottom = max(bottom, pdf.get_y())
        pdf.set_xy(pdf.l_margin, bottom + 3)


def _contents(pdf: FPDF, b: Contents, links: dict) -> None:
    pdf.set_font(FONT, "B", 10.5)
    pdf.set_text_color(*INK)
    pdf.cell(0, 6, "Contents", new_x=XPos.LMARGIN, new_y=YPos.NEXT)
    pdf.set_font(FONT, "", 9.5)
    for title, anchor, page in b.entries:
        link = links.get(anchor)
        pdf.cell(pdf.epw - 20, 5, title, link=link)
        pdf.cell(20, 5, str(page), align="R", link=link, new_x=XPos.LMARGIN, new_y=YPos.NEXT)
    pdf.ln(2)


def _page(pdf: FPDF, out_dir: Path, page: Page, links: dict) -> None:
    pdf.add_page()
    if page.outline:
        pdf.start_section(page.outline)
    pdf.set_font(FONT, "B", 17 if page.kind == "cover" else 15)
    pdf.set_text_color(*INK)
    pdf.multi_cell(0, 8, page.title, align="L", new_x=XPos.LMARGIN, new_y=YPos.NEXT)
    if page.subtitle:
        _style(pdf, "note")
        pdf.multi_cell(0, 4.8, page.subtitle, align="L", new_x=XPos.LMARGIN, new_y=YPos.NEXT)
    pdf.ln(3)
    for i, b in enumerate(page.blocks):
        if isinstance(b, Para):
            _para(pdf, b)
        elif isinstance(b, Facts):
            _facts(pdf, b)
        elif isinstance(b, Table):
            _table(pdf, b)
        elif isinstance(b, Figure):
            later = page.blocks[i + 1 :]
            reserve = 12.0 * sum(1 for x in later if isinstance(x, Para)) + 5.5 * sum(
                len(x.rows) for x in later if isinstance(x, Facts)
            )
            _figure(pdf, out_dir, b, reserve)
        elif isinstance(b, Figures):
            _figures(pdf, out_dir, b)
        elif isinstance(b, Grid):
            _grid(pdf, out_dir, b)
        elif isinstance(b, Contents):
            _contents(pdf, b, links)
        elif isinstance(b, Animation):
            continue  # HTML only
        else:
            raise TypeError(f"unknown block {type(b).__name__}")


def _short(text: str) -> str:
    words = [w if len(w) <= MAX_WORD else w[: MAX_WORD - 1] + "…" for w in text.split(" ")]
    text = " ".join(words)
    return text if len(text) <= MAX_TEXT else text[: MAX_TEXT - 1] + "…"


def _map_text(obj, fn):
    """A copy of a document (dataclasses, lists, tuples, dicts) with fn applied to every string."""
    if isinstance(obj, str):
        return fn(obj)
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return dataclasses.replace(
            obj,
            **{
                f.name: _map_text(getattr(obj, f.name), fn)
                for f in dataclasses.fields(obj)
                if f.init
            },
        )
    if isinstance(obj, (list, tuple)):
        return type(obj)(_map_text(v, fn) for v in obj)
    if isinstance(obj, dict):
        return {k: _map_text(v, fn) for k, v in obj.items()}
    return obj


def missing_glyphs(doc: Document) -> list[str]:
    """Characters of the document's text that the PDF font has no glyph for."""
    from fontTools.ttLib import TTFont

    chars: set[str] = set()
    _map_text(doc, lambda t: chars.update(t) or t)
    cmap = TTFont(font_path(), lazy=True).getBestCmap()
    return sorted(
        c
        for c in chars
        if ord(c) not in cmap and not c.isspace() and not unicodedata.category(c).startswith("C")
    )


def write_pdf(doc: Document, out_dir: Path, name: str = "manual.pdf") -> int:
    """Write `out_dir/name` (images are read from out_dir); returns the page count."""
    out_dir = Path(out_dir)
    doc = _map_text(doc, _short)
    pdf = _ManualPDF(doc.title)
    # One PDF page per document page, so every link target is known up front.
    links = {p.anchor: pdf.add_link(page=i + 1) for i, p in enumerate(doc.pages)}
    log = logging.getLogger("fpdf")
    level = log.level
    log.setLevel(logging.ERROR)  # missing glyphs: reported once by the caller (missing_glyphs)
    try:
        for page in doc.pages:
            _page(pdf, out_dir, page, links)
        pdf.output(str(out_dir / name))
    finally:
        log.setLevel(level)
    return pdf.pages_count
