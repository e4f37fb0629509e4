"""``skijump replay``: not built yet (see the open issues)."""

from __future__ import annotations

import argparse

HELP = "(not built yet)"
DESCRIPTION = HELP


def add_arguments(parser: argparse.ArgumentParser) -> None:
    pass


def execute(args: argparse.Namespace) -> int:
    raise NotImplementedError("skijump replay is not built yet")
