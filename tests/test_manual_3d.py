"""The HTML manual's 3D view, its Python side (dissect.manual.model3d,
assets, html): the scene data covers each piece exactly, the exploded view
and the step paths leave the pieces apart, the data is compact and safe
inside a script element, every step and form has its view, and the
vendored three.js is the pinned one. tests/test_manual_browser.py loads the
page in Chromium."""

import json
import re

import numpy as np
import pytest

from dissect.core import samples
from dissect.core.grid import DIR_INDEX, DIR_VECTORS
from dissect.manual import assets, write_manual
from dissect.manual.document import Document, Figure, Page, Viewer
from dissect.manual.html import write_html
from dissect.manual.model3d import explode_offsets, scene_data
from dissect.manual.procedural import peeled
from dissect.manual.scene import DEFAULT_CAMERA
from dissect.manual.sequence import plan

WIDTH = 400


def _scene(text: str) -> dict:
    m = re.search(r'<script type="application/json" id="dissect-scene">(.*?)</script>', text, re.S)
    return json.loads(m.group(1))


def _cells(boxes) -> list[tuple]:
    return [
        (x, y, z)
        for b in boxes
        for x in range(b[0], b[3])
        for y in range(b[1], b[4])
        for z in range(b[2], b[5])
    ]


def _scene_of(puzzle) -> dict:
    secs = plan(puzzle)
    anchors = [[f"s{i}-{m.number}" for m in s.moves] for i, s in enumerate(secs)]
    cams = [[DEFAULT_CAMERA for _ in s.moves] for s in secs]
    return scene_data(puzzle, secs, anchors, cams, {"step": 0.76, "cover": 0.8})


@pytest.fixture(scope="module")
def cups(tmp_path_factory):
    out = tmp_path_factory.mktemp("cups3d") / "manual"
    res = write_manual(samples.nested_cups(), out, image_width=WIDTH)
    return out, res, _scene((out / "manual.html").read_text(encoding="utf-8"))


def test_boxes_cover_each_piece_exactly_once(cups):
    _, _, data = cups
    puzzle = samples.nested_cups()
    assert data["format"] == "dissect-manual-3d" and data["up"] == "+z"
    for form, fd in zip(puzzle.forms, data["forms"]):
        assert fd["dims"] == list(form.dims)
        for p in fd["pieces"]:
            cells = _cells(p["boxes"])
            assert len(cells) == len(set(cells))  # no overlap
            want = {tuple(v) for v in np.argwhere(form.labels == p["id"]).tolist()}
            assert set(cells) == want


def test_explode_separates_the_pieces_and_paths_clear_the_rest():
    puzzle = peeled(12, (5, 5, 5), seed=3)
    data = _scene_of(puzzle)
    for k, (form, fd) in enumerate(zip(puzzle.forms, data["forms"])):
        moved = set()
        for p in fd["pieces"]:
            off = np.array(p["explode"])
            assert np.linalg.norm(off) > 0 or len(fd["pieces"]) == 1
            # whole-voxel offsets do not always come out; sample each cell's centre instead
            for c in _cells(p["boxes"]):
                moved.add(tuple(np.floor(np.array(c) + 0.5 + off).astype(int)))
        assert len(moved) == len(form.labels[form.labels > 0])  # no two cells land together
    assert data["steps"] and all(
        s["camera"]["azimuth"] == DEFAULT_CAMERA.azimuth for s in data["steps"]
    )
    paths = 0
    for s in data["steps"]:
        labels = puzzle.forms[s["form"]].labels
        if s["removal"] is None:
            assert s["path"] is None
            continue
        path = np.array(s["path"])
        assert np.cross(path, DIR_VECTORS[DIR_INDEX[s["removal"]]]).tolist() == [0, 0, 0]
        assert path @ DIR_VECTORS[DIR_INDEX[s["removal"]]] > 0
        piece = {tuple(v) for v in (np.argwhere(labels == s["piece"]) + path).tolist()}
        rest = {tuple(v) for v in np.argwhere(np.isin(labels, s["present"])).tolist()}
        assert not piece & rest and s["piece"] not in s["present"]
        paths += 1
    assert paths >= 10


