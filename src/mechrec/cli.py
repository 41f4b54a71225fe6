"""The ``mechrec`` command line: a thin layer over the library.

Each command is one module in :mod:`mechrec.commands` with a docstring (its help),
``configure(parser)`` and ``run(args) -> int``. Only the chosen command's module is
imported, so start-up stays fast. Errors from bad input (:class:`InputError`, or an
unreadable file) become one line on stderr and exit status 2, never a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys

from mechrec import __version__, commands
from mechrec.errors import InputError


def command_names() -> list[str]:
    return sorted(m.name for m in pkgutil.iter_modules(commands.__path__) if not m.name.startswith("_"))


def _module(name: str):
    return importlib.import_module(f"mechrec.commands.{name}")


def _summary(module) -> str:
    return (module.__doc__ or "").strip().splitlines()[0] if module.__doc__ else ""


LIMITS = ("Limits (checked before any work; beyond them exit 2): mechanisms of 1 to 64 joints and at most 128 "
          "bodies, coordinates within ±1e6 px, JSON files up to 32 MB, images up to 80 megapixels with one side at "
          "most 16 times the other, seeds 0 to 2**32-1. Exit status: 0 done, 1 nothing feasible, 2 bad input.")


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2, like every other bad input
        one_line = message.replace("\r", "\\r").replace("\n", "\\n")  # an argument may hold a line break
        self.exit(2, f"{self.prog}: error: {one_line}\n")


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The parser; with ``only``, just that command's module is imported."""
    parser = _Parser(prog="mechrec", description="Recognize planar linkages in images and make them move.",
                     epilog=LIMITS)
    parser.add_argument("--version", action="version", version=f"mechrec {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name in command_names():
        if only is not None and name != only:
            sub.add_parser(name)
            continue
        module = _module(name)
        p = sub.add_parser(name, help=_summary(module), description=(module.__doc__ or "").strip(),
                           formatter_class=argparse.RawDescriptionHelpFormatter)
        module.configure(p)
        p.set_defaults(_run=module.run)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    names = command_names()
    chosen = next((a for a in argv if not a.startswith("-")), None)
    parser = build_parser(chosen if chosen in names else None)
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, --version, or a usage error already reported in one line
        return exc.code if isinstance(exc.code, int) else 2
    if not getattr(args, "_run", None):
        parser.print_help()
        print(f"mechrec: error: give a command: {', '.join(names)}", file=sys.stderr)
        return 2
    try:
        return int(args._run(args) or 0)
    except InputError as exc:
        print(f"mechrec: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:  # an operating-system refusal no check could foresee: one line too
        if isinstance(exc, BrokenPipeError):
            return 0
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"mechrec: error: {where}{' '.join((exc.strerror or str(exc)).split()).lower()}", file=sys.stderr)
        return 2
    except MemoryError:
        print("mechrec: error: out of memory; the input is too large for this machine", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("mechrec: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    raise SystemExit(main())
