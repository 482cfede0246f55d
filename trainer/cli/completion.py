"""``completion {bash,zsh,tcsh}``: print a shell completion script for the ``tr400`` command.

The script is generated from the command's own argparse parser by ``shtab`` (every subcommand,
its flags and their choices), so it never falls behind the commands; it costs nothing at run
time. Install, e.g. for bash::

    tr400 completion bash > ~/.local/share/bash-completion/completions/tr400

or ``eval "$(tr400 completion bash)"`` in ``~/.bashrc``; for zsh, write ``_tr400`` into a folder
on ``$fpath``. Arguments that name files complete as file names (positionals without choices,
flags whose metavar says FILE, JSON, PNG, PATH, … ; DIR as folders): :func:`_mark_files` tells
shtab so from the parsers as they are, without a change to each command's module.
"""
from __future__ import annotations

import argparse

SHELLS = ("bash", "zsh", "tcsh")
#: metavars of flags that take a file name (or a prefix of one)
_FILE_METAVARS = {"FILE", "JSON", "PNG", "PATH", "PREFIX", "JOURNAL", "SUITE"}


def register(sub) -> None:
    p = sub.add_parser("completion", help="print a shell completion script (bash, zsh, tcsh) for 'tr400'",
                       description=__doc__.split("\n\n")[0])
    p.add_argument("shell", choices=SHELLS, help="the shell to complete in")
    p.set_defaults(func=run)


def _mark_files(parser: argparse.ArgumentParser) -> None:
    """Set shtab's ``complete`` on the arguments (of ``parser`` and its subcommands) that name
    files or folders."""
    import shtab

    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                _mark_files(sub)
        elif action.choices is None and action.nargs != 0 and action.dest != "help":
            mv = str(action.metavar or "")
            if mv == "DIR":
                action.complete = shtab.DIRECTORY
            elif not action.option_strings or mv in _FILE_METAVARS or "FILE" in mv or mv.endswith(".json"):
                action.complete = shtab.FILE


def script(shell: str) -> str:
    """The completion script of ``tr400`` (the full parser) for ``shell``."""
    import shtab

    from trainer.cli import build_parser

    parser = build_parser()
    _mark_files(parser)
    return shtab.complete(parser, shell=shell)


def run(args) -> int:
    import sys

    sys.stdout.write(script(args.shell))
    return 0
