"""A minimal output check for the flags of issue 22 (``--mcap``, ``export --out``, ``urdf --out``,
``import --out``) until the shared output policy of ``trainer.cli._options`` covers them: an
existing file is kept unless ``--force``, an input is never written over, a folder is refused."""
from __future__ import annotations

import os

from trainer.errors import ConfigError


def add_force(parser) -> None:
    """``--force`` on ``parser`` unless it has one already."""
    if "--force" not in parser._option_string_actions:
        parser.add_argument("--force", action="store_true", help="replace output files that exist")


def check_output(path, flag: str, force: bool = False, inputs=()) -> None:
    """Raise :class:`ConfigError` (one line naming ``flag``) if ``path`` may not be written."""
    if path is None:
        return
    if path == "-":
        return
    if os.path.isdir(path):
        raise ConfigError(f"{flag} {path}: is a folder, name a file")
    for src in inputs:
        if src and os.path.exists(src) and os.path.exists(path) and os.path.samefile(src, path):
            raise ConfigError(f"{flag} {path}: is an input of this command; not written over")
    if os.path.exists(path) and not force:
        raise ConfigError(f"{flag} {path}: exists; not overwritten (use --force, or name another file)")
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise ConfigError(f"{flag} {path}: folder {folder} does not exist")


def check_outputs(args, outputs: dict, inputs=()) -> None:
    """Check several outputs of one command (``{flag: path}``), and that no two are the same file."""
    seen = {}
    for flag, path in outputs.items():
        check_output(path, flag, getattr(args, "force", False), inputs)
        if path and path != "-":
            key = os.path.abspath(path)
            if key in seen:
                raise ConfigError(f"{flag} {path}: also given to {seen[key]}")
            seen[key] = flag
