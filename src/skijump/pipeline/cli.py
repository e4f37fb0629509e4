"""The ``skijump`` command: one entry point, a subcommand per job.

``main(argv=None) -> int`` so tests call it directly. Exit codes: 0 success,
1 a session (or problem file) was refused or some sessions in a batch failed,
2 a usage error. A :class:`~skijump.errors.SessionError` is caught here, once,
and printed as its one-line message without a traceback.
"""

from __future__ import annotations

import argparse
import logging
import sys
from collections.abc import Sequence

from skijump import __version__
from skijump.errors import SessionError
from skijump.pipeline.commands import batch, check, optimize, replay, run

__all__ = ["main", "build_parser"]

#: Subcommand modules: each has ``HELP``, ``DESCRIPTION``, ``add_arguments(parser)``
#: and ``execute(args) -> int``.
COMMANDS = {
    "run": run,
    "batch": batch,
    "check": check,
    "optimize": optimize,
    "replay": replay,
}


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="skijump",
        description=(
            "Optimal ski-jump take-off from a filmed jump and the take-off table's force "
            "plate (Guan, Li & Yu 1991), replayed filmed-vs-optimal in Rerun."
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="Run 'skijump COMMAND --help' for what each command reads and writes.",
    )
    parser.add_argument("--version", action="version", version=f"skijump {__version__}")
    parser.add_argument("-v", "--verbose", action="store_true", help="log progress details")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name, module in COMMANDS.items():
        cmd = sub.add_parser(name, help=module.HELP, description=module.DESCRIPTION,
                             formatter_class=argparse.RawDescriptionHelpFormatter)
        module.add_arguments(cmd)
        cmd.set_defaults(execute=module.execute)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exit_:  # argparse: --help (0) or a usage error (2)
        return int(exit_.code or 0)
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING,
                        format="%(levelname)s %(name)s: %(message)s")
    try:
        return int(args.execute(args))
    except SessionError as error:
        print(f"skijump {args.command}: error: {error}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("skijump: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
