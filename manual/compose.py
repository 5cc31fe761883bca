"""The manual's words and page order: puzzle + plan + pictures -> Document.

Pages: cover; parts list (PARTS_PER_PAGE pieces a page); one page per step of
every section of the plan (building form 1, then for each further form taking
the previous one apart and building it); the check page. Sizes are in voxels
and millimetres; directions use the puzzle's axis names with +z up.
"""

from __future__ import annotations

import math
import re

from dissect.core import steadiness
from dissect.core.puzzle import Puzzle
from dissect.render.draw import piece_color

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
from .inputs import FabInfo, SimInfo, format_duration

PARTS_COLUMNS = 4
PARTS_PER_PAGE = 20
MINUS = "\u2212"


def page_count(n_pieces: int, n_steps: int) -> int:
    """Pages of a manual: cover + parts pages + one per step + check page."""
    return 1 + math.ceil(n_pieces / PARTS_PER_PAGE) + n_steps + 1


def dir_label(d: str) -> str:
    return d.replace("-", MINUS)


# How a step moves its piece, per travel direction: (insertion, removal).
_WORDS = {
    "-z": (
        "lower it into place from above (downward, {d})",
        "pull it out downward ({d}); hold the rest up",
    ),
    "+z": (
        "push it up into place from below (upward, {d}); hold the rest up",
        "lift it out upward ({d})",
    ),
}


def motion_words(kind: str, d: str) -> str:
    """The instruction for a piece travelling along `d` in an insert / remove step."""
    ins, rem = _WORDS.get(d, ("slide it in along {d}", "slide it out along {d}"))
    return (ins if kind == "insert" else rem).format(d=dir_label(d))


def slug(text: str) -> str:
    s = re.sub(r"[^A-Za-z0-9_-]+", "-", text).strip("-")
    return s[:40] or "form"


def _ids(xs) -> str:
    return ", ".join(str(x) for x in xs) if xs else "none"


def _g(v: float) -> str:
    """A load the static check held, in g: 1000 is its cap (held by the geometry)."""
    return "1000+" if v >= 1000 else (f"{v:.0f}" if v >= 100 else f"{v:.1f}")


def _mm(v: float) -> str:
    return f"{v:.1f}".rstrip("0").rstrip(".")


def _yes(v) -> str:
    return "not known" if v is None else ("yes" if v else "no")


def form_label(puzzle: Puzzle, k: int) -> str:
    return f"form {k + 1} \u201c{puzzle.forms[k].name}\u201d"


def section_title(puzzle: Puzzle, sec) -> str:
    if sec.kind == "build":
        return f"Building {form_label(puzzle, sec.form)}"
    return f"Reconfiguring: taking {form_label(puzzle, sec.form)} apart"


def _sequence_text(form) -> str:
    return ", then ".join(
        f"piece {s.piece} out along {dir_label(s.direction)}" for s in form.disassembly
    )


# ----------------------------------------------------------------- pages


def _steadiness_paras(puzzle, report: dict, sim: SimInfo | None) -> list:
    """What was measured about each form's steadiness (dissect.core.steadiness):
    never a claim that no check made."""
    gi = report.get("valid") and all(f["generalized_interlocking"] for f in report["forms"])
    lead = (
        "Every form is generalized interlocking (each group of pieces can slide out along at "
        "most one direction): no glue, no pins."
        if gi
        else "The checker does not find every form generalized interlocking (see Check)."
    )
    if sim is None:
        return [
            Para(
                f"{lead} Whether each form holds together was not checked: run `dissect sim` "
                "and make the manual with --sim to add its verdicts.",
                "lead",
            )
        ]
    summ = steadiness.summary(sim.report)
    paras = [Para(lead, "lead")]
    for fs in summ["forms"]:
        paras.append(Para(steadiness.sentence(fs), "done" if fs.get("steady") else "warn"))
    return paras


