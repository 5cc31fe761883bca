"""The assembly manual (`dissect manual`, fab.manual.write_manual) on
procedural puzzles: page count, step pictures, arrows against the camera,
a self-contained HTML, optional fab / sim inputs, bad input and determinism."""

import json
import re
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from dissect.core import puzzle as pz
from dissect.core import samples
from dissect.core.errors import InputError
from dissect.core.grid import DIR_INDEX, DIR_VECTORS
from dissect.manual import write_manual
from dissect.manual.compose import PARTS_PER_PAGE, page_count
from dissect.manual.procedural import peeled, stack_and_row
from dissect.manual.sequence import plan
from dissect.render.draw import Camera

WIDTH = 480  # small pictures keep the tests fast; the layout is resolution independent


def pdf_pages(path) -> int:
    """Page objects in the PDF (fpdf2 writes them uncompressed)."""
    return len(re.findall(rb"/Type\s*/Page(?![a-zA-Z])", Path(path).read_bytes()))


@pytest.fixture(scope="module")
def cups_manual(tmp_path_factory):
    out = tmp_path_factory.mktemp("cups") / "manual"
    calls = []
    res = write_manual(
        samples.nested_cups(),
        out,
        progress=lambda d, t, n: calls.append((d, t, n)),
        image_width=WIDTH,
    )
    return out, res, calls


def test_plan_follows_the_disassembly_lists():
    p = samples.nested_cups()  # form a: 3 out along -x, then 1 out along +z; piece 2 stays
    secs = plan(p)
    assert [s.kind for s in secs] == ["build", "takeapart", "build"]
    b = secs[0].moves
    assert [(m.kind, m.piece, m.motion) for m in b] == [
        ("place", 2, None),
        ("insert", 1, "-z"),
        ("insert", 3, "+x"),
    ]
    assert b[2].present == (2, 1)
    assert [(m.kind, m.piece, m.motion) for m in secs[1].moves] == [
        ("remove", 3, "-x"),
        ("remove", 1, "+z"),
    ]
    # form b is built in the reverse of its own list
    dis_b = p.forms[1].disassembly
    assert [m.piece for m in secs[2].moves[1:]] == [s.piece for s in reversed(dis_b)]


def test_page_count_and_files(cups_manual):
    out, res, calls = cups_manual
    steps = 3 + 2 + 3
    assert res["pages"] == page_count(3, steps) == 1 + 1 + steps + 1
    assert pdf_pages(out / "manual.pdf") == res["pages"]
    assert len(res["steps"]) == steps
    index = json.loads((out / "manual.json").read_text())
    assert index["pages"] == res["pages"] and index["valid"] is True
    assert [s["kind"] for s in index["sections"]] == ["build", "takeapart", "build"]
    # pages of the steps follow cover + parts list, one each
    assert [s["page"] for s in res["steps"]] == list(range(3, 3 + steps))
    # progress: monotone, ends at its total
    assert [c[0] for c in calls] == list(range(1, len(calls) + 1)) and calls[-1][0] == calls[-1][1]


def test_step_images_not_blank_and_each_differs(cups_manual):
    _, res, _ = cups_manual
    prev = None
    for s in res["steps"]:
        a = np.asarray(Image.open(s["image"]).convert("RGB")).astype(int)
        ink = (np.abs(a - 255).sum(-1) > 30).mean()
        assert ink > 0.03, f"{s['image']} is nearly blank ({ink:.3f})"
        if prev is not None and prev.shape == a.shape:
            changed = (np.abs(a - prev).sum(-1) > 30).mean()
            assert changed > 0.01, f"{s['image']} hardly differs from the step before"
        prev = a


def _arrow_direction(img: np.ndarray) -> np.ndarray:
    """Unit direction (pixels, y down) of the black arrow found in the image:
    its long axis, oriented toward the wider end (the head)."""
    mask = img.max(-1) <= 16
    ys, xs = np.nonzero(mask)
    assert len(xs) > 40, "no arrow in the picture"
    pts = np.stack([xs, ys], 1).astype(float)
    c = pts - pts.mean(0)
    u = np.linalg.svd(c, full_matrices=False)[2][0]
    t = c @ u
    n = c @ np.array([-u[1], u[0]])
    lo, hi = np.quantile(t, [0.2, 0.8])
    width_lo, width_hi = np.ptp(n[t <= lo]), np.ptp(n[t >= hi])
    return u if width_hi > width_lo else -u


