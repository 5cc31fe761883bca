"""The puzzle a downstream command (verify, fab, sim, manual) works on: its
argument and reading it.

fab, sim and manual refuse a puzzle the checker rejects, with its first
reason (exit 2), so that no print job, steadiness verdict or manual is made
for a puzzle that cannot be assembled; `--no-verify` lets them go on anyway.
The CLI layer (the message names the option); the library stages do not verify.
"""

HELP = "puzzle file (or a directory holding puzzle.json)"


def add_puzzle_input(p, help: str = HELP, optional: bool = False, no_verify: bool = True) -> None:
    """The PUZZLE.json argument (`optional`: it may be left out, None) and,
    with `no_verify`, --no-verify. Call it after the command's own options:
    --no-verify is listed last."""
    from .options import positional

    positional(p, "puzzle", "puzzle file name", help, "PUZZLE.json", "?" if optional else None)
    if no_verify:
        p.add_argument(
            "--no-verify",
            action="store_true",
            help="go on with a puzzle that `dissect verify` rejects (default: refuse it, exit 2)",
        )


def load_checked(path, verify: bool = True):
    """The puzzle at `path` (dissect.core.puzzle.load); InputError with the
    checker's first reason when it is invalid, unless verify is False."""
    from dissect.core.errors import InputError
    from dissect.core.puzzle import load
    from dissect.core.verify import verify as check

    puzzle = load(path)
    if verify:
        rep = check(puzzle)
        if not rep["valid"]:
            more = len(rep["reasons"]) - 1
            raise InputError(
                f"{path} is not a valid puzzle: {rep['reasons'][0]}"
                + (
                    f" (and {more} more reason{'s' if more > 1 else ''}: `dissect verify`)"
                    if more
                    else ""
                )
                + "; --no-verify goes on anyway"
            )
    return puzzle
