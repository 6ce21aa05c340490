"""``python -m synthesis <command>``: the command line of the synthesis package.

Each command lives in its own module exposing ``add_parser(subparsers)`` and ``run(args)``;
this module only wires them together and turns user errors into one line and exit status 2. A
library error about one of its arguments (``ArgumentError``) is told in the command's terms: the
argument becomes the flag whose destination has its name, or the one a command's
``ARGUMENT_FLAGS`` gives where the names differ.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from synthesis import __version__
from synthesis.errors import ArgumentError, UsageError

# name -> module; a command is listed here when its implementation lands.
COMMANDS: dict[str, str] = {
    "record-corpus": "synthesis.commands.record_corpus",
    "build-aam": "synthesis.commands.build_aam",
    "reconstruction": "synthesis.commands.reconstruction",
    "track": "synthesis.commands.track",
    "import-recording": "synthesis.commands.import_recording",
    "import-corpus": "synthesis.commands.import_corpus",
    "train": "synthesis.commands.train",
    "build-voice": "synthesis.commands.build_voice",
    "say": "synthesis.commands.say",
}

EXIT_USAGE = 2


class OneLineParser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line naming the problem, not a usage dump."""

    def error(self, message: str):
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineParser(
        prog="python -m synthesis",
        description="Expressive visual text-to-speech with active appearance models.",
    )
    parser.add_argument("--version", action="version", version=f"synthesis {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=OneLineParser)
    for name, module_name in COMMANDS.items():
        module = importlib.import_module(module_name)
        module.add_parser(subparsers, name)
        command = subparsers.choices[name]
        command.set_defaults(argument_flags={**_flags(command), **getattr(module, "ARGUMENT_FLAGS", {})})
    return parser


def _flags(parser: argparse.ArgumentParser) -> dict[str, str]:
    """Destination -> how the command line names it: its longest option, or a positional's name."""
    out = {}
    for action in parser._actions:
        if action.option_strings:
            out[action.dest] = max(action.option_strings, key=len)
        elif action.dest != argparse.SUPPRESS:
            out[action.dest] = str(action.metavar or action.dest).upper()
    return out


def _message(error: UsageError, args: argparse.Namespace) -> str:
    if isinstance(error, ArgumentError):
        flag = getattr(args, "argument_flags", {}).get(error.argument)
        if flag is not None:
            return error.named(flag)
    return str(error)


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return EXIT_USAGE
    try:
        return int(args.run(args) or 0)
    except UsageError as error:
        print(f"python -m synthesis {args.command}: error: {_message(error, args)}", file=sys.stderr)
        return EXIT_USAGE
    except OSError as error:
        # A path that cannot be written or read (permissions, full disk): the user's to fix.
        where = f" {error.filename!r}" if error.filename else ""
        print(
            f"python -m synthesis {args.command}: error: {error.strerror or error}{where}: check the path "
            "and free space",
            file=sys.stderr,
        )
        return EXIT_USAGE
    except KeyboardInterrupt:
        print(f"python -m synthesis {args.command}: interrupted; nothing was written", file=sys.stderr)
        return 130