@pytest.mark.parametrize("which", ["cups", "peeled"])
def test_arrow_points_along_the_motion(cups_manual, tmp_path, which):
    if which == "cups":
        res = cups_manual[1]
    else:
        res = write_manual(
            peeled(8, size=(5, 5, 5), forms=1, seed=3), tmp_path / "m", image_width=WIDTH
        )
    checked = 0
    for s in res["steps"]:
        if s["motion"] is None:
            assert s["arrow_px"] is None
            continue
        cam = Camera(s["camera"]["azimuth"], s["camera"]["elevation"])
        right, up, _ = cam.basis()
        v = DIR_VECTORS[DIR_INDEX[s["motion"]]].astype(float)
        want = np.array([v @ right, -(v @ up)])
        want /= np.linalg.norm(want)
        got = _arrow_direction(np.asarray(Image.open(s["image"]).convert("RGB")))
        angle = np.degrees(np.arccos(np.clip(got @ want, -1, 1)))
        assert angle < 12, f"step {s['number']} ({s['motion']}): arrow off by {angle:.0f} deg"
        # the recorded arrow agrees with the picture too
        (x0, y0), (x1, y1) = s["arrow_px"]
        rec = np.array([x1 - x0, y1 - y0]) / np.hypot(x1 - x0, y1 - y0)
        assert rec @ want > 0.99
        # the moving piece is not hidden by the rest from the chosen viewpoint (an inserted
        # piece is drawn clear of the rest; a removed one in place, partly inside)
        assert s["view_scores"]["piece_visible"] > (0.5 if s["kind"] == "insert" else 0.15)
        checked += 1
    assert checked >= 2


class _Refs(HTMLParser):
    def __init__(self):
        super().__init__()
        self.refs, self.ids = [], set()

    def handle_starttag(self, tag, attrs):
        for k, v in attrs:
            if k in ("src", "href", "data", "poster", "srcset", "action") and v is not None:
                self.refs.append(v)
            if k == "id":
                self.ids.add(v)
            if k == "style" and v and "url(" in v:
                self.refs += re.findall(r"url\(['\"]?([^'\")]+)", v)


def test_html_references_only_files_inside_dir(cups_manual):
    out, res, _ = cups_manual
    text = (out / "manual.html").read_text(encoding="utf-8")
    parser = _Refs()
    parser.feed(text)
    parser.refs += re.findall(r"url\(['\"]?([^'\")]+)", text)  # inline CSS
    assert parser.refs, "no references at all?"
    root = out.resolve()
    images = 0
    for ref in parser.refs:
        if ref.startswith("#"):
            assert ref[1:] in parser.ids, f"dangling anchor {ref}"
            continue
        assert not re.match(r"^[a-zA-Z][a-zA-Z0-9+.-]*:", ref) and not ref.startswith("//"), ref
        target = (out / ref).resolve()
        assert target.is_relative_to(root) and target.is_file(), ref
        images += 1
    # covers, parts, steps and the 3D view's three scripts (three.js, OrbitControls, viewer.js)
    assert images == 2 + 3 + len(res["steps"]) + 3
    assert "http://" not in text and "https://" not in text
    scripts = re.findall(r"<script([^>]*)>", text)
    assert scripts[0] == ' type="application/json" id="dissect-scene"'
    assert scripts[1:] == [
        f' src="viewer/{n}"' for n in ("three.min.js", "OrbitControls.js", "viewer.js")
    ]


def test_same_input_same_bytes(cups_manual, tmp_path):
    out, _, _ = cups_manual
    again = tmp_path / "again"
    write_manual(samples.nested_cups(), again, image_width=WIDTH)
    for name in ("manual.pdf", "manual.html", "manual.json", "images/step-01-03.png"):
        assert (again / name).read_bytes() == (out / name).read_bytes(), name


