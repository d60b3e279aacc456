"""What the commands share: the one-line usage error, the argument types and
the flags several commands take.

Every invalid value is reported on one line naming the flag or parameter and
the rule, with exit status 2, before anything is simulated or written.
"""
from __future__ import annotations

import argparse
import math
import os

__all__ = ["UsageError", "ROADS", "controller_help"]

ROADS = ("random", "bump", "sine", "file")


class UsageError(ValueError):
    """A command-line value that breaks a rule."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, no usage dump
        raise UsageError(f"{self.prog}: {message}")


def _positive_float(flag):
    def conv(text):
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{flag} = {text!r} is invalid: must be a number")
        if not (math.isfinite(v) and v > 0):
            raise argparse.ArgumentTypeError(f"{flag} = {text!r} is invalid: must be a finite number > 0")
        return v
    return conv


def _seed(text):
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--seed = {text!r} is invalid: must be an integer >= 0")
    if v < 0:
        raise argparse.ArgumentTypeError(f"--seed = {text!r} is invalid: must be an integer >= 0")
    return v


def _x0(text):
    parts = text.split(",")
    try:
        vals = tuple(float(p) for p in parts)
    except ValueError:
        vals = ()
    if len(vals) != 4 or not all(math.isfinite(v) for v in vals):
        raise argparse.ArgumentTypeError(
            f"--x0 = {text!r} is invalid: must be four finite numbers x1,x2,x3,x4")
    return vals


def _keyvalue(text):
    key, sep, value = text.partition("=")
    if not sep or not key.strip() or not value.strip():
        raise argparse.ArgumentTypeError(f"--set = {text!r} is invalid: must be KEY=VALUE")
    return key.strip(), value.strip()


def _batch_args(parser) -> None:
    """Where the runs of ``sweep`` and ``tune`` go, and their results folder."""
    parser.add_argument("--workers", type=int, metavar="N",
                        help="local worker processes (default: all cores)")
    parser.add_argument("--scheduler", metavar="ADDRESS",
                        help="Dask scheduler, e.g. tcp://10.0.0.5:8786 (needs ppfctl[dask])")
    parser.add_argument("--out", required=True, metavar="DIR")
    parser.add_argument("--no-progress", action="store_true")


def _check_scheduler(args) -> None:
    """``--scheduler`` needs Dask: say so before any run."""
    if args.scheduler:
        try:
            import distributed  # noqa: F401
        except ImportError:
            raise UsageError("--scheduler needs Dask: python -m pip install 'ppfctl[dask]'")


def _params_arg(parser) -> None:
    parser.add_argument("--params", default="paper", metavar="FILE",
                        help="controller parameters of the proposed controller: 'paper' "
                             "(the printed sets, default), a shipped preset ('tuned', "
                             "'tuned95': random road; 'tuned-bumpsine': bump and sine) or a "
                             "params.json of ppfctl tune; --set overrides it")


def _params(args) -> dict:
    """The overrides of ``--params`` (checked: a bad file is a one-line error)."""
    from ..params.presets import load_params

    try:
        return load_params(args.params)
    except ValueError as exc:
        raise UsageError(f"--params: {exc}") from None


def _controller_arg(text: str):
    """``--controller``: a registered name or ``module:attr`` (registered, so
    that a sweep's runs find it by name)."""
    from ..loop.registry import controller_names, load_controller, register_controller

    try:
        spec = load_controller(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    if spec.name not in controller_names():
        register_controller(spec)
    return spec


def _out_dir(path: str) -> str:
    """Create `path` if needed and check it is a writable folder, before any run."""
    if os.path.exists(path) and not os.path.isdir(path):
        raise UsageError(f"--out = {path!r} is invalid: it exists and is not a folder")
    try:
        os.makedirs(path, exist_ok=True)
    except OSError as exc:
        raise UsageError(f"--out = {path!r} is invalid: cannot create it ({exc.strerror})")
    if not os.access(path, os.W_OK):
        raise UsageError(f"--out = {path!r} is invalid: the folder is not writable")
    return path


def _check_file_folder(flag: str, path: str) -> None:
    """The folder of an output file `path` exists and is writable, before any run."""
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder) or not os.access(folder, os.W_OK):
        raise UsageError(f"{flag} = {path!r} is invalid: its folder is not a writable folder")


def _flagged(exc: ValueError, flags) -> UsageError:
    """`exc`'s message led by the flag (of ``(flag, start)`` pairs) whose value it names."""
    msg = str(exc)
    for flag, word in flags:
        if msg.startswith(word):
            return UsageError(f"{flag}: {msg}")
    return UsageError(msg)


def controller_help() -> str:
    """The help text of ``--controller``, naming the registered controllers."""
    from ..loop.registry import controller_names

    return ("a registered controller (" + ", ".join(controller_names()) + ") or a user's, "
            "module:attr naming a ControllerSpec, a control.StateSpace or (K, "
            "measurements); its parameters take --set controller.NAME=VALUE")
