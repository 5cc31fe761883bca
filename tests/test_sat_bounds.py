"""The cardinality encodings of dissect.solver.sat against brute force."""

import itertools

import numpy as np
from pysat.solvers import Solver

from dissect.solver.sat import SOLVER, change_bound, unary_count


def _models(n):
    for bits in itertools.product([False, True], repeat=n):
        yield bits, [i + 1 if b else -(i + 1) for i, b in enumerate(bits)]


def test_unary_count_outputs_follow_the_count_both_ways():
    rng = np.random.default_rng(0)
    for _ in range(30):
        n = int(rng.integers(1, 6))
        size = int(rng.integers(1, 6))
        lits = [
            (int(v), int(w)) for v, w in zip(rng.integers(1, n + 1, size), rng.integers(1, 4, size))
        ]
        cap = int(rng.integers(1, 10))
        out, up, top = unary_count(lits, cap, n, up=True, down=False)
        out_d, down, _ = unary_count(lits, cap, n, up=False, down=True)
        assert len(out) == min(cap, sum(w for _, w in lits)) and top >= n
        for bits, assume in _models(n):
            count = sum(w * bits[v - 1] for v, w in lits)
            for k, o in enumerate(out, start=1):
                with Solver(name=SOLVER, bootstrap_with=up) as s:  # a count forces its outputs
                    assert s.solve(assumptions=assume + [-o]) == (count < k)
            for k, o in enumerate(out_d, start=1):
                with Solver(name=SOLVER, bootstrap_with=down) as s:  # an output forces its count
                    assert s.solve(assumptions=assume + [o]) == (count >= k)


def test_change_bound_is_gains_minus_losses_at_most_delta_with_a_cap():
    rng = np.random.default_rng(1)
    for _ in range(120):
        ng, nl = int(rng.integers(0, 5)), int(rng.integers(0, 5))
        wg, wl = rng.integers(1, 4, size=ng), rng.integers(1, 4, size=nl)
        gains = [(i + 1, int(wg[i])) for i in range(ng)]
        losses = [(ng + i + 1, int(wl[i])) for i in range(nl)]
        delta, cap = int(rng.integers(-3, 4)), int(rng.integers(1, 7))
        act = ng + nl + 1
        clauses, top = change_bound(gains, losses, delta, cap, act, act)
        assert top >= act and all(-act in c for c in clauses)
        with Solver(name=SOLVER, bootstrap_with=clauses) as s:
            for bits, assume in _models(ng + nl):
                g = sum(int(wg[i]) for i in range(ng) if bits[i])
                lo = sum(int(wl[i]) for i in range(nl) if bits[ng + i])
                want = g - lo <= delta and g <= max(cap, delta, 0)
                assert s.solve(assumptions=assume + [act]) == want
                assert s.solve(assumptions=assume + [-act])  # off: no constraint
