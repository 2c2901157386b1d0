"""``python -m training <command> [options]``: one entry point for every command
(``training.commands``); ``python -m training --help`` lists them."""

from __future__ import annotations

import importlib
import sys

from training.commands import COMMANDS, find


def listing() -> str:
    """The usage line and one line per command."""
    width = max(len(c.name) for c in COMMANDS) + 2
    lines = [
        "usage: python -m training <command> [options]",
        "",
        "Each command's options: python -m training <command> --help.",
        "python -m training.<command> [options] runs the same command.",
        "",
        "commands:",
        *(f"  {c.name:<{width}}{c.summary}" for c in COMMANDS),
    ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else list(argv)
    if args and args[0] in ("-h", "--help", "help"):
        print(listing())
        return 0
    if not args:
        print(listing(), file=sys.stderr)
        return 2
    command = find(args[0])
    if command is None:
        print(f"python -m training: unknown command {args[0]!r}\n\n{listing()}", file=sys.stderr)
        return 2
    # The command's own parser reads the rest, exactly as under its module name.
    return importlib.import_module(command.module).main(args[1:])


if __name__ == "__main__":
    sys.exit(main())