def _cover(
    puzzle,
    title: str,
    cover_images: list[str],
    cover_aspect: float,
    fab: FabInfo | None,
    report: dict | None = None,
    sim: SimInfo | None = None,
    count: dict | None = None,
) -> Page:
    vs = puzzle.voxel_size_mm
    figs = []
    for k, (form, src) in enumerate(zip(puzzle.forms, cover_images)):
        dims = form.dims
        figs.append(
            Figure(
                src,
                f"{form.name} assembled",
                cover_aspect,
                f"{form_label(puzzle, k).capitalize()}: {' × '.join(map(str, dims))} voxels, "
                f"{' × '.join(_mm(d * vs) for d in dims)} mm",
                view=cover_view(k),
            )
        )
    sizes = [p.size for p in puzzle.pieces]
    facts = [
        ("Pieces", str(len(puzzle.pieces))),
        ("Forms", ", ".join(f.name for f in puzzle.forms)),
        ("Voxel size", f"{_mm(vs)} mm (each cube of the pictures is {_mm(vs)} mm wide)"),
        ("Piece sizes", f"{min(sizes)} to {max(sizes)} voxels"),
        ("Voxels per form", ", ".join(str(int((f.labels > 0).sum())) for f in puzzle.forms)),
    ]
    if count:  # dissect.solver.count: whether the designed assembly is the only one
        facts.append(
            (
                "Ways to assemble",
                "; ".join(f"{c['form']}: {c['verdict']}" for c in count["forms"])
                + " (turning a whole form counts once)",
            )
        )
    blocks = [
        Para(
            f"One set of {len(puzzle.pieces)} pieces that assembles into "
            + (
                " and into ".join(f"\u201c{f.name}\u201d" for f in puzzle.forms)
                if len(puzzle.forms) > 1
                else f"\u201c{puzzle.forms[0].name}\u201d"
            )
            + ".",
            "lead",
        ),
        *_steadiness_paras(puzzle, report or {"valid": False, "forms": []}, sim),
        Figures(figs, columns=2),
        Facts(facts),
    ]
    if fab is None:
        blocks.append(
            Para(
                "Print settings, plates, print time and filament appear here when the manual "
                "is made with --fab FAB_DIR (the output of `dissect fab`).",
                "note",
            )
        )
    else:
        blocks += _fab_blocks(puzzle, fab)
    return Page("cover", title, "Assembly manual", blocks, outline="Cover", kind="cover")


def _fab_blocks(puzzle, fab: FabInfo) -> list:
    rows = [
        ("Printer", fab.printer_name or fab.printer or "not known"),
        ("Material", fab.material or "not known"),
        (
            "Clearance",
            "not known"
            if fab.clearance_mm is None
            else f"{_mm(fab.clearance_mm)} mm between mating faces",
        ),
        ("Engraved ids", _yes(fab.labels)),
        ("Plates", str(len(fab.plates))),
    ]
    if fab.sliced:
        rows.append(("Print time", format_duration(fab.print_time_s) or "not known"))
        rows.append(
            ("Filament", "not known" if fab.filament_g is None else f"{fab.filament_g:.1f} g")
        )
    else:
        rows.append(("Print time", "not sliced (no slicer ran); slice the plate files to get it"))
    if fab.mass_g is not None:
        rows.append(("Mass if printed solid", f"{fab.mass_g:.1f} g"))
    out = [Facts(rows)]
    if fab.plates:
        shown = fab.plates[:10]
        table = [
            [
                str(p.index if p.index is not None else i + 1),
                _ids(p.pieces),
                p.print_time or "not sliced",
                "—" if p.filament_g is None else f"{p.filament_g:.1f} g",
            ]
            for i, p in enumerate(shown)
        ]
        if len(fab.plates) > len(shown):
            table.append(
                ["…", f"{len(fab.plates) - len(shown)} more plates (see manifest.json)", "", ""]
            )
        out.append(Table(["Plate", "Pieces", "Print time", "Filament"], table, [1, 4, 2, 1.5]))
    if fab.voxel_size_mm is not None and abs(fab.voxel_size_mm - puzzle.voxel_size_mm) > 1e-6:
        out.append(
            Para(
                f"Note: the fab manifest was made with voxel size {_mm(fab.voxel_size_mm)} mm, "
                f"the puzzle says {_mm(puzzle.voxel_size_mm)} mm.",
                "warn",
            )
        )
    return out


