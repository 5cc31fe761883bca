"""The checker behind `dissect verify` (shared/puzzle-format.md, four rules).

1. dissection: every piece placed by its placement equals its labelled voxels
   in every form, and every piece appears in every form;
2. pieces are solid: each piece is one face-connected set of voxels;
3. generalized interlocking of every form (exact graph test, see blocking.py);
4. assemblable: each form's disassembly list removes pieces to infinity.
Also reported: free subsets per violating direction pair, per-piece free
directions, conventional and recursive interlocking, greedy removal order,
piece sizes and appearance changes against `original`.
"""

import numpy as np

from .blocking import (
    blocking_graphs,
    free_directions,
    gi_violations,
    greedy_disassembly,
    interlocking_key,
    removable,
)
from .grid import DIR_INDEX, is_connected
from .planar import boundary_of, directions, is_planar, pairs
from .puzzle import Puzzle


def _placement_errors(puzzle: Puzzle) -> list[str]:
    errors = []
    for p in puzzle.pieces:
        for k, form in enumerate(puzzle.forms):
            placed = p.placed(k)
            dims = np.array(form.dims)
            inside = np.all((placed >= 0) & (placed < dims), axis=1)
            want = np.argwhere(form.labels == p.id)
            got = placed[inside]
            w = set(map(tuple, want.tolist()))
            g = set(map(tuple, got.tolist()))
            extra = len(g - w) + int((~inside).sum())
            missing = len(w - g)
            if extra or missing:
                errors.append(
                    f"piece {p.id} in form {form.name!r}: placement differs from labels "
                    f"({extra} extra, {missing} missing voxels)"
                )
    return errors


def _appearance(form, planar: bool = False) -> dict:
    if form.original is None:
        return {}
    orig = form.original
    final = form.labels > 0
    bnd = boundary_of(orig, planar)
    inner = orig & ~bnd
    out = {
        "original_voxels": int(orig.sum()),
        "final_voxels": int(final.sum()),
        "boundary_voxels": int(bnd.sum()),
        "deleted_boundary": int((bnd & ~final).sum()),
        "deleted_internal": int((inner & ~final).sum()),
        "added": int((final & ~orig).sum()),
    }
    out["hole_ratio"] = out["deleted_boundary"] / max(1, out["boundary_voxels"])
    return out


def _sequence(form, present: list[int], planar: bool = False) -> tuple[bool, str | None]:
    left = list(present)
    for j, step in enumerate(form.disassembly):
        if planar and DIR_INDEX[step.direction] not in directions(True):
            return (
                False,
                f"step {j + 1}: a planar piece moves along +-x or +-y, not {step.direction}",
            )
        if step.piece not in left:
            return False, f"step {j + 1}: piece {step.piece} is not in the assembly"
        if not removable(form.labels, step.piece, DIR_INDEX[step.direction], left):
            return False, f"step {j + 1}: piece {step.piece} is blocked along {step.direction}"
        left.remove(step.piece)
    if len(left) > 1:
        return False, f"{len(left)} pieces are left after the disassembly list (at most 1 may be)"
    return True, None


def check_form(form, ids: list[int], planar: bool = False) -> dict:
    """The rules of one form; `planar`: a planar puzzle's (shared/puzzle-format.md):
    four directions, their 6 pairs, the in-plane boundary."""
    labels = form.labels
    dirs = directions(planar)
    present = sorted(set(np.unique(labels).tolist()) - {0})
    out = {
        "name": form.name,
        "dims": list(form.dims),
        "pieces_present": len(present),
        "missing_pieces": sorted(set(ids) - set(present)),
    }
    out["disconnected_pieces"] = [p for p in present if not is_connected(labels == p)]
    G = blocking_graphs(labels, max(ids))
    viol = gi_violations(G, present, pairs(planar))
    out["generalized_interlocking"] = not viol
    out["gi_violations"] = viol
    free = free_directions(G, present, dirs)
    out["free_directions"] = {str(k): v for k, v in free.items()}
    out["movable_pieces"] = {str(k): v for k, v in free.items() if v}
    key = interlocking_key(G, present, dirs)
    out["conventional_interlocking"] = {"interlocking": key is not None, "key": key}
    out["recursive_interlocking"] = _recursive(form, G, present, dirs)
    ok, err = _sequence(form, present, planar)
    out["sequence_valid"] = ok
    if err:
        out["sequence_error"] = err
    order = greedy_disassembly(labels, present, dirs)
    out["greedy_disassemblable"] = order is not None
    out["greedy_order"] = [{"piece": p, "direction": d} for p, d in order] if order else None
    out.update(_appearance(form, planar))
    return out


