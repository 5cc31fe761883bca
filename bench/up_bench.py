"""How `--up auto` (solver/upaxis.py) agrees with the up axes people chose.

References: the up axis bench/design_bench.py PAIRS gives each mesh of
../shared/meshes, and the `up axis` column of examples/SOURCES.md for the
bundled examples/. For each mesh: the axis auto picks and by which rule, the
axis the most stable pose alone would pick (rule 3 on every file), the
toppling acceleration of every axis, the seconds auto took; then the number
of agreements, and how that number moves with the two constants
(STANDS_G, SUPPORT_BAND). Prints markdown (docs/voxelizer.md, "The up axis").

Usage: python bench/up_bench.py
"""

from __future__ import annotations

import re
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))

from design_bench import MESHES, PAIRS  # noqa: E402

from dissect.solver import upaxis  # noqa: E402
from dissect.solver.voxelize import load_mesh  # noqa: E402


def references() -> list[tuple[Path, str, str]]:
    """(mesh file, reference axis, where the reference comes from)."""
    out, seen = [], set()
    for a_file, up_a, b_file, up_b, *_ in PAIRS.values():
        for f, up in ((a_file, up_a), (b_file, up_b)):
            if f not in seen and (MESHES / f).exists():
                seen.add(f)
                out.append((MESHES / f, up, "design_bench"))
    for f in sorted(MESHES.glob("*")):  # meshes no pair uses: listed without a reference
        if (
            f.suffix.lower() in (".obj", ".stl", ".ply", ".off", ".glb", ".gltf")
            and f.name not in seen
        ):
            out.append((f, "", "shared, no pair"))
    text = (ROOT / "examples" / "SOURCES.md").read_text()
    for line in text.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) < 4 or cells[-1] not in ("x", "y", "z", "-x", "-y", "-z"):
            continue
        for f in re.split(r",\s*", cells[0]):
            if (ROOT / "examples" / f).exists():
                out.append((ROOT / "examples" / f, cells[-1], "examples"))
    return out


def sign(a: str) -> str:
    return a if not a or a[0] in "+-" else "+" + a


def main() -> int:
    refs = references()
    loaded = [(p, ref, where, load_mesh(p, "z")[0]) for p, ref, where in refs]
    judged = [x for x in loaded if x[1]]
    print(
        "| mesh | from | reference | auto | rule | agrees | most stable alone | "
        + " | ".join(sign(a) for a in upaxis.TIE_ORDER)
        + " | s |"
    )
    print("|---|---|---|---|---|---|---|" + "---:|" * (len(upaxis.TIE_ORDER) + 1))
    agree = {"auto": 0, "stable": 0}
    for p, ref, where, mesh in loaded:
        t = time.perf_counter()
        ch = upaxis.resolve_up(mesh, p.suffix, "auto")
        sec = time.perf_counter() - t
        alone = upaxis.resolve_up(mesh, ".none", "auto")  # no format rule: rule 3 only
        scores = upaxis.toppling_accelerations(mesh)
        agree["auto"] += ch.signed == sign(ref)
        agree["stable"] += alone.signed == sign(ref)
        said = ("yes" if ch.signed == sign(ref) else "no") if ref else "-"
        print(
            f"| {p.name} | {where} | {sign(ref) or '-'} | {ch.signed} | {ch.rule} | "
            f"{said} | {alone.signed} | "
            + " | ".join(f"{scores[a]:.2f}" for a in upaxis.TIE_ORDER)
            + f" | {sec:.2f} |"
        )
    n = len(judged)
    print(
        f"\nagree: auto {agree['auto']} of {n}, the most stable pose alone {agree['stable']} of {n}"
    )
    print("\n| STANDS_G | SUPPORT_BAND | auto agrees |\n|---:|---:|---:|")
    keep = upaxis.STANDS_G, upaxis.SUPPORT_BAND
    for band in (0.01, 0.02, 0.04):
        for g in (0.0, 0.02, 0.05, 0.1, 0.15, 0.2, 0.25):
            upaxis.STANDS_G, upaxis.SUPPORT_BAND = g, band
            k = sum(
                upaxis.resolve_up(mesh, p.suffix, "auto").signed == sign(ref)
                for p, ref, _, mesh in judged
            )
            print(f"| {g} | {band} | {k} of {n} |")
    upaxis.STANDS_G, upaxis.SUPPORT_BAND = keep
    return 0


if __name__ == "__main__":
    sys.exit(main())