def test_explode_factor_is_the_smallest_that_clears():
    # two bars side by side: any outward push separates them, the smallest factor is taken
    labels = np.zeros((2, 3, 1), np.int32)
    labels[0], labels[1] = 1, 2
    off = explode_offsets(labels, [1, 2])
    assert off[1] == [-0.3, 0.0, 0.0] and off[2] == [0.3, 0.0, 0.0]  # 0.6 x the 0.5 voxel offset


def test_every_step_and_form_has_a_view_and_the_data_is_compact(cups):
    out, res, data = cups
    text = (out / "manual.html").read_text(encoding="utf-8")
    views = re.findall(r'<figure data-view="([^"]+)"', text)
    assert views == [c["view"] for c in data["covers"]] + [s["view"] for s in data["steps"]]
    assert [s["view"] for s in data["steps"]] == [s["view_3d"] for s in res["steps"]]
    assert len(data["steps"]) == len(res["steps"]) and len(data["covers"]) == 2
    # the pictures stay in every enhanced figure (print, no WebGL)
    assert len(re.findall(r'<figure data-view="[^"]+"><img src="images/', text)) == len(views)
    # compact: voxel boxes, not meshes (nested cups: 2 forms x 27 voxels)
    n_vox = sum(int((f.labels > 0).sum()) for f in samples.nested_cups().forms)
    raw = re.search(r'id="dissect-scene">(.*?)</script>', text, re.S).group(1)
    assert len(raw.encode()) < 120 * n_vox, len(raw)
    # the same inputs, the same bytes (the view's files too)
    index = json.loads((out / "manual.json").read_text())
    assert index["viewer"] == {
        "scripts": [f"viewer/{n}" for n in ("three.min.js", "OrbitControls.js", "viewer.js")],
        "three_js": assets.THREE_VERSION,
    }


def test_scene_json_cannot_end_its_script_element(tmp_path):
    nasty = {"name": "</script><script>alert(1)</script> & <!--"}
    doc = Document("t", [Page("p", "x", blocks=[Figure("a.png", "a", 1.0, view="v")])])
    doc.viewer = Viewer(nasty, ["viewer/viewer.js"])
    text = write_html(doc, tmp_path).read_text(encoding="utf-8")
    assert text.count("</script>") == 2 and "<!--" not in text
    assert _scene(text) == nasty
    assert '<figure data-view="v"><img src="a.png" alt="a"></figure>' in text


def test_vendored_three_js_is_the_pinned_release_and_copied_whole(cups):
    out, _, _ = cups
    sums = assets.vendored_checksums()
    assert set(sums) == {"three.min.js", "OrbitControls.js", "LICENSE"}
    for name, digest in sums.items():
        assert assets.sha256(assets.VENDOR / name) == digest, name
    assert assets.sha256(out / "viewer" / "three.min.js") == sums["three.min.js"]
    assert assets.sha256(out / "viewer" / "three.js-LICENSE.txt") == sums["LICENSE"]
    assert "MIT License" in (out / "viewer" / "three.js-LICENSE.txt").read_text()
    head = (out / "viewer" / "three.min.js").read_text(encoding="utf-8")[:400]
    assert "SPDX-License-Identifier: MIT" in head
    # three.js's REVISION constant is the minor version of the npm release
    revision = assets.THREE_VERSION.split(".")[1]
    assert f'const e="{revision}"' in (out / "viewer" / "three.min.js").read_text(encoding="utf-8")
    # the view's own script: a classic script (file:// pages cannot load modules), no network
    js = (out / "viewer" / "viewer.js").read_text(encoding="utf-8")
    assert not re.search(r"^\s*(import|export)\s", js, re.M)
    assert not re.search(r"https?://|fetch\(|XMLHttpRequest|import\(", js)