def _recursive(form, G: np.ndarray, present: list[int], dirs=range(6)) -> dict:
    """Recursive interlocking (Song et al. 2012) along the form's disassembly
    list: every intermediate assembly of three or more pieces is interlocking
    with the piece removed next as its single key. The blocking graphs of a
    sub-assembly are the full graphs restricted to its pieces."""
    left = list(present)
    for j, step in enumerate(form.disassembly):
        if len(left) < 3:
            break
        key = interlocking_key(G, left, dirs)
        if key != step.piece:
            return {
                "interlocking": False,
                "failed_step": j + 1,
                "reason": f"with {len(left)} pieces left the key is {key}, not piece {step.piece}",
            }
        if step.piece not in left:
            return {"interlocking": False, "failed_step": j + 1, "reason": "piece not present"}
        left.remove(step.piece)
    return {"interlocking": len(form.disassembly) >= len(present) - 1}


def verify(puzzle: Puzzle) -> dict:
    """Check every rule; returns the report (see `dissect verify --json`)."""
    ids = puzzle.ids
    sizes = [p.size for p in puzzle.pieces]
    rep = {
        "valid": False,
        "reasons": [],
        "pieces": len(ids),
        "piece_sizes": {"min": min(sizes), "max": max(sizes), "mean": float(np.mean(sizes))},
    }
    errors = _placement_errors(puzzle)
    rep["dissection"] = not errors
    rep["errors"] = errors
    planar = is_planar(puzzle)
    rep["motion"] = "planar" if planar else "spatial"
    rep["forms"] = [check_form(f, ids, planar) for f in puzzle.forms]
    reasons = list(errors)
    for fr in rep["forms"]:
        n = fr["name"]
        if fr["missing_pieces"]:
            reasons.append(f"form {n!r}: pieces {fr['missing_pieces']} are missing")
        if fr["disconnected_pieces"]:
            reasons.append(f"form {n!r}: pieces {fr['disconnected_pieces']} are not face-connected")
        for v in fr["gi_violations"]:
            reasons.append(
                f"form {n!r}: not generalized interlocking: pieces {v['free_subset']} "
                f"can move along both {v['directions'][0]} and {v['directions'][1]}"
            )
        if not fr["sequence_valid"]:
            reasons.append(f"form {n!r}: disassembly list invalid: {fr['sequence_error']}")
        if not fr["greedy_disassemblable"]:
            reasons.append(f"form {n!r}: no single-piece removal order exists")
    rep["reasons"] = reasons
    rep["valid"] = not reasons
    return rep


def summary_lines(rep: dict) -> list[str]:
    lines = []
    for fr in rep["forms"]:
        app = ""
        if "boundary_voxels" in fr:
            app = (
                f" holes={fr['deleted_boundary']}/{fr['boundary_voxels']} "
                f"({100 * fr['hole_ratio']:.1f}%) internal_deleted={fr['deleted_internal']} "
                f"added={fr['added']}"
            )
        ci = fr["conventional_interlocking"]
        lines.append(
            f"form {fr['name']}: generalized_interlocking={fr['generalized_interlocking']} "
            f"({len(fr['gi_violations'])} violating direction pairs) "
            f"conventional={'key ' + str(ci['key']) if ci['interlocking'] else False} "
            f"sequence={fr['sequence_valid']} greedy={fr['greedy_disassemblable']}{app}"
        )
    s = rep["piece_sizes"]
    lines.append(
        f"pieces={rep['pieces']} sizes min={s['min']} max={s['max']} mean={s['mean']:.1f} "
        f"dissection={rep['dissection']} valid={rep['valid']}"
    )
    return lines
