"""Mesh files: binary STL (via trimesh) and multi-object 3MF.

The 3MF writer is by hand (about 40 lines of the 3MF core spec) because
trimesh's exporter stamps random UUIDs and the current time into the archive
and writes no colours: identical runs would give different files, and a
preview could not show the manual's piece colours. Here each object is named,
carries its piece colour as a base material, and the zip entries have a fixed
date, so the same pieces always give the same bytes.

Coordinates are millimetres, +z up.
"""

from __future__ import annotations

import io
import zipfile
from xml.sax.saxutils import escape, quoteattr

import numpy as np

from .solid import SolidMesh

_CONTENT_TYPES = (
    '<?xml version="1.0" encoding="UTF-8"?>\n'
    '<Types xmlns="http://schemas.openxmlformats.org/package/2006/content-types">'
    '<Default Extension="rels" ContentType="application/vnd.openxmlformats-package.relationships+xml"/>'
    '<Default Extension="model" ContentType="application/vnd.ms-package.3dmanufacturing-3dmodel+xml"/>'
    "</Types>\n"
)
_RELS = (
    '<?xml version="1.0" encoding="UTF-8"?>\n'
    '<Relationships xmlns="http://schemas.openxmlformats.org/package/2006/relationships">'
    '<Relationship Target="/3D/3dmodel.model" Id="rel0" '
    'Type="http://schemas.microsoft.com/3dmanufacturing/2013/01/3dmodel"/>'
    "</Relationships>\n"
)
_FIXED_DATE = (2000, 1, 1, 0, 0, 0)


def stl_bytes(mesh: SolidMesh) -> bytes:
    """Binary STL of the mesh (float32 vertices, as every slicer reads)."""
    import trimesh

    return trimesh.Trimesh(mesh.vertices, mesh.faces, process=False).export(file_type="stl")


def _num(values: np.ndarray) -> list[str]:
    # 5 decimals = 10 nm, far below any printer's resolution; no "-0" noise
    return [
        f"{v:.5f}".rstrip("0").rstrip(".") if v != 0 else "0" for v in np.round(values, 5).tolist()
    ]


def _mesh_xml(mesh: SolidMesh) -> str:
    coords = _num(mesh.vertices.ravel())
    parts = ["<mesh><vertices>"]
    parts += [
        f'<vertex x="{coords[i]}" y="{coords[i + 1]}" z="{coords[i + 2]}"/>'
        for i in range(0, len(coords), 3)
    ]
    parts.append("</vertices><triangles>")
    parts += [f'<triangle v1="{a}" v2="{b}" v3="{c}"/>' for a, b, c in mesh.faces.tolist()]
    parts.append("</triangles></mesh>")
    return "".join(parts)


def threemf_bytes(
    objects: list[tuple[str, SolidMesh, tuple[int, int, int]]], title: str = ""
) -> bytes:
    """A 3MF package with one named object (and build item) per
    (name, mesh, rgb colour) entry, meshes in their final coordinates."""
    out = [
        '<?xml version="1.0" encoding="UTF-8"?>\n'
        '<model unit="millimeter" xml:lang="en-US" '
        'xmlns="http://schemas.microsoft.com/3dmanufacturing/core/2015/02">'
    ]
    if title:
        out.append(f'<metadata name="Title">{escape(title)}</metadata>')
    out.append('<metadata name="Application">dissect</metadata><resources><basematerials id="1">')
    for name, _, rgb in objects:
        out.append(
            f'<base name={quoteattr(name)} displaycolor="#{rgb[0]:02X}{rgb[1]:02X}{rgb[2]:02X}FF"/>'
        )
    out.append("</basematerials>")
    for k, (name, mesh, _) in enumerate(objects):
        out.append(
            f'<object id="{k + 2}" type="model" name={quoteattr(name)} pid="1" pindex="{k}">'
        )
        out.append(_mesh_xml(mesh))
        out.append("</object>")
    out.append("</resources><build>")
    out += [f'<item objectid="{k + 2}"/>' for k in range(len(objects))]
    out.append("</build></model>\n")
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as z:
        for arcname, text in (
            ("[Content_Types].xml", _CONTENT_TYPES),
            ("_rels/.rels", _RELS),
            ("3D/3dmodel.model", "".join(out)),
        ):
            info = zipfile.ZipInfo(arcname, date_time=_FIXED_DATE)
            info.compress_type = zipfile.ZIP_DEFLATED
            z.writestr(info, text.encode("utf-8"))
    return buf.getvalue()


def read_3mf_objects(path) -> dict[str, SolidMesh]:
    """Named meshes of a 3MF written by `threemf_bytes` (for checks and tests)."""
    from lxml import etree

    with zipfile.ZipFile(path) as z:
        root = etree.fromstring(z.read("3D/3dmodel.model"))
    ns = {"m": "http://schemas.microsoft.com/3dmanufacturing/core/2015/02"}
    out = {}
    for obj in root.iterfind("m:resources/m:object", ns):
        verts = np.array(
            [
                [float(v.get(a)) for a in "xyz"]
                for v in obj.iterfind("m:mesh/m:vertices/m:vertex", ns)
            ]
        )
        tris = np.array(
            [
                [int(t.get(a)) for a in ("v1", "v2", "v3")]
                for t in obj.iterfind("m:mesh/m:triangles/m:triangle", ns)
            ],
            dtype=np.int64,
        )
        out[obj.get("name")] = SolidMesh(verts, tris)
    return out
