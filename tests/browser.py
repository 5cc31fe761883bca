"""Load a written manual in headless Chromium (tests/test_manual_browser.py,
and the README's screenshot: `python tests/browser.py MANUAL_DIR OUT.png`).

`probe` writes a copy of manual.html beside it (same folder, so every
relative path resolves as in the manual) with two additions: a first script
in <head> that records every error event (uncaught exceptions and elements
that failed to load, caught in the capture phase), every unhandled rejection
and every console.error / console.warn into <html data-probe-errors>, and a
last script that, once each view on screen has drawn, counts the opaque non-white
pixels of each live view's canvas on screen into data-probe-ink (with the
canvas's place on the page, CSS pixels). Chromium prints the
DOM after its virtual time budget (--dump-dom); its stderr carries the
console's messages (--enable-logging=stderr: lines with "CONSOLE"). Any
host name resolves to nothing (--host-resolver-rules), so a network request
fails loudly instead of loading.

WebGL in headless Chromium here (Chromium 150, Debian 12, no GPU, measured
2026-12-19): `--use-angle=swiftshader --enable-unsafe-swiftshader` gives
WebGL 2 on the CPU; `--use-gl=swiftshader` gives no WebGL at all (the view
degrades to the pictures).
"""

from __future__ import annotations

import html as H
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

WEBGL = ["--use-angle=swiftshader", "--enable-unsafe-swiftshader"]
NO_WEBGL = ["--disable-3d-apis", "--disable-webgl"]

_HEAD = """<script>(function () {
  var errs = [], root = document.documentElement;
  function note(m) { errs.push(String(m)); root.setAttribute("data-probe-errors", JSON.stringify(errs)); }
  root.setAttribute("data-probe-errors", "[]");
  // a canvas's pixels, read through a copy (reading the view's own canvas again and again
  // makes Chromium advise willReadFrequently on the console)
  var scratch = document.createElement("canvas");
  window.probePixels = function (c) {
    scratch.width = c.width;
    scratch.height = c.height;
    var x = scratch.getContext("2d", { willReadFrequently: true });
    x.clearRect(0, 0, c.width, c.height);
    x.drawImage(c, 0, 0);
    return x.getImageData(0, 0, c.width, c.height).data;
  };
  addEventListener("error", function (e) {
    var t = e.target;
    note(t && t !== window && (t.src || t.href) ? "failed to load " + (t.src || t.href) : e.message);
  }, true);
  addEventListener("unhandledrejection", function (e) { note("unhandled rejection " + e.reason); });
  ["error", "warn"].forEach(function (k) {
    var f = console[k];
    console[k] = function () { note(k + ": " + Array.prototype.join.call(arguments, " ")); return f.apply(console, arguments); };
  });
})();</script>
"""

_TAIL = """<script>(function () {
  var root = document.documentElement, n = 0;
  function ink(c) {
    var d = window.probePixels(c), k = 0;
    // drawn and not white (a canvas never drawn is transparent black)
    for (var i = 0; i < d.length; i += 4) if (d[i + 3] > 200 && (d[i] < 235 || d[i + 1] < 235 || d[i + 2] < 235)) k++;
    return k / (c.width * c.height);
  }
  function check() {
    var figs = document.querySelectorAll("figure[data-live]"), drawn = [], waiting = 0;
    figs.forEach(function (f) {
      var r = f.getBoundingClientRect(), onScreen = r.bottom > 0 && r.top < innerHeight;
      if (!onScreen || getComputedStyle(f).display === "none") return;
      if (!f.getAttribute("data-frames")) { waiting++; return; }
      var c = f.querySelector("canvas"), b = c.getBoundingClientRect();
      drawn.push({ view: f.getAttribute("data-view"), ink: ink(c), rect: [b.left, b.top, b.width, b.height] });
    });
    if ((waiting || !root.getAttribute("data-viewer")) && n++ < 600) return setTimeout(check, 50);
    root.setAttribute("data-probe-ink", JSON.stringify(drawn));
    root.setAttribute("data-probe-done", "1");
  }
  addEventListener("load", function () { setTimeout(check, 50); });
})();</script>
"""