def test_two_different_forms_and_parts_pages(tmp_path):
    p = stack_and_row(3)
    res = write_manual(p, tmp_path / "m", image_width=WIDTH)
    got = [(s["kind"], s["piece"], s["motion"]) for s in res["steps"]]
    assert got == [
        ("place", 1, None),
        ("insert", 2, "-z"),
        ("insert", 3, "-z"),
        ("remove", 3, "+z"),
        ("remove", 2, "+z"),
        ("place", 1, None),
        ("insert", 2, "-y"),
        ("insert", 3, "-y"),
    ]
    assert res["pages"] == pdf_pages(res["pdf"]) == page_count(3, 8)
    # many pieces: the parts list runs over several pages
    assert page_count(PARTS_PER_PAGE + 1, 0) == 1 + 2 + 1
    # a smaller manual written over it replaces the folder whole: no stale pictures, no other files
    (tmp_path / "m" / "notes.txt").write_text("mine")
    small = write_manual(stack_and_row(2), tmp_path / "m", image_width=WIDTH)
    assert len(small["steps"]) == 2 + 1 + 2
    on_disk = sorted(p.name for p in (tmp_path / "m" / "images").iterdir())
    assert on_disk == sorted(Path(p).name for p in small["images"])
    assert not (tmp_path / "m" / "notes.txt").exists()


def _manifest(sliced: bool) -> dict:
    t = 5130 if sliced else None
    return {
        "printer": "prusa-mk4",
        "printer_name": "Original Prusa MK4",
        "voxel_size_mm": 10.0,
        "clearance_mm": 0.2,
        "labels": True,
        "material": "PLA",
        "pieces": [
            {
                "id": 1,
                "mass_g": 2.5,
                "plate": 1,
                "label": {"text": "1", "kind": "hidden"},
                "size_mm": [29.8, 19.8, 29.8],
            },
            {"id": 2, "mass_g": "heavy", "plate": 1},  # a mistyped field is skipped
            {"id": 3, "plate": 2},
            {"no_id": True},
        ],
        "plates": [
            {
                "index": 1,
                "pieces": [1, 2],
                "gcode": None,
                "print_time_s": t,
                "print_time": "1h 25m 30s" if sliced else None,
                "filament_g": 31.2 if sliced else None,
            },
            {"index": 2, "pieces": [3]},
        ],
        "totals": {
            "pieces": 3,
            "plates": 2,
            "print_time_s": t,
            "filament_g": 40.5 if sliced else None,
        },
    }


def test_fab_manifest_and_sim_report_read_defensively(tmp_path):
    fab = tmp_path / "fab"
    fab.mkdir()
    (fab / "manifest.json").write_text(json.dumps(_manifest(sliced=False)))
    sim = {
        "steady": False,
        "forms": [
            {
                "name": "cups_a",
                "steady": True,
                "tests": [
                    {
                        "test": "shake-held-x",
                        "pass": True,
                        "max_displacement_voxels": 0.01,
                        "max_rotation_deg": 0.1,
                        "worst_piece": 2,
                    }
                ],
            },
            {
                "name": "cups_b",
                "tests": [{"test": "drop", "pass": False, "max_displacement_voxels": "far"}],
            },
        ],
        "parameters": {"friction": 0.35, "seed": 0, "nested": {"ignored": 1}},
    }
    res = write_manual(
        samples.nested_cups(), tmp_path / "m", fab_dir=fab, sim_report=sim, image_width=WIDTH
    )
    html = Path(res["html"]).read_text(encoding="utf-8")
    for needle in (
        "Original Prusa MK4",
        "PLA",
        "0.2 mm between",
        "not sliced",
        "plate 1 · 2.5 g",
        "shake-held-x",
        "NOT steady",
        "friction 0.35",
        "29.8 × 29.8 × 19.8 mm printed",
    ):
        assert needle in html, needle
    assert res["pages"] == pdf_pages(res["pdf"])

    (fab / "manifest.json").write_text(json.dumps(_manifest(sliced=True)))
    res = write_manual(samples.nested_cups(), tmp_path / "m2", fab_dir=fab, image_width=WIDTH)
    html = Path(res["html"]).read_text(encoding="utf-8")
    assert html.count("1h 25m 30s") == 2 and "40.5 g" in html  # plate 1 and the total
    assert "not sliced" in html  # plate 2 has no time


