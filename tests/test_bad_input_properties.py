"""Property-based tests for issue 18 (hypothesis): malformed or invalid
puzzle.json documents and out-of-range option values, for every command, run
in-process through `dissect.cli.main`: exit status 2 (verify: 1 for a
well-formed invalid puzzle), one line on stderr, no traceback, nothing
written or changed under -o. Small max_examples and a fixed seed keep it to
about a minute. Needs hypothesis (the dev extra: `make sync`)."""

import copy
import json
import math

import pytest

pytest.importorskip(
    "hypothesis", reason="the property tests need hypothesis (the dev extra: make sync)"
)

from hypothesis import HealthCheck, assume, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from dissect.core.puzzle import PuzzleFormatError, from_dict  # noqa: E402
from dissect.core.verify import verify  # noqa: E402
from tests.test_bad_input import BOX, LBLOCK, assert_refused, make_work, run, tree  # noqa: E402


@pytest.fixture(scope="module")
def work(tmp_path_factory):
    return make_work(tmp_path_factory.mktemp("bad"))


FAST = settings(
    max_examples=40,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)


json_values = st.recursive(
    st.none()
    | st.booleans()
    | st.integers(-3, 300)
    | st.floats(allow_nan=False, width=32)
    | st.text(max_size=4),
    lambda c: st.lists(c, max_size=3) | st.dictionaries(st.text(max_size=4), c, max_size=3),
    max_leaves=6,
)


@st.composite
def mutated(draw, base):
    """The valid puzzle with 1-3 values replaced by arbitrary JSON or removed;
    each at the end of a random walk from the top (so top-level keys are hit
    as often as label cells)."""
    doc = copy.deepcopy(base)
    for _ in range(draw(st.integers(1, 3))):
        node, key = None, None
        cur = doc
        while isinstance(cur, (dict, list)) and len(cur) and (node is None or draw(st.booleans())):
            keys = sorted(cur) if isinstance(cur, dict) else range(len(cur))
            node, key = cur, draw(st.sampled_from(list(keys)))
            cur = cur[key]
        if node is None:
            return draw(json_values)
        if draw(st.integers(0, 3)) == 0:
            del node[key]
        else:
            node[key] = draw(json_values)
    return doc


@st.composite
def documents(draw, base):
    """Bytes of a puzzle.json that is malformed or describes an invalid puzzle."""
    kind = draw(st.sampled_from(["mutated", "mutated", "mutated", "json", "truncated", "bytes"]))
    if kind == "mutated":
        return json.dumps(draw(mutated(base))).encode()
    if kind == "json":
        return json.dumps(draw(json_values)).encode()
    if kind == "truncated":
        text = json.dumps(base).encode()
        return text[: draw(st.integers(0, len(text) - 1))]
    return draw(st.binary(max_size=40))


def well_formed_valid(data: bytes):
    """None if the document is malformed, else whether the puzzle is valid."""
    try:
        puzzle = from_dict(json.loads(data.decode("utf-8")))
    except (ValueError, UnicodeDecodeError, PuzzleFormatError):
        return None
    return verify(puzzle)["valid"]


@FAST
@given(data=st.data())
def test_malformed_or_invalid_puzzles_are_refused_by_every_command(work, data):
    """verify: 2 for a malformed file, 1 for an invalid puzzle; fab, sim and
    manual: 2 either way, one line, the earlier output under -o untouched."""
    doc = data.draw(documents(work["doc"]))
    state = well_formed_valid(doc)
    assume(state is not True)
    path = work["dir"] / "case.json"
    path.write_bytes(doc)
    out = work["out"]
    code, stdout, err = run("verify", path)
    if state is None:
        assert code == 2 and len(err.splitlines()) == 1 and "Traceback" not in err, err
    else:
        assert code == 1 and err == "" and "invalid:" in stdout
    for argv in (
        ["fab", path, "--printer", "prusa-mk4", "--no-gcode", "--quiet", "-o", out],
        ["sim", path, "--quiet", "-o", out],
        ["manual", path, "-q", "-o", out],
    ):
        before = tree(out.parent)
        assert_refused(*run(*argv), before, tree(out.parent))


