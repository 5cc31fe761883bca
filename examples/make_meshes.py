"""Procedural example meshes (made here, free to use without restriction).

    python examples/make_meshes.py      # writes examples/*.stl

- lblock.stl:  a 40 mm cube with a 40 x 40 x 20 mm slab at its foot (an L)
- box.stl:     a 40 x 40 x 60 mm box (the same volume)
- brick_a.stl: a 60 x 40 x 40 mm brick (the same volume)
"""

from pathlib import Path

import trimesh

HERE = Path(__file__).resolve().parent


def box(size, at=(0, 0, 0)):
    m = trimesh.creation.box(size)
    m.apply_translation([a + s / 2 for a, s in zip(at, size)])
    return m


def union(*parts):
    return trimesh.boolean.union(list(parts), engine="manifold")


def meshes():
    return {
        "lblock": union(box((40, 40, 40)), box((40, 40, 20), (40, 0, 0))),
        "box": box((40, 40, 60)),
        "brick_a": box((60, 40, 40)),
    }


def main():
    for name, m in meshes().items():
        m.export(HERE / f"{name}.stl")
        print(f"examples/{name}.stl: {len(m.faces)} triangles, volume {m.volume:.0f} mm^3")


if __name__ == "__main__":
    main()
