"""The manual as plain data: pages of blocks that both the PDF and the HTML
writer render, so the two outputs always say the same thing.

Image paths are relative to the output directory (forward slashes).
Colours are (r, g, b) 0..255. Aspect ratios are height / width.
"""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass
class Para:
    text: str
    style: str = "body"  # body | lead | note | warn | done
    swatch: tuple | None = None  # a colour square before the text


@dataclass
class Facts:
    rows: list[tuple[str, str]]  # label, value


@dataclass
class Table:
    header: list[str]
    rows: list[list[str]]
    widths: list[float] | None = None  # relative column widths


@dataclass
class Figure:
    src: str
    alt: str
    aspect: float
    caption: str = ""
    view: str | None = None  # the HTML's 3D view that enhances this picture (Document.viewer)


@dataclass
class Animation:
    """An animated picture (the reconfiguration GIF): shown by the HTML; paper
    cannot animate, so the PDF leaves it out."""

    src: str
    alt: str
    caption: str = ""


@dataclass
class Figures:
    """Figures side by side (the cover's forms), wrapped `columns` per row."""

    items: list[Figure]
    columns: int = 2


@dataclass
class Cell:
    src: str
    alt: str
    aspect: float
    title: str
    swatch: tuple
    lines: list[str] = field(default_factory=list)


@dataclass
class Grid:
    cells: list[Cell]
    columns: int


@dataclass
class Contents:
    entries: list[tuple[str, str, int]]  # title, page anchor, page number (1-based)


@dataclass
class Page:
    anchor: str
    title: str
    subtitle: str = ""
    blocks: list = field(default_factory=list)
    outline: str | None = None  # bookmark / table-of-contents entry starting here
    kind: str = "text"  # cover | parts | step | check


@dataclass
class Viewer:
    """The HTML's interactive 3D view: `scripts` (paths relative to the output
    directory, loaded in order) read `data` (dissect.manual.model3d.scene_data)
    and turn each Figure whose `view` names one of its views into a live
    view; the picture stays in the page for print and where WebGL is missing.
    The PDF leaves it out."""

    data: dict
    scripts: list[str]


@dataclass
class Document:
    title: str
    pages: list[Page]
    lang: str = "en"
    viewer: Viewer | None = None
