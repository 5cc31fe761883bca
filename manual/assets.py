"""The files of the HTML manual's 3D view, copied into DIR/viewer/.

three.js (manual/vendor/three/: a pinned release, its licence and checksums,
README.md there says where it came from) and the view itself
(manual/viewer/viewer.js). Copied byte for byte, so the manual folder works
on its own, offline, and the same inputs give the same bytes.
"""

from __future__ import annotations

import hashlib
import shutil
from pathlib import Path

HERE = Path(__file__).resolve().parent
VENDOR = HERE / "vendor" / "three"
THREE_VERSION = "0.147.0"
FOLDER = "viewer"  # inside the manual's output directory

# (source, name in DIR/viewer/), scripts in the order the page loads them
SCRIPTS = (
    (VENDOR / "three.min.js", "three.min.js"),
    (VENDOR / "OrbitControls.js", "OrbitControls.js"),
    (HERE / "viewer" / "viewer.js", "viewer.js"),
)
OTHER = ((VENDOR / "LICENSE", "three.js-LICENSE.txt"),)


def vendored_checksums() -> dict[str, str]:
    """{file name: sha256} as recorded in manual/vendor/three/SHA256SUMS."""
    out = {}
    for line in (VENDOR / "SHA256SUMS").read_text(encoding="utf-8").splitlines():
        if line.strip():
            digest, name = line.split(maxsplit=1)
            out[name.strip()] = digest
    return out


def sha256(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def copy_viewer(out_dir: Path) -> list[str]:
    """Copy the view's files into out_dir/viewer/; returns the scripts' paths
    relative to out_dir, in load order."""
    dest = Path(out_dir) / FOLDER
    dest.mkdir()
    for src, name in SCRIPTS + OTHER:
        shutil.copyfile(src, dest / name)
    return [f"{FOLDER}/{name}" for _, name in SCRIPTS]