def _parts_pages(puzzle, part_images: dict, part_aspect: float, fab: FabInfo | None) -> list[Page]:
    vs = puzzle.voxel_size_mm
    cells = []
    kinds = {fp.label_kind for fp in fab.pieces.values()} if fab is not None else set()
    for p in puzzle.pieces:
        ext = sorted((p.voxels.max(0) - p.voxels.min(0) + 1).tolist(), reverse=True)
        lines = [f"{p.size} voxels", f"{' × '.join(_mm(e * vs) for e in ext)} mm"]
        fp = fab.pieces.get(p.id) if fab is not None else None
        if fp is not None:
            if fp.size_mm is not None:
                lines[1] = (
                    f"{' × '.join(_mm(e) for e in sorted(fp.size_mm, reverse=True))} mm printed"
                )
            bits = ([f"plate {fp.plate}"] if fp.plate is not None else []) + (
                [f"{fp.mass_g:.1f} g solid"] if fp.mass_g is not None else []
            )
            if bits:
                lines.append(" · ".join(bits))
            if fp.label_kind and len(kinds) > 1:
                lines.append(
                    f"id on {'an outside' if fp.label_kind == 'exterior' else 'a ' + fp.label_kind} face"
                )
        cells.append(
            Cell(
                part_images[p.id],
                f"piece {p.id}",
                part_aspect,
                f"Piece {p.id}",
                piece_color(p.id),
                lines,
            )
        )
    intro = (
        "Every piece keeps its colour on every page. The number is the piece id, the same number "
        "engraved on the printed piece"
    )
    if kinds == {"hidden"}:
        intro += " (on a face that is hidden once the form is assembled)"
    intro += f". Pieces are drawn to one scale, as they sit in {form_label(puzzle, 0)}."
    pages = []
    n_pages = math.ceil(len(cells) / PARTS_PER_PAGE)
    for i in range(n_pages):
        chunk = cells[i * PARTS_PER_PAGE : (i + 1) * PARTS_PER_PAGE]
        title = "Parts list" + (f" ({i + 1} of {n_pages})" if n_pages > 1 else "")
        blocks = [Grid(chunk, min(PARTS_COLUMNS, len(cells)))]
        if i == 0:
            blocks.insert(0, Para(intro, "note"))
        pages.append(
            Page(
                f"parts-{i + 1}",
                title,
                f"{len(puzzle.pieces)} pieces",
                blocks,
                outline="Parts list" if i == 0 else None,
                kind="parts",
            )
        )
    return pages


def step_anchor(si: int, move) -> str:
    """The step page's anchor, also the name of its 3D view (dissect.manual.model3d)."""
    return f"s{si + 1}-{move.number}"


def cover_view(k: int) -> str:
    """The name of form k's exploded 3D view on the cover."""
    return f"form-{k + 1}"


def _step_page(puzzle, si: int, sec, move, shot: dict, sections) -> Page:
    pid = move.piece
    piece = puzzle.piece(pid)
    rgb = piece_color(pid)
    title = f"{section_title(puzzle, sec)} — step {move.number} of {move.of}"
    subtitle = (
        f"Seen from the {shot['view']}. Grey pieces are already in place; the coloured piece moves."
    )
    if move.kind == "place":
        text = (
            f"Take piece {pid} and put it down as shown: this is the first piece of "
            f"{form_label(puzzle, sec.form)}; the others go onto and into it."
        )
    elif move.kind == "insert":
        text = f"Take piece {pid} and {motion_words('insert', move.motion)}, the way the arrow points, until it sits flush."
    else:
        text = f"Take piece {pid} and {motion_words('remove', move.motion)}, the way the arrow points, then put it aside."
        subtitle = (
            f"Seen from the {shot['view']}. Grey pieces are still in the form; "
            "the coloured piece comes out."
        )
    facts = [("Piece", f"{pid} ({piece.size} voxels)")]
    if move.kind == "insert":
        facts.append(
            (
                "Moves",
                f"in along {dir_label(move.motion)} (it would come out along "
                f"{dir_label(move.removal)})",
            )
        )
        facts.append(("Already in place", _ids(move.present)))
    elif move.kind == "remove":
        facts.append(("Moves", f"out along {dir_label(move.motion)}"))
        facts.append(("Still in the form", _ids(move.present)))
    facts.append(("Axes", "+z is up; the x / y / z cross in the picture's corner shows the others"))
    blocks = [
        Figure(
            shot["src"],
            f"step {move.number}: piece {pid}",
            shot["aspect"],
            view=step_anchor(si, move),
        ),
        Para(text, "lead", swatch=rgb),
        Facts(facts),
    ]
    if shot.get("blocked"):
        blocks.append(
            Para(
                f"Check: piece {pid} is blocked along {dir_label(move.removal)} here, so this step "
                "cannot be done as drawn; the puzzle's disassembly list is wrong "
                "(see `dissect verify`).",
                "warn",
            )
        )
    if move.kind == "remove" and move.number == move.of and move.present:
        blocks.append(
            Para(
                f"Piece {move.present[0]} is left on its own: {form_label(puzzle, sec.form)} is "
                "now fully apart.",
                "done",
            )
        )
    if move.kind == "insert" and move.number == move.of:
        done = f"Done: this is {form_label(puzzle, sec.form)}, as on the cover."
        if sec is sections[-1] and len(puzzle.forms) > 1:
            done += (
                f" To go back, take it apart in this order: {_sequence_text(puzzle.forms[sec.form])}; "
                f"then follow \u201c{section_title(puzzle, sections[0])}\u201d."
            )
        blocks.append(Para(done, "done"))
    outline = section_title(puzzle, sec) if move.number == 1 else None
    return Page(step_anchor(si, move), title, subtitle, blocks, outline=outline, kind="step")


