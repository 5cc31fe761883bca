"""The `dissect` command: one entry point, one subcommand per stage.

Each subcommand lives in the package that implements it, in a module that
defines NAME, HELP, `configure(parser)` and `run(args) -> int`. Those modules
import only the standard library at import time, so `dissect --help` stays
fast; the heavy libraries load inside `run`.

Exit statuses: 0 success, 1 the run failed or the result is invalid,
2 bad input (one line on stderr naming the problem).
"""
import argparse
import importlib
import sys
import warnings

from . import __version__
from .errors import DissectError

# (module path) in the order `dissect --help` lists them. Data flows one way:
# voxelize/design (solver) -> fab -> sim -> manual; `verify` checks any puzzle.
COMMANDS = [
    "solver.cmd_voxelize",
    "solver.cmd_design",
    "solver.cmd_interlock",
    "solver.cmd_verify",
    "fab.cmd_fab",
    "fab.cmd_printers",
    "sim.cmd_sim",
    "fab.manual.cmd_manual",
    "dissect.cmd_build",
]


def _load(path):
    """Import a subcommand module; a stage that is not installed yet (its
    module does not exist) is simply not offered."""
    try:
        return importlib.import_module(path)
    except ModuleNotFoundError as exc:
        if exc.name and path.startswith(exc.name):
            return None
        raise


class HelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """Appends "(default: X)" to an option's help, except when there is
    nothing to say (no default, a flag that is off, a required option)."""

    def _get_help_string(self, action):
        if action.default in (None, False, argparse.SUPPRESS) or action.required:
            return action.help
        return super()._get_help_string(action)


class OneLineParser(argparse.ArgumentParser):
    """argparse, but a usage error is one line and exit status 2."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineParser(
        prog="dissect",
        description="Design steady 3D dissection puzzles from two meshes and prepare them "
                    "for 3D printing (Tang et al., CGF 2019).",
        formatter_class=HelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"dissect {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=OneLineParser)
    for path in COMMANDS:
        mod = _load(path)
        if mod is None:
            continue
        p = sub.add_parser(mod.NAME, help=mod.HELP, description=getattr(mod, "DESCRIPTION", mod.HELP),
                           formatter_class=HelpFormatter)
        mod.configure(p)
        p.set_defaults(_run=mod.run)
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "_run", None):
        parser.print_help()
        return 2
    try:
        with warnings.catch_warnings():
            # numpy's divide/overflow warnings on degenerate input say nothing
            # to a user; what matters is checked and reported as one line
            warnings.simplefilter("ignore", RuntimeWarning)
            return int(args._run(args) or 0)
    except DissectError as exc:
        sys.stderr.write(f"dissect {args.command}: error: {exc}\n")
        return exc.exit_code
    except KeyboardInterrupt:
        sys.stderr.write(f"dissect {args.command}: interrupted; no partial output was written\n")
        return 130
    except BrokenPipeError:
        return 1
    except OSError as exc:
        # a file the system refused that no check foresaw: one line, exit 2
        where = f"{exc.filename}: " if exc.filename else ""
        sys.stderr.write(f"dissect {args.command}: error: {where}{exc.strerror or exc}\n")
        return 2


def entry() -> None:  # console_scripts target
    sys.exit(main())


if __name__ == "__main__":
    entry()
