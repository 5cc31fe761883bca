"""The formal model (section 4.3) on hand-built blocking graphs, one case per
requirement violating only that requirement. G[d, a, b]: b blocks a along d."""

import numpy as np

from dissect.core.grid import DIR_INDEX
from dissect.solver.design.formal_model import (
    ALL,
    options,
    requirement1,
    requirement2,
    requirement3,
)

X, MX, Y, MY, Z, MZ = (DIR_INDEX[n] for n in ("+x", "-x", "+y", "-y", "+z", "-z"))


def graph(n):
    return np.zeros((6, n + 1, n + 1), bool)


def block(G, a, b, d):
    """b blocks a along d (a voxel of a has its d-neighbour in b), hence a blocks b along -d."""
    G[d, a, b] = True
    G[d ^ 1, b, a] = True


def have(G, i, r):
    return {d for d in ALL if G[d, i, r]}


def test_requirement1_only():
    # P_1 (partner), P_2 (new, leaves along +x), R = 3
    G = graph(3)
    for d in (MX, Y, MY, Z):
        block(G, 2, 3, d)  # R blocks P_2 along -x, +y, -y, +z
    block(G, 1, 2, Y)  # P_2 blocks P_1 along +y (they touch)
    block(G, 1, 3, Y)  # R blocks P_1 along +y as well (so requirement 3 is quiet)
    dirs = {1: X, 2: X}  # same direction: requirement 2 is quiet
    r1 = requirement1(G, 2, 1, X, 3)
    assert r1 - have(G, 2, 3) == {MZ}
    assert requirement2(G, 2, 1, dirs, 3) <= have(G, 2, 3)
    assert requirement3(G, 2, dirs, 3, [1]) <= have(G, 2, 3)
    best = options(G, 2, dirs, 3)[0]
    assert best.missing == frozenset({MZ})


def test_requirement2_only():
    # P_1 (partner, +x), P_2 (elsewhere, leaves along +y), P_3 new (+x), R = 4
    G = graph(4)
    for d in (MX, MY, Z, MZ):
        block(G, 3, 4, d)  # R blocks P_3 along -x, -y, +z, -z
    block(G, 3, 1, Y)  # P_1 blocks P_3 along +y: requirement 1 is met
    dirs = {1: X, 2: Y, 3: X}
    # R blocks neither P_2 nor P_1 along d_3 = +x, so R must block P_3 along d_2 = +y
    assert (
        requirement1(G, 3, 1, X, 4) <= have(G, 3, 4) | {Y}
        and requirement1(G, 3, 1, X, 4) - have(G, 3, 4) == set()
    )
    assert requirement2(G, 3, 1, dirs, 4) == {Y}
    assert requirement3(G, 3, dirs, 4, [1]) <= have(G, 3, 4)
    part = [o for o in options(G, 3, dirs, 4) if o.partner == 1][0]
    assert part.missing == frozenset({Y})
    # once R blocks P_1 along +x the subset {P_3, P_1, P_2} cannot move along +x: quiet again
    block(G, 1, 4, X)
    assert requirement2(G, 3, 1, dirs, 4) == set()


def test_requirement3_only():
    # P_1 (partner, +x), P_2 new (+x), R = 3
    G = graph(3)
    for d in (MX, MY, Z, MZ):
        block(G, 2, 3, d)  # R blocks P_2 along -x, -y, +z, -z
    block(G, 2, 1, Y)  # P_1 blocks P_2 along +y: requirement 1 is met
    block(G, 1, 2, Y)  # and P_2 blocks P_1 along +y, where R does not
    dirs = {1: X, 2: X}
    assert requirement1(G, 2, 1, X, 3) - have(G, 2, 3) == set()
    assert requirement2(G, 2, 1, dirs, 3) == set()
    assert requirement3(G, 2, dirs, 3, [1]) - have(G, 2, 3) == {Y}
    part = [o for o in options(G, 2, dirs, 3) if o.partner == 1][0]
    assert part.missing == frozenset({Y})


def test_all_met_and_r_only():
    G = graph(2)
    for d in (MX, Y, MY, Z, MZ):
        block(G, 1, 2, d)  # R blocks P_1 in all five directions but +x
    opts = options(G, 1, {1: X}, 2)
    assert opts[0].partner == 0 and opts[0].missing == frozenset()