def _check_page(puzzle, report: dict, sim: SimInfo | None, warnings: list[str]) -> Page:
    blocks = []
    if report["valid"]:
        blocks.append(
            Para(
                "The checker (`dissect verify`) finds this puzzle valid: the pieces make up every "
                "form exactly, each piece is one solid part, every form is generalized "
                "interlocking and every disassembly list works.",
                "done",
            )
        )
    else:
        blocks.append(Para("The checker (`dissect verify`) finds this puzzle NOT valid:", "warn"))
        for r in report["reasons"][:6]:
            blocks.append(Para(r, "body"))
        if len(report["reasons"]) > 6:
            blocks.append(
                Para(
                    f"… and {len(report['reasons']) - 6} more (run `dissect verify --json`).",
                    "note",
                )
            )
    rows = []
    for fr in report["forms"]:
        ci = fr["conventional_interlocking"]
        rows.append(
            [
                fr["name"],
                _yes(fr["generalized_interlocking"]),
                str(len(fr["gi_violations"])),
                _yes(fr["sequence_valid"]),
                f"yes, key piece {ci['key']}" if ci["interlocking"] else "no",
                _yes(fr["recursive_interlocking"]["interlocking"]),
            ]
        )
    blocks.append(
        Table(
            [
                "Form",
                "Generalized interlocking",
                "Violating direction pairs",
                "Disassembly list works",
                "Single-key interlocking",
                "Recursive interlocking",
            ],
            rows,
            [2, 2, 1.6, 1.6, 2, 1.6],
        )
    )
    blocks.append(
        Para(
            "Generalized interlocking (Tang et al. 2019): every group of pieces can slide out along "
            "at most one direction, so an assembled form can be picked up and shaken without "
            "coming apart.",
            "note",
        )
    )
    if sim is None:
        blocks.append(
            Para(
                "Steadiness: not simulated. Run `dissect sim` and make the manual with "
                "--sim REPORT.json to add the shake and drop tests here.",
                "note",
            )
        )
    else:
        word = {True: "steady", False: "NOT steady", None: "not known"}[sim.steady]
        checks = sim.report.get("checks", ["dynamic"])
        names = {"dynamic": "the physics simulation", "static": "the static equilibrium check"}
        blocks.append(
            Para(
                f"Steadiness by {' and '.join(names.get(c, c) for c in checks)} "
                f"(`dissect sim`): {word}.",
                "done" if sim.steady else ("warn" if sim.steady is False else "body"),
            )
        )
        srows = []
        for f in sim.report.get("forms") or []:
            st = f.get("static") if isinstance(f, dict) else None
            if not st:
                continue
            hand = st.get("hand_g") or {}
            land = st.get("landing_g") or {}
            held = sum(bool(t.get("pass")) for t in st.get("tests") or [])
            srows.append(
                [
                    str(f.get("name")),
                    _yes(st.get("steady")),
                    f"{held}/{len(st.get('tests') or [])}",
                    " ".join(f"{d} {_g(g)}" for d, g in hand.items()),
                    " ".join(f"{d} {_g(g)}" for d, g in land.items()),
                ]
            )
        if srows:
            blocks.append(
                Table(
                    [
                        "Form",
                        "Statically steady",
                        "Loads held",
                        "Held in the hand (g, per direction)",
                        "Held landing on each side (g)",
                    ],
                    srows,
                    [1.6, 1.4, 1.2, 3.4, 3.4],
                )
            )
            blocks.append(
                Para(
                    "The static check asks whether contact forces on the pieces' shared faces "
                    "(compressive, with the snug fit's friction on clamped faces and Coulomb "
                    "friction on the floor) can balance each test's largest load; 1000+ g means "
                    "the geometry alone holds it (docs/sim.md).",
                    "note",
                )
            )
        rows = []
        for f in sim.forms:
            if not f.tests:
                rows.append([f.name, "(no tests)", _yes(f.steady), "", "", ""])
            for t in f.tests:
                rows.append(
                    [
                        f.name,
                        t.test,
                        _yes(t.passed),
                        ""
                        if t.max_displacement_voxels is None
                        else f"{t.max_displacement_voxels:.3g}",
                        "" if t.max_rotation_deg is None else f"{t.max_rotation_deg:.3g}",
                        "" if t.worst_piece is None else str(t.worst_piece),
                    ]
                )
        if rows:
            blocks.append(
                Table(
                    [
                        "Form",
                        "Test",
                        "Pass",
                        "Max displacement (voxels)",
                        "Max rotation (deg)",
                        "Worst piece",
                    ],
                    rows[:24],
                    [2, 2.4, 1, 1.8, 1.6, 1.2],
                )
            )
        if sim.parameters:
            blocks.append(
                Para(
                    "Simulation parameters: "
                    + ", ".join(f"{k} {v}" for k, v in list(sim.parameters.items())[:12]),
                    "note",
                )
            )
    for w in warnings[:6]:
        blocks.append(Para(f"Warning: {w}", "warn"))
    return Page(
        "check",
        "Check",
        "What the computer verified about this puzzle",
        blocks,
        outline="Check",
        kind="check",
    )


