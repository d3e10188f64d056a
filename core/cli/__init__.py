"""The ``diphorm`` command line.

Each command lives in its own module of this package with a ``register(subparsers, common)``
function that adds its parser and sets ``run`` to a function ``run(args) -> CommandResult``.
All commands accept ``--json`` (print the summary as one JSON object on stdout) and ``--quiet``
(no progress on stderr). A :class:`~diphorm.core.errors.DiphormError` ends the command with a
one-line message and exit status 2; with ``--json`` the same message is also printed as
``{"error": …}`` on stdout.
"""

from __future__ import annotations

import argparse
import importlib
import json
import sys
import time
from dataclasses import dataclass, field

from ..errors import DiphormError

__all__ = ["main", "CommandResult", "Progress"]

#: Command modules, in the order ``diphorm --help`` lists them.
COMMAND_MODULES = (
    "dic",
    "stabilise",
    "camera",
    "surface",
    "sample",
    "ingest",
    "rate",
    "select",
    "quality",
    "run",
    "compare",
    "store",
)

#: The module that registers each command: ``diphorm COMMAND`` imports only that one
#: (tests/test_cli.py checks this against what the modules register).
COMMAND_MODULE_OF = {
    "dic": "dic", "stabilise": "stabilise", "calibrate": "camera", "camera": "camera",
    "undistort": "camera", "depthmap": "surface", "project": "surface", "icp": "surface",
    "sample": "sample", "ingest": "ingest", "rate": "rate", "select": "select",
    "quality": "quality", "run": "run", "evaluate": "run", "export": "run",
    "compare": "compare", "store": "store",
}


@dataclass
class CommandResult:
    """What a command returns: a JSON-able summary and the text a person reads."""

    summary: dict
    text: str = ""
    extra: dict = field(default_factory=dict)


class Progress:
    """A progress callback for core functions: ``progress(percent)`` → a line on stderr."""

    def __init__(self, label: str, quiet: bool = False):
        self.label = label
        self.quiet = quiet or not sys.stderr.isatty()
        self._last = -1

    def __call__(self, percent: float) -> None:
        p = int(percent)
        if self.quiet or p == self._last:
            return
        self._last = p
        end = "\n" if p >= 100 else ""
        sys.stderr.write(f"\r{self.label}: {p:3d}%" + end)
        sys.stderr.flush()


def _json_default(o):
    import numpy as np

    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    return str(o)


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The parser of every command, or of the command ``only`` alone (its module is then the
    only one imported: a command pays for no other's imports)."""
    parser = argparse.ArgumentParser(
        prog="diphorm",
        description="DIPHORM: dense 3D displacement maps of landslides from fixed cameras.",
    )
    from .. import __version__

    parser.add_argument("--version", action="version", version=f"diphorm {__version__}")
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    common.add_argument("--quiet", action="store_true", help="no progress on stderr")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name in COMMAND_MODULES if only is None else (only,):
        module = importlib.import_module(f"{__name__}.{name}")
        module.register(sub, common)
    return parser


def main(argv=None) -> int:
    """Entry point of the ``diphorm`` console script; returns the exit status."""
    argv = sys.argv[1:] if argv is None else list(argv)
    # The command is the first word that is not an option (the top level has no option with
    # a value); with none, or an unknown one, every command is registered (help, errors).
    word = next((a for a in argv if not a.startswith("-")), None)
    module = COMMAND_MODULE_OF.get(word)
    parser = build_parser(module if module in COMMAND_MODULES else None)
    args = parser.parse_args(argv)
    t0 = time.perf_counter()
    try:
        result = args.run(args)
    except DiphormError as exc:
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        if getattr(args, "json", False):
            print(json.dumps({"error": msg, "type": type(exc).__name__}))
        print(f"diphorm {args.command}: error: {msg}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"diphorm {args.command}: interrupted", file=sys.stderr)
        return 130
    summary = dict(result.summary)
    summary.setdefault("seconds", round(time.perf_counter() - t0, 3))
    if args.json:
        print(json.dumps(summary, default=_json_default))
    elif result.text:
        print(result.text)
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
