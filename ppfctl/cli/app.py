"""The ``ppfctl`` command: the parser of every command, and the dispatch to the
command's module (:mod:`ppfctl.cli.simulate`, ``sweep``, ``prove``, ``verify``,
``reproduce``, ``degrade``, ``tune`` and ``frontier``).

Every invalid value is reported on one line naming the flag or parameter and
the rule, with exit status 2, before anything is simulated or written.
``ppfctl prove`` exits with 0 when every claim is decided and with
:data:`~ppfctl.cli.prove.PROVE_UNDECIDED` (4) when a claim's check could not
decide it.
"""
from __future__ import annotations

import argparse
import sys
from typing import Sequence

from . import degrade, frontier, prove, reproduce, simulate, sweep, tune, verify
from .args import _Parser

__all__ = ["main", "build_parser"]

#: The commands, in the order of ``ppfctl --help``: each module adds its
#: parser and runs it.
COMMANDS = {"simulate": simulate, "sweep": sweep, "prove": prove, "verify": verify,
            "reproduce": reproduce, "degrade": degrade, "tune": tune, "frontier": frontier}


def build_parser() -> argparse.ArgumentParser:
    """The ``ppfctl`` argument parser (also used to document the CLI)."""
    p = _Parser(prog="ppfctl", description="Approximation-free control of nonlinear "
                "active suspensions with a bioinspired reference (Hu et al.).")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for command in COMMANDS.values():
        command.add_parser(sub)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``ppfctl`` console script."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        args.argv = None if argv is None else list(argv)
        return COMMANDS[args.command].run(args)
    except ValueError as exc:  # UsageError included
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        print(f"ppfctl: error: {msg}", file=sys.stderr)
        return 2