def chromium() -> str | None:
    """The Chromium binary: $DISSECT_CHROMIUM (a name on PATH or a path), else the first of chromium,
    chromium-browser, google-chrome on PATH."""
    env = os.environ.get("DISSECT_CHROMIUM")
    if env:
        return shutil.which(env)
    for name in ("chromium", "chromium-browser", "google-chrome"):
        found = shutil.which(name)
        if found:
            return found
    return None


def probe_copy(
    manual_dir: Path, css: str = "", script: str = "", name: str = "_probe.html"
) -> Path:
    """manual_dir/name: manual.html with the probe's scripts (module doc), an
    extra style sheet `css` and an extra script `script` run on load."""
    text = (Path(manual_dir) / "manual.html").read_text(encoding="utf-8")
    head = _HEAD + (f"<style>{css}</style>\n" if css else "")
    extra = (
        f'<script>addEventListener("load", function () {{ {script} }});</script>\n'
        if script
        else ""
    )
    text = text.replace("<head>\n", "<head>\n" + head, 1).replace(
        "</body>", extra + _TAIL + "</body>", 1
    )
    out = Path(manual_dir) / name
    out.write_text(text, encoding="utf-8")
    return out


def run(
    page: Path,
    flags: list[str],
    *,
    screenshot: Path | None = None,
    size=(1000, 1400),
    budget_ms: int = 40000,
    timeout_s: float = 120,
) -> dict:
    """Load `page` in headless Chromium; returns {"attrs": <html>'s attributes,
    "console": the console lines of stderr, "dom": the DOM}; with
    `screenshot`, writes that PNG too (a second run: Chromium does one or the other)."""
    exe = chromium()
    assert exe, "no chromium binary"
    with tempfile.TemporaryDirectory() as profile:
        base = [
            exe,
            "--headless",
            "--no-sandbox",
            "--disable-dev-shm-usage",
            "--no-first-run",
            "--disable-extensions",
            "--disable-background-networking",
            "--mute-audio",
            f"--user-data-dir={profile}",
            "--host-resolver-rules=MAP * ~NOTFOUND",
            "--enable-logging=stderr",
            "--v=0",
            "--hide-scrollbars",
            f"--window-size={size[0]},{size[1]}",
            f"--virtual-time-budget={budget_ms}",
            *flags,
        ]
        url = Path(page).resolve().as_uri()
        r = subprocess.run(
            ["nice", "-n", "19", *base, "--dump-dom", url],
            capture_output=True,
            text=True,
            timeout=timeout_s,
        )
        if screenshot is not None:
            subprocess.run(
                ["nice", "-n", "19", *base, f"--screenshot={Path(screenshot).resolve()}", url],
                capture_output=True,
                text=True,
                timeout=timeout_s,
                check=True,
            )
    m = re.search(r"<html([^>]*)>", r.stdout)
    attrs = (
        {k: H.unescape(v) for k, v in re.findall(r'([\w-]+)="([^"]*)"', m.group(1))} if m else {}
    )
    console = [ln for ln in r.stderr.splitlines() if ":CONSOLE" in ln]
    return {"attrs": attrs, "console": console, "dom": r.stdout, "returncode": r.returncode}


def errors(attrs: dict) -> list[str]:
    return json.loads(attrs.get("data-probe-errors", '["the probe did not run"]'))


# the README's picture (docs/images/manual-3d.png): the cover's title and its two forms, 70 %
# exploded, above step 6 of building form 1 (the moving piece slid out, its arrow)
README_CSS = (
    "section.page:not(#cover):not(#s1-6) { display: none }"
    " section.cover > :not(h1):not(.figs) { display: none }"
)
README_SCRIPT = (
    'document.querySelectorAll(".viewbar input[type=range]").forEach(function (s) {'
    ' s.value = "70"; s.dispatchEvent(new Event("input")); });'
)


def main(argv: list[str]) -> int:
    manual_dir, png = Path(argv[0]), Path(argv[1])
    page = probe_copy(manual_dir, README_CSS, README_SCRIPT)
    try:
        res = run(page, WEBGL, screenshot=png, size=(1000, 1620))
    finally:
        page.unlink()
    print(res["attrs"].get("data-viewer"), errors(res["attrs"]), res["attrs"].get("data-probe-ink"))
    return 0 if res["attrs"].get("data-viewer") == "ready" and not errors(res["attrs"]) else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
