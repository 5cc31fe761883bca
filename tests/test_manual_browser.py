"""The HTML manual's 3D view in a real browser: headless Chromium
(tests/browser.py) loads a manual written to a temporary folder, from
file:// with every host name unresolvable, and the page must come up with
no console message and no failed load, every form and step a live view,
and the views on screen drawn (non-white pixels in the canvas and in a
screenshot with the pictures hidden); a drag (mouse or finger) turns a
view, the wheel zooms it after a click. Without WebGL, or without three.js,
the page keeps its pictures.

Skips when no Chromium is installed, except where DISSECT_REQUIRE_CHROMIUM
is set (.ci/run sets it, after installing chromium with apt)."""

import json
import os
import shutil

import browser as B
import numpy as np
import pytest
from PIL import Image

from dissect.core import samples
from dissect.manual import write_manual

if B.chromium() is None:
    if os.environ.get("DISSECT_REQUIRE_CHROMIUM"):
        pytest.fail(
            "DISSECT_REQUIRE_CHROMIUM is set but no chromium binary was found", pytrace=False
        )
    pytest.skip("no chromium binary (apt-get install chromium)", allow_module_level=True)

WIDTH = 400


@pytest.fixture(scope="module")
def cups(tmp_path_factory):
    out = tmp_path_factory.mktemp("browser") / "manual"
    res = write_manual(samples.nested_cups(), out, image_width=WIDTH)
    return out, res


def _clean(res):
    assert res["returncode"] == 0
    assert B.errors(res["attrs"]) == []
    assert res["console"] == [], res["console"]
    assert res["attrs"].get("data-probe-done") == "1"


def test_the_views_load_and_draw(cups, tmp_path):
    out, man = cups
    # the cover and the first step, the pictures hidden: what is drawn comes from the canvas
    css = (
        "section.page:not(:first-child):not(#s1-2) { display: none }"
        " figure img { visibility: hidden }"
    )
    page = B.probe_copy(out, css)
    shot = tmp_path / "shot.png"
    res = B.run(page, B.WEBGL, screenshot=shot, size=(900, 1800))
    _clean(res)
    a = res["attrs"]
    assert a["data-viewer"] == "ready", a
    assert int(a["data-viewer-views"]) == 2 + len(man["steps"])
    drawn = json.loads(a["data-probe-ink"])
    assert [d["view"] for d in drawn] == ["form-1", "form-2", "s1-2"]
    for d in drawn:
        assert d["ink"] > 0.03, d  # share of the canvas not white
    # the screenshot: each canvas shows piece colours (saturated pixels), the page around it is grey
    img = np.asarray(Image.open(shot).convert("RGB")).astype(int)
    for d in drawn:
        x, y, w, h = (int(round(v)) for v in d["rect"])
        cell = img[y : y + h, x : x + w]
        saturated = (cell.max(-1) - cell.min(-1)) > 40
        assert saturated.mean() > 0.02, (d, saturated.mean())
    assert (img.max(-1) - img.min(-1) > 40).mean() < 0.5  # not a blank or garbage frame either


def test_without_webgl_the_pictures_stay(cups):
    out, _ = cups
    res = B.run(B.probe_copy(out), B.NO_WEBGL)
    _clean(res)
    a = res["attrs"]
    assert a["data-viewer"] == "off" and "WebGL" in a["data-viewer-detail"]
    assert 'class="live"' not in res["dom"] and "<canvas" not in res["dom"]
    assert res["dom"].count('<img src="images/') >= 2 + 3


def test_without_three_js_the_pictures_stay_and_the_probe_sees_it(cups, tmp_path):
    out, _ = cups
    broken = tmp_path / "manual"
    shutil.copytree(out, broken)
    (broken / "viewer" / "three.min.js").unlink()
    res = B.run(B.probe_copy(broken), B.WEBGL)
    a = res["attrs"]
    assert a["data-viewer"] == "off" and "three.js did not load" in a["data-viewer-detail"]
    errs = B.errors(a)
    # the failed load, then OrbitControls.js throwing without THREE (a file:// script's error
    # reaches the page as "Script error."); viewer.js itself ran to its check ("off" above)
    assert errs[0].startswith("failed to load") and errs[0].endswith("/viewer/three.min.js")
    assert errs[1:] == ["Script error."], errs
    assert "<canvas" not in res["dom"]


# after load: pause the first form's view, then read a checksum of its canvas after each of:
# nothing, a wheel turn before any click (the page's: the view must not zoom), a mouse drag,
# a one-finger (touch) drag sideways, a wheel turn after the click. Pointer capture is stubbed:
# a synthetic pointer is not one the browser can capture.
_TURN = """
var f = document.querySelector('figure[data-view="form-1"]'), c = f.querySelector("canvas");
var r = c.getBoundingClientRect(), sigs = [], root = document.documentElement;
c.setPointerCapture = c.releasePointerCapture = function () {};
function sig() {
  var d = window.probePixels(c), s = 0;
  for (var i = 0; i < d.length; i += 4) s = (s * 31 + d[i] + 7 * d[i + 1] + 13 * d[i + 2]) % 1000000007;
  sigs.push(s);
  root.setAttribute("data-probe-turn", JSON.stringify(sigs));
}
function drag(kind, x0, x1) {
  function ev(t, x) {
    c.dispatchEvent(new PointerEvent(t, { pointerId: kind === "touch" ? 7 : 1, pointerType: kind,
      isPrimary: true, button: 0, buttons: t === "pointerup" ? 0 : 1, bubbles: true,
      clientX: r.left + x, clientY: r.top + r.height / 2 }));
  }
  ev("pointerdown", x0);
  for (var k = 1; k <= 4; k++) ev("pointermove", x0 + (k * (x1 - x0)) / 4);
  ev("pointerup", x1);
}
function wheel() {
  c.dispatchEvent(new WheelEvent("wheel", { deltaY: -400, bubbles: true, cancelable: true,
    clientX: r.left + r.width / 2, clientY: r.top + r.height / 2 }));
}
var acts = [function () {}, wheel, function () { drag("mouse", 60, 160); },
            function () { drag("touch", 200, 120); }, wheel];
var i = 0;
function next() {
  if (i > 0) sig();
  if (i === acts.length) return;
  acts[i++]();
  setTimeout(next, 300);
}
(function start() {  // after the view's first frame: a loaded machine may draw it late
  if (!f.getAttribute("data-frames")) return setTimeout(start, 50);
  f.querySelector(".viewbar button").click();  // Pause
  setTimeout(next, 300);
})();
"""


def test_drag_turns_and_wheel_zooms_after_a_click(cups):
    out, _ = cups
    res = B.run(B.probe_copy(out, "", _TURN), B.WEBGL)
    _clean(res)
    assert res["attrs"]["data-viewer"] == "ready"
    still, wheel_before_click, mouse, touch, wheel_after = json.loads(
        res["attrs"]["data-probe-turn"]
    )
    assert still != 0  # drawn (a blank canvas hashes to 0)
    assert wheel_before_click == still  # the wheel scrolls the page until one clicks the view
    assert mouse != still and touch != mouse and wheel_after != touch