def _int(lo=None, hi=None):
    def ok(t):
        try:
            v = int(t.strip())
        except ValueError:
            return False
        return (lo is None or v >= lo) and (hi is None or v <= hi)

    return ok


def _num(lo=None, hi=None, lo_open=False):
    def ok(t):
        try:
            v = float(t.strip())
        except ValueError:
            return False
        return (
            math.isfinite(v)
            and (lo is None or v > lo or (v == lo and not lo_open))
            and (hi is None or v <= hi)
        )

    return ok


def _axis(t):
    return t.strip().lower() in ("x", "y", "z", "-x", "-y", "-z", "+x", "+y", "+z")


# command -> (its inputs without the option under test, {option: is this value valid?})
MESHES = [LBLOCK, BOX]
SOLVER = {
    "--pieces": _int(2),
    "--resolution": _int(4, 64),
    "--seed": _int(0, 2**63 - 1),
    "--time-limit": _num(0, lo_open=True),
    "--voxel-size": _num(0, 1000, lo_open=True),
}
OPTIONS = {
    "voxelize": (lambda w: [LBLOCK, "-o", w["out"]], {"--resolution": _int(4, 64), "--up": _axis}),
    "design": (
        lambda w: [*MESHES, "--pieces", 3, "-o", w["out"]],
        dict(SOLVER, **{"--up-a": _axis, "--up-b": _axis}),
    ),
    "build": (
        lambda w: [*MESHES, "--pieces", 3, "--printer", "prusa-mk4", "-o", w["out"]],
        dict(SOLVER, **{"--clearance": _num(0)}),
    ),
    "interlock": (
        lambda w: ["cube:3", "--pieces", 2, "-o", w["out"]],
        dict(SOLVER, **{"--up": _axis}),
    ),
    "verify": (lambda w: [w["puzzle"]], {"--max-reasons": _int(0)}),
    "fab": (
        lambda w: [w["puzzle"], "--printer", "prusa-mk4", "-o", w["out"]],
        {
            "--voxel-size": _num(0, 1000, lo_open=True),
            "--clearance": _num(0),
            "--label-depth": _num(0, lo_open=True),
        },
    ),
    "sim": (
        lambda w: [w["puzzle"], "--quiet", "-o", w["out"]],
        {
            "--friction": _num(0, 2),
            "--drop-height": _num(0, 10, lo_open=True),
            "--drops": _int(1, 200),
            "--voxel-size": _num(0, 1000, lo_open=True),
            "--seed": _int(0, 2**63 - 1),
            "--shake-hz": _num(0, 50, lo_open=True),
            "--density": _num(0, 25, lo_open=True),
            "--time-step": _num(0, 0.002, lo_open=True),
            "--tolerance": _num(0, lo_open=True),
        },
    ),
    "manual": (lambda w: [w["puzzle"], "-q", "-o", w["out"]], {"--image-width": _int(300, 4000)}),
}
CASES = [(c, o) for c, (_, opts) in OPTIONS.items() for o in opts]

values = st.one_of(
    st.integers(-(10**20), 10**20).map(str),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.sampled_from(
        [
            "nan",
            "inf",
            "-inf",
            "NaN",
            "",
            " ",
            "1e309",
            "-0",
            "0x10",
            "one",
            "1,5",
            "w",
            "1e-400",
            "9" * 30,
            "-1",
            "0",
            "65",
            "3",
        ]
    ),
    st.text(max_size=6),
)


@pytest.mark.parametrize("command, option", CASES)
@settings(
    max_examples=8,
    deadline=None,
    derandomize=True,
    suppress_health_check=[
        HealthCheck.too_slow,
        HealthCheck.filter_too_much,
        HealthCheck.function_scoped_fixture,
    ],
)
@given(value=values)
def test_bad_option_values_stop_before_any_work(work, command, option, value):
    inputs, opts = OPTIONS[command]
    assume(not opts[option](value))
    before = tree(work["out"].parent)
    code, out, err = run(command, *inputs(work), f"{option}={value}")
    assert_refused(code, out, err, before, tree(work["out"].parent))
    assert option in err or "argument" in err
