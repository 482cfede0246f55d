"""``completion {bash,zsh,tcsh}``: print a shell completion script for the ``tr400`` command.

The script is generated from the command's own argparse parser by ``shtab`` (every subcommand,
its flags and their choices), so it never falls behind the commands; it costs nothing at run
time. Install, e.g. for bash::

    tr400 completion bash > ~/.local/share/bash-completion/completions/tr400

or ``eval "$(tr400 completion bash)"`` in ``~/.bashrc``; for zsh, write ``_tr400`` into a folder
on ``$fpath``. Arguments that name files complete as file names.
"""
from __future__ import annotations

SHELLS = ("bash", "zsh", "tcsh")


def register(sub) -> None:
    p = sub.add_parser("completion", help="print a shell completion script (bash, zsh, tcsh) for 'tr400'",
                       description=__doc__.split("\n\n")[0])
    p.add_argument("shell", choices=SHELLS, help="the shell to complete in")
    p.set_defaults(func=run)


def script(shell: str) -> str:
    """The completion script of ``tr400`` (the full parser) for ``shell``."""
    import shtab

    from trainer.cli import build_parser

    return shtab.complete(build_parser(), shell=shell)


def run(args) -> int:
    import sys

    sys.stdout.write(script(args.shell))
    return 0
