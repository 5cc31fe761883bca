"""Benchmark: two ~30k-triangle meshes voxelized as a pair at N = 32 (target <= 5 s).

The meshes are procedural (a torus and a squashed UV sphere), so the benchmark
runs from a clean clone. Usage: python bench/voxelize_bench.py [--repeat 3]
Prints a markdown row for docs/benchmarks.md.
"""

import argparse
import platform
import tempfile
import time
from pathlib import Path

import numpy as np
import trimesh

from dissect.solver.voxelize import voxelize_pair


def meshes(tmp: Path):
    torus = trimesh.creation.torus(
        major_radius=1.0, minor_radius=0.35, major_sections=150, minor_sections=100
    )
    blob = trimesh.creation.uv_sphere(radius=1.0, count=[87, 87])
    blob.apply_scale((1.4, 1.0, 0.7))
    pa, pb = tmp / "torus30k.stl", tmp / "blob30k.ply"
    torus.export(pa)
    blob.export(pb)
    return pa, pb, len(torus.faces), len(blob.faces)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--resolution", type=int, default=32)
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as d:
        pa, pb, fa, fb = meshes(Path(d))
        times = []
        for _ in range(a.repeat):
            t = time.perf_counter()
            ma, mb, params = voxelize_pair(pa, pb, a.resolution)
            times.append(time.perf_counter() - t)
    med = float(np.median(times))
    print(
        f"triangles {fa} + {fb}, N = {a.resolution}: voxels {ma.voxels} / {mb.voxels} "
        f"(difference {100 * params['count_difference']:.2f} %), median {med:.2f} s of {a.repeat} "
        f"(min {min(times):.2f} s) on {platform.processor() or platform.machine()}"
    )
    print(
        f"| voxelize pair | {fa} + {fb} triangles, N = {a.resolution} | {med:.2f} s | <= 5 s | "
        f"{'met' if med <= 5 else 'missed'} |"
    )


if __name__ == "__main__":
    main()