def test_bad_optional_inputs_are_input_errors(tmp_path):
    p = samples.nested_cups()
    with pytest.raises(InputError, match="no manifest.json"):
        write_manual(p, tmp_path / "a", fab_dir=tmp_path)
    bad = tmp_path / "sim.json"
    bad.write_text("[1, 2]")
    with pytest.raises(InputError, match="not a sim report"):
        write_manual(p, tmp_path / "a", sim_report=bad)
    bad.write_text("{nope")
    with pytest.raises(InputError, match="not JSON"):
        write_manual(p, tmp_path / "a", sim_report=bad)
    d = p.to_dict()
    d["forms"][0]["disassembly"] = d["forms"][0]["disassembly"][:1]
    with pytest.raises(InputError, match="covers 1 of 3 pieces"):
        write_manual(pz.from_dict(d), tmp_path / "a")
    assert not (tmp_path / "a").exists()


def test_blocked_step_is_flagged_not_hidden(tmp_path):
    d = samples.nested_cups().to_dict()
    d["forms"][0]["disassembly"][1]["direction"] = "-z"  # the block cannot go down through the cup
    res = write_manual(pz.from_dict(d), tmp_path / "m", image_width=WIDTH)
    assert not res["valid"] and any("blocked" in w for w in res["warnings"])
    html = Path(res["html"]).read_text(encoding="utf-8")
    assert "cannot be done as drawn" in html and "NOT valid" in html


@pytest.mark.slow
def test_cli_gif_and_failures_keep_existing_output(cli, tmp_path):
    puzzle = tmp_path / "stack.json"
    pz.save(stack_and_row(3), puzzle)
    out = tmp_path / "out"
    r = cli("manual", puzzle, "-o", out, "--gif", "--quiet", "--image-width", "320", "--no-verify")
    assert r.returncode == 0, r.stderr
    assert "8 steps" in r.stdout
    gif = Image.open(out / "reconfigure.gif")
    assert gif.n_frames > 2 * 8  # two removals + two insertions, several frames each
    frames = []
    for i in (0, gif.n_frames // 2, gif.n_frames - 1):
        gif.seek(i)
        frames.append(np.asarray(gif.convert("RGB")).astype(int))
    assert np.abs(frames[0] - frames[1]).sum() > 0 and np.abs(frames[1] - frames[2]).sum() > 0
    assert 'src="reconfigure.gif"' in (out / "manual.html").read_text(encoding="utf-8")
    before = (out / "manual.pdf").read_bytes()

    bad_sim = tmp_path / "sim.json"
    bad_sim.write_text("not json")
    r = cli("manual", puzzle, "-o", out, "--sim", bad_sim, "--no-verify")
    assert r.returncode == 2 and "not JSON" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert (out / "manual.pdf").read_bytes() == before
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]
    r = cli("manual", tmp_path / "missing.json", "-o", tmp_path / "new")
    assert r.returncode == 2 and not (tmp_path / "new").exists()


def _text(html_path) -> str:
    import html as h

    t = re.sub(
        r"<script.*?</script>|<style.*?</style>", "", Path(html_path).read_text(), flags=re.S
    )
    return re.sub(r"\s+", " ", h.unescape(re.sub(r"<[^>]+>", " ", t)))


def test_the_cover_says_only_what_was_measured(tmp_path, cups_manual):
    """No steadiness claim without a check: the cover says nothing was
    checked when no sim report is given, and states each form's verdicts
    (which check, the load held, the fit pressure) when one is."""
    out, res, _ = cups_manual
    text = _text(res["html"])
    assert "holds together by" not in text and "was not checked" in text
    from dissect.sim.simparams import SimParams
    from dissect.sim.simulation import simulate

    rep = simulate(samples.nested_cups(), params=SimParams(shake_seconds=0.5, drops=1))
    bad = json.loads(json.dumps(rep))
    bad["forms"][1]["steady"] = bad["forms"][1]["static_steady"] = False
    bad["forms"][1]["failures"] = [
        "static drop-x+: landing on its +x side, contact forces balance 3.00 g"
    ]
    bad["steady"] = False
    res = write_manual(samples.nested_cups(), tmp_path / "m", sim_report=bad, image_width=WIDTH)
    text = _text(res["html"])
    assert (
        "cups_a holds together by its shape and a snug fit in the simulation and the static check"
        in text
    )
    assert "at a snug fit of 30 kPa" in text and "at least 61.7 g in the hand" in text
    assert "cups_b is NOT steady in the simulation and the static check" in text
    assert "contact forces balance 3.00 g" in text
    assert "Statically steady" in text and "Held in the hand" in text
