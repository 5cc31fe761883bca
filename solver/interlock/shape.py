"""The SHAPE argument of `dissect interlock`: a primitive or a mesh file.

Primitives are solid boxes of voxels: `cube:N` (N x N x N) and `box:AxBxC`
(A voxels along x, B along y, C along z; +z up). A mesh file is voxelized as
`dissect voxelize` does (solver.voxelize.voxelize_one: voxel centre inside,
`resolution` voxels along the longest side, `up` becomes +z).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

import numpy as np

from dissect.core.errors import InputError

MAX_SIDE = 64  # voxels along one side of a primitive (the voxelizer's bound too)
_INT = r"\s*([0-9]+)\s*"


@dataclass
class Shape:
    name: str  # the form's name in puzzle.json
    occupancy: np.ndarray  # (nx, ny, nz) bool, +z up
    source: dict = field(default_factory=dict)  # the form's `source` entry
    warnings: list[str] = field(default_factory=list)
    up: object = None  # a mesh's solver.upaxis.UpChoice (None for a primitive)

    @property
    def voxels(self) -> int:
        return int(self.occupancy.sum())


def is_primitive(spec: str) -> bool:
    return ":" in spec and spec.split(":", 1)[0].strip().lower() in ("cube", "box")


def _side(text: str, spec: str) -> int:
    n = int(text)
    if not 1 <= n <= MAX_SIDE:
        raise InputError(f"{spec!r}: sides must be 1..{MAX_SIDE} voxels, got {n}")
    return n


def primitive(spec: str) -> Shape:
    """`cube:N` or `box:AxBxC` (voxels). Raises InputError naming the problem."""
    kind, _, rest = spec.partition(":")
    kind = kind.strip().lower()
    if kind == "cube":
        m = re.fullmatch(_INT, rest)
        if not m:
            raise InputError(f"{spec!r}: write cube:N with N the side in voxels, e.g. cube:4")
        dims = (_side(m.group(1), spec),) * 3
        name = f"cube{dims[0]}"
    elif kind == "box":
        m = re.fullmatch(_INT + "[xX]" + _INT + "[xX]" + _INT, rest)
        if not m:
            raise InputError(f"{spec!r}: write box:AxBxC with the sides in voxels, e.g. box:4x4x6")
        dims = tuple(_side(g, spec) for g in m.groups())
        name = "box{}x{}x{}".format(*dims)
    else:
        raise InputError(f"unknown primitive {kind!r} in {spec!r}; use cube:N or box:AxBxC")
    return Shape(
        name, np.ones(dims, dtype=bool), {"primitive": spec.strip().lower(), "dims": list(dims)}
    )


def load_shape(spec: str, resolution: int = 16, up: str = "z") -> Shape:
    """A primitive (see module doc) or a mesh file voxelized at `resolution`."""
    if not str(spec).strip():
        raise InputError("the shape is empty; give a mesh file, cube:N or box:AxBxC")
    if is_primitive(spec):
        return primitive(spec)
    if ":" in spec and not any(
        spec.lower().endswith(s) for s in (".obj", ".stl", ".ply", ".off", ".glb", ".gltf")
    ):
        kind = spec.split(":", 1)[0]
        raise InputError(
            f"unknown primitive {kind!r} in {spec!r}; use cube:N or box:AxBxC, or a mesh file"
        )
    from dissect.solver.voxelize import voxelize_one

    model = voxelize_one(spec, resolution, up)
    src = model.source()
    src["resolution"] = resolution
    src["up"] = model.mesh.up.axis  # as given, or the one "auto" chose (src has up_auto then)
    return Shape(
        model.name, model.occupancy.astype(bool), src, list(model.mesh.warnings), model.mesh.up
    )
