"""Deterministic, compact-but-readable JSON.

Nested dicts are indented one key per line; lists of scalars (flat voxel grids,
coordinates, matrices rows) stay on one line so that a 30^3 grid is one line,
not 27,000. The output depends only on the data, so identical inputs give
byte-identical files (a requirement of `--seed`).
"""

import json
import math

import numpy as np


def _plain(obj):
    """Convert numpy scalars/arrays and tuples to plain JSON types."""
    if isinstance(obj, dict):
        return {str(k): _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _plain(obj.tolist())
    if isinstance(obj, (np.bool_,)):
        return bool(obj)
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.floating):
        return float(obj)
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def _is_flat(lst):
    return all(not isinstance(v, (dict, list)) for v in lst)


def _is_matrix(lst):
    return all(isinstance(v, list) and _is_flat(v) for v in lst) and len(lst) <= 4


def _fmt(obj, indent, level):
    pad = " " * (indent * level)
    inner = " " * (indent * (level + 1))
    if isinstance(obj, dict):
        if not obj:
            return "{}"
        items = [f"{inner}{json.dumps(k)}: {_fmt(v, indent, level + 1)}" for k, v in obj.items()]
        return "{\n" + ",\n".join(items) + "\n" + pad + "}"
    if isinstance(obj, list):
        if _is_flat(obj) or _is_matrix(obj):
            return json.dumps(obj, separators=(", ", ": ") if len(obj) <= 16 else (",", ":"))
        if all(isinstance(v, list) and _is_flat(v) for v in obj):
            # a list of small tuples (voxel coordinates): one line
            return json.dumps(obj, separators=(",", ":"))
        items = [f"{inner}{_fmt(v, indent, level + 1)}" for v in obj]
        return "[\n" + ",\n".join(items) + "\n" + pad + "]"
    return json.dumps(obj)


def dumps(obj, indent: int = 1) -> str:
    """Serialise `obj` (dicts, lists, numpy values) to deterministic JSON text."""
    return _fmt(_plain(obj), indent, 0) + "\n"
