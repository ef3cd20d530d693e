"""The ``nicol-drake`` command: one module per subcommand, each with ``add_parser(subparsers)``
and ``run(args) -> int`` (they parse arguments, call the library and print); what they share is
in :mod:`.common`. :func:`main` maps errors to exit codes: 0 done, 1 a failure of the work (a
plan not found, a bug: one line, the traceback with ``-v``), 2 bad input (a one-line message
naming the option, file or field)."""

from __future__ import annotations

import argparse
import logging
import os
import sys

from ..errors import NicolDrakeError
from . import demo, distill, evaluate, generate_data, plan, pretrain_encoder, queries, scene, show, simulate, train

#: The subcommands, in the order of ``--help``.
COMMANDS = (scene, queries, demo, show, generate_data, pretrain_encoder, distill, train, plan, evaluate, simulate)
DESCRIPTION = "The ``nicol-drake`` command: subcommands parse arguments, call the library and print."


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="nicol-drake", description=DESCRIPTION)
    parser.add_argument("-v", "--verbose", action="store_true", help="log at INFO level")
    sub = parser.add_subparsers(dest="command", required=True)
    for command in COMMANDS:
        command.add_parser(sub)
    return parser


def _printable(exc) -> str:
    """The message, with what a terminal cannot print (lone surrogates from bad input) escaped."""
    return str(exc).encode("utf-8", "backslashreplace").decode("utf-8")


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    args.argv = list(sys.argv[1:] if argv is None else argv)
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING,
                        format="%(levelname)s %(name)s: %(message)s")
    # Drake's own INFO lines (context allocation, "Meshcat listening" although nothing listens
    # for a static HTML file) only with -v
    if not args.verbose:  # a filter, since pydrake sets the logger's level when it is imported
        logging.getLogger("drake").addFilter(lambda record: record.levelno >= logging.WARNING)
    for dest, value in vars(args).items():  # no path or value on a command line holds a NUL byte
        if dest != "argv" and any(isinstance(v, str) and "\x00" in v
                                  for v in (value if isinstance(value, (list, tuple)) else [value])):
            print(f"nicol-drake {args.command}: error: --{dest.replace('_', '-')}: contains a NUL byte",
                  file=sys.stderr)
            return 2
    try:
        return args.func(args)
    except argparse.ArgumentTypeError as exc:
        parser.error(str(exc))
    except (NicolDrakeError, FileNotFoundError, IsADirectoryError, NotADirectoryError, PermissionError) as exc:
        print(f"nicol-drake {args.command}: error: {_printable(exc)}", file=sys.stderr)
        return 2
    except Exception as exc:  # a bug, not bad input: one line, the traceback with -v
        if args.verbose:
            raise
        print(f"nicol-drake {args.command}: unexpected error {type(exc).__name__}: {_printable(exc)} "
              f"(run with -v for the traceback)", file=sys.stderr)
        return 1


def entry_point() -> None:
    """The console script: ``main``, then a fast exit when OMPL was loaded (its nanobind
    bindings print pages of harmless "leaked type" warnings at interpreter shutdown)."""
    code = main()
    if "ompl" in sys.modules:
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)
    sys.exit(code)


__all__ = ["COMMANDS", "build_parser", "entry_point", "main"]
