"""The puzzle model: exact round trip, atomic saves, one clear error per malformed field."""

import json
import os

import numpy as np
import pytest

from dissect.core import puzzle as pz
from dissect.core import samples


def _dict():
    return samples.nested_cups().to_dict()


def test_round_trip_is_byte_identical(tmp_path):
    p = samples.nested_cups()
    path = tmp_path / "p.json"
    pz.save(p, path)
    first = path.read_bytes()
    pz.save(pz.load(path), path)
    assert path.read_bytes() == first
    data = json.loads(first)
    assert data["format"] == "steady-dissection-puzzle" and data["version"] == 1
    f = data["forms"][0]
    assert len(f["labels"]) == np.prod(f["dims"])
    # flat grid in C order: index (x*ny + y)*nz + z
    nx, ny, nz = f["dims"]
    g = samples.nested_cups_grid()
    assert f["labels"][(2 * ny + 3) * nz + 4] == g[2, 3, 4]


def test_placements_reproduce_labels():
    p = samples.nested_cups()
    for piece in p.pieces:
        for k, form in enumerate(p.forms):
            placed = piece.placed(k)
            assert (form.labels[tuple(placed.T)] == piece.id).all()
            assert len(placed) == (form.labels == piece.id).sum()


def test_unknown_keys_survive(tmp_path):
    d = _dict()
    d["pieces"][0]["label"] = "A"
    d["forms"][0]["noticeability"] = [0.0] * len(d["forms"][0]["labels"])
    d["extension"] = {"x": 1}
    p = pz.from_dict(d)
    out = p.to_dict()
    assert out["pieces"][0]["label"] == "A" and out["extension"] == {"x": 1}
    assert "noticeability" in out["forms"][0]


def test_save_is_atomic_and_keeps_old_file_on_failure(tmp_path, monkeypatch):
    path = tmp_path / "p.json"
    pz.save(samples.nested_cups(), path)
    before = path.read_bytes()

    def boom(*a, **k):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", boom)
    with pytest.raises(OSError):
        pz.save(samples.two_slabs(), path)
    monkeypatch.undo()
    assert path.read_bytes() == before
    assert [f.name for f in tmp_path.iterdir()] == ["p.json"]  # no temp file left


def _mutations():
    def labels_short(d):
        d["forms"][0]["labels"] = d["forms"][0]["labels"][:-1]

    def mirrored(d):
        d["pieces"][0]["placements"][0]["rotation"] = [[-1, 0, 0], [0, 1, 0], [0, 0, 1]]

    def not_permutation(d):
        d["pieces"][0]["placements"][1]["rotation"] = [[1, 1, 0], [0, 1, 0], [0, 0, 1]]

    def unknown_label(d):
        d["forms"][1]["labels"][0] = 9

    def placements_count(d):
        d["pieces"][1]["placements"].pop()

    def wrong_format(d):
        d["format"] = "something-else"

    def wrong_version(d):
        d["version"] = 2

    def original_length(d):
        d["forms"][0]["original"] = d["forms"][0]["original"][:5]

    def bad_direction(d):
        d["forms"][0]["disassembly"][0]["direction"] = "up"

    def duplicate_id(d):
        d["pieces"][1]["id"] = d["pieces"][0]["id"]

    def negative_voxel(d):
        d["pieces"][0]["voxels"][0] = [-1, 0, 0]

    return [
        (labels_short, "forms[0].labels"),
        (mirrored, "pieces[0].placements[0].rotation"),
        (not_permutation, "pieces[0].placements[1].rotation"),
        (unknown_label, "forms[1].labels"),
        (placements_count, "pieces[1].placements"),
        (wrong_format, "format"),
        (wrong_version, "version"),
        (original_length, "forms[0].original"),
        (bad_direction, "forms[0].disassembly[0].direction"),
        (duplicate_id, "pieces[1].id"),
        (negative_voxel, "pieces[0].voxels"),
    ]


@pytest.mark.parametrize("mutate,field", _mutations(), ids=[m.__name__ for m, _ in _mutations()])
def test_malformed_names_the_field(mutate, field):
    d = _dict()
    mutate(d)
    with pytest.raises(pz.PuzzleFormatError) as exc:
        pz.from_dict(d)
    assert str(exc.value).startswith(field + ":"), str(exc.value)
    assert "\n" not in str(exc.value)


def test_not_json(tmp_path):
    path = tmp_path / "bad.json"
    path.write_text("{not json")
    with pytest.raises(pz.PuzzleFormatError, match="is not JSON"):
        pz.load(path)


@pytest.mark.parametrize(
    "content", ["{not json", '{"format": "steady-dissection-puzzle", "version": 7}']
)
def test_cli_exits_2_with_one_line(tmp_path, cli, content):
    path = tmp_path / "bad.json"
    path.write_text(content)
    r = cli("verify", path)
    assert r.returncode == 2
    assert r.stdout == ""
    assert len(r.stderr.strip().splitlines()) == 1, r.stderr
