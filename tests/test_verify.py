"""The checker, on puzzles with known answers (each answer was also checked by
hand against shared/tools/verify_puzzle.py; see docs/checker.md)."""

import json

import pytest

from dissect.core import puzzle as pz
from dissect.core import samples
from dissect.core.blocking import blocking_graphs, free_directions, interlocking_key
from dissect.core.verify import verify


def test_nested_cups_valid():
    rep = verify(samples.nested_cups())
    assert rep["valid"], rep["reasons"]
    for fr in rep["forms"]:
        assert (
            fr["generalized_interlocking"] and fr["sequence_valid"] and fr["greedy_disassemblable"]
        )
        assert fr["free_directions"]["1"] == [] and fr["free_directions"]["2"] == []
        assert fr["conventional_interlocking"] == {"interlocking": True, "key": 3}
    assert rep["piece_sizes"] == {"min": 18, "max": 136, "mean": 72.0}


def test_two_slabs_violate_14_pairs():
    rep = verify(samples.two_slabs())
    fr = rep["forms"][0]
    assert not rep["valid"] and not fr["generalized_interlocking"]
    assert len(fr["gi_violations"]) == 14
    bad = {tuple(v["directions"]) for v in fr["gi_violations"]}
    assert ("+z", "-z") not in bad and ("+x", "-x") in bad
    assert fr["free_directions"] == {
        "1": ["+x", "-x", "+y", "-y", "-z"],
        "2": ["+x", "-x", "+y", "-y", "+z"],
    }


def test_pair_moves_in_two_directions_per_piece_test_misses_it():
    g = samples.pair_moves_in_two_grid()
    p = samples.make_puzzle(g, samples.greedy_order(g), "pair")
    rep = verify(p)
    fr = rep["forms"][0]
    # every single piece is held in all but at most one direction ...
    assert all(len(v) <= 1 for v in fr["free_directions"].values())
    # ... yet the pair {2, 3} moves along +y and -z: not generalized interlocking
    assert not fr["generalized_interlocking"] and not rep["valid"]
    by_pair = {tuple(v["directions"]): v["free_subsets"] for v in fr["gi_violations"]}
    assert by_pair == {("+y", "-z"): [[2, 3]], ("-y", "+z"): [[1, 4]]}


def test_wrong_translation_breaks_dissection():
    d = samples.nested_cups().to_dict()
    d["pieces"][0]["placements"][1]["translation"][0] += 1
    rep = verify(pz.from_dict(d))
    assert not rep["dissection"] and not rep["valid"]
    assert "piece 1" in rep["errors"][0] and "placement differs" in rep["errors"][0]


def test_mirrored_rotation_is_rejected():
    d = samples.nested_cups().to_dict()
    d["pieces"][0]["placements"][0]["rotation"] = [[1, 0, 0], [0, 1, 0], [0, 0, -1]]
    with pytest.raises(pz.PuzzleFormatError, match="not a proper axis rotation"):
        pz.from_dict(d)


def test_disconnected_piece():
    g = samples.nested_cups_grid()
    g2 = g.copy()
    g2[0, 0, 0] = 1  # a stray voxel of the block in the outer cup's corner
    p = pz.from_label_grids([g2], ["cups"], disassembly=[samples.NESTED_CUPS_DISASSEMBLY])
    rep = verify(p)
    assert rep["forms"][0]["disconnected_pieces"] == [1]
    assert not rep["valid"]


def test_colliding_disassembly_order():
    g = samples.nested_cups_grid()
    p = pz.from_label_grids([g], ["cups"], disassembly=[[(1, "+z"), (3, "-x")]])
    rep = verify(p)
    fr = rep["forms"][0]
    assert not fr["sequence_valid"] and "piece 1 is blocked along +z" in fr["sequence_error"]
    assert fr["greedy_disassemblable"]  # another order exists
    assert not rep["valid"]


def test_incomplete_disassembly_list():
    g = samples.nested_cups_grid()
    p = pz.from_label_grids([g], ["cups"], disassembly=[[(3, "-x")]])
    fr = verify(p)["forms"][0]
    assert not fr["sequence_valid"] and "2 pieces are left" in fr["sequence_error"]


def test_appearance_counts():
    g = samples.nested_cups_grid()
    orig = g > 0
    g2 = g.copy()
    g2[0, 0, 0] = 0  # a deleted boundary voxel (corner of the outer cup)
    p = pz.from_label_grids(
        [g2], ["cups"], originals=[orig], disassembly=[samples.NESTED_CUPS_DISASSEMBLY]
    )
    fr = verify(p)["forms"][0]
    assert fr["deleted_boundary"] == 1 and fr["deleted_internal"] == 0 and fr["added"] == 0
    assert fr["boundary_voxels"] == 6**3 - 4**3
    assert fr["hole_ratio"] == pytest.approx(1 / 152)


def test_conventional_interlocking_key():
    # A 3-piece recursive interlocking: cups, where only the outer cup moves.
    G = blocking_graphs(samples.nested_cups_grid())
    assert interlocking_key(G, [1, 2, 3]) == 3
    # slabs of three: several pieces move, no single key
    G = blocking_graphs(samples.slabs_grid(3))
    assert interlocking_key(G, [1, 2, 3]) is None


def test_free_directions_match_definition():
    g = samples.blocks_grid(4)
    G = blocking_graphs(g)
    free = free_directions(G, list(range(1, 9)))
    # block 1 sits at the (-x, -y, -z) corner: free along -x, -y, -z
    assert free[1] == ["-x", "-y", "-z"]


def test_cli_verify_json_and_exit_codes(tmp_path, cli):
    good, bad = tmp_path / "good.json", tmp_path / "bad.json"
    pz.save(samples.nested_cups(), good)
    pz.save(samples.two_slabs(), bad)
    r = cli("verify", good, "--json")
    assert r.returncode == 0, r.stderr
    rep = json.loads(r.stdout)
    assert rep["valid"] and rep["forms"][0]["generalized_interlocking"]
    r = cli("verify", bad)
    assert r.returncode == 1 and "not generalized interlocking" in r.stdout
    r = cli("verify", tmp_path / "missing.json")
    assert r.returncode == 2 and "no such file" in r.stderr


def test_verify_accepts_full_length_disassembly():
    # listing the last piece too is accepted, as by the reference checker
    g = samples.nested_cups_grid()
    p = pz.from_label_grids([g], ["cups"], disassembly=[[(3, "-x"), (1, "+z"), (2, "+x")]])
    assert verify(p)["valid"]


def test_gi_is_invariant_under_rotation():
    for k in range(24):
        p = samples.make_puzzle(
            samples.nested_cups_grid(),
            samples.NESTED_CUPS_DISASSEMBLY,
            "c",
            forms=2,
            rotation_index=k,
        )
        assert verify(p)["valid"], k
    g = samples.pair_moves_in_two_grid()
    for k in (3, 11, 17):
        p = samples.make_puzzle(g, samples.greedy_order(g), "p", forms=2, rotation_index=k)
        rep = verify(p)
        assert [len(f["gi_violations"]) for f in rep["forms"]] == [2, 2]
