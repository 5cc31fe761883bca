"""The `dissect` command: one entry point, one subcommand per stage (the top layer; nothing imports
it).

Each subcommand is a module here, `cmd_<name>`, that defines NAME, HELP,
`configure(parser)` and `run(args) -> int`, and optionally FLAGS (library
parameter -> option, for parameters no option's `dest` names). Those modules
import only the standard library at import time, so `dissect --help` stays
fast; the heavy libraries load inside `run`.

This layer is the only one that knows option names. The library names its
parameters in backticks in error messages (`time_limit_s`); `speak_flags`
turns each into the option that sets it (--time-limit), found from the
parser: an option's `dest` is the library parameter it sets.

Exit statuses: 0 success, 1 the run failed or the result is invalid,
2 bad input (one line on stderr naming the problem).
"""

import argparse
import importlib
import re
import sys
import warnings

from dissect import __version__
from dissect.core.errors import DissectError

# (module path) in the order `dissect --help` lists them. Data flows one way:
# voxelize/design (solver) -> fab -> sim -> manual; `verify` checks any puzzle.
COMMANDS = [
    "dissect.cli.cmd_voxelize",
    "dissect.cli.cmd_design",
    "dissect.cli.cmd_interlock",
    "dissect.cli.cmd_verify",
    "dissect.cli.cmd_count",
    "dissect.cli.cmd_fab",
    "dissect.cli.cmd_export",
    "dissect.cli.cmd_printers",
    "dissect.cli.cmd_sim",
    "dissect.cli.cmd_manual",
    "dissect.cli.cmd_build",
    "dissect.cli.cmd_batch",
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
        p = sub.add_parser(
            mod.NAME,
            help=mod.HELP,
            description=getattr(mod, "DESCRIPTION", mod.HELP),
            formatter_class=HelpFormatter,
        )
        mod.configure(p)
        p.set_defaults(_run=mod.run, _flags=dict(option_names(p), **getattr(mod, "FLAGS", {})))
    return parser


def option_names(parser: argparse.ArgumentParser) -> dict[str, str]:
    """{dest: its longest option string} for every option of `parser`."""
    return {
        a.dest: max(a.option_strings, key=len)
        for a in parser._actions
        if a.option_strings and a.dest != "help"
    }


def speak_flags(message: str, flags: dict[str, str]) -> str:
    """A library message with each `parameter` replaced by its option in
    `flags`; parameters without an option keep their backticked name."""
    return re.sub(r"`(\w+)`", lambda m: flags.get(m.group(1), m.group(0)), message)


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
        sys.stderr.write(f"dissect {args.command}: error: {speak_flags(str(exc), args._flags)}\n")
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