def compose(
    puzzle: Puzzle,
    title: str,
    sections,
    images: dict,
    report: dict,
    fab: FabInfo | None,
    sim: SimInfo | None,
    warnings: list[str],
    count: dict | None = None,
) -> Document:
    """`images`: {"cover": [src per form], "cover_aspect", "parts": {id: src}, "part_aspect",
    "steps": [[shot dict per move] per section]} with shot dicts holding src, aspect, view, blocked."""
    pages = [
        _cover(puzzle, title, images["cover"], images["cover_aspect"], fab, report, sim, count)
    ]
    pages += _parts_pages(puzzle, images["parts"], images["part_aspect"], fab)
    for si, sec in enumerate(sections):
        for move, shot in zip(sec.moves, images["steps"][si]):
            pages.append(_step_page(puzzle, si, sec, move, shot, sections))
    pages.append(_check_page(puzzle, report, sim, warnings))
    if images.get("gif"):
        pages[0].blocks.insert(
            2,
            Animation(
                images["gif"],
                "animation of the reconfiguration",
                "The reconfiguration, animated: the pieces slide out of one form "
                "and into the next (in the HTML manual only).",
            ),
        )
    # Contents on the cover (page numbers are known once every page exists).
    index = {p.anchor: i + 1 for i, p in enumerate(pages)}
    entries = [("Parts list", "parts-1", index["parts-1"])]
    for si, sec in enumerate(sections):
        a = step_anchor(si, sec.moves[0])
        entries.append((section_title(puzzle, sec), a, index[a]))
    entries.append(("Check", "check", index["check"]))
    pages[0].blocks.append(Contents(entries))
    return Document(title, pages)


def default_title(puzzle: Puzzle) -> str:
    meta = puzzle.meta if isinstance(puzzle.meta, dict) else {}
    for key in ("title", "name"):
        if isinstance(meta.get(key), str) and meta[key].strip():
            return meta[key].strip()
    names = [f.name for f in puzzle.forms]
    return " \u2194 ".join(names) if len(names) > 1 else names[0]


def blocked_steps(puzzle: Puzzle, sections) -> list[list[bool]]:
    """Per move, whether the checker's removal test fails (the step cannot be done)."""
    from dissect.core.blocking import removable
    from dissect.core.grid import DIR_INDEX

    out = []
    for sec in sections:
        labels = puzzle.forms[sec.form].labels
        out.append(
            [
                m.removal is not None
                and not removable(
                    labels, m.piece, DIR_INDEX[m.removal], list(m.present) + [m.piece]
                )
                for m in sec.moves
            ]
        )
    return out
