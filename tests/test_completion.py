"""``tr400 completion SHELL`` prints a completion script made from the parser itself: bash
accepts it, it names every subcommand, and bash completes with it as the parser says."""
import re
import shutil
import subprocess

import pytest

from trainer.cli import build_parser, main


def _subparsers(parser):
    return next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")


@pytest.fixture(scope="module")
def bash_script(tmp_path_factory):
    import contextlib
    import io

    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert main(["completion", "bash"]) == 0
    path = tmp_path_factory.mktemp("completion") / "tr400.bash"
    path.write_text(out.getvalue())
    return path


def _complete(script, *words, cwd=None):
    """COMPREPLY of the script's function for the command line ``tr400 words…`` (last word being typed)."""
    import shlex

    line = " ".join(["tr400", *words])
    cmd = (f"source {shlex.quote(str(script))}; COMP_WORDS=(tr400 {' '.join(shlex.quote(w) for w in words)}); "
           f"COMP_CWORD={len(words)}; COMP_LINE={shlex.quote(line)}; COMP_POINT={len(line)}; _shtab_tr400; "
           'printf "%s\\n" "${COMPREPLY[@]}"')
    out = subprocess.run(["bash", "-c", cmd], capture_output=True, text=True, check=True, timeout=30,
                         cwd=cwd).stdout
    return set(out.split())


@pytest.mark.skipif(shutil.which("bash") is None, reason="needs bash")
def test_bash_accepts_the_script_and_it_names_every_subcommand(bash_script):
    subprocess.run(["bash", "-n", str(bash_script)], check=True, timeout=30)
    commands = set(_subparsers(build_parser()).choices)
    listed = re.search(r"^_shtab_tr400_subparsers=\((.*)\)$", bash_script.read_text(), re.M).group(1).split()
    assert set(listed) == commands and "record" in commands


@pytest.mark.skipif(shutil.which("bash") is None, reason="needs bash")
def test_bash_completes_commands_flags_and_choices_as_the_parser_has_them(bash_script):
    sub = _subparsers(build_parser()).choices
    assert _complete(bash_script, "rec") == {c for c in sub if c.startswith("rec")}
    fmt = next(a for a in sub["export"]._actions if "--format" in a.option_strings)
    assert _complete(bash_script, "export", "prog.motion.json", "--format", "") == set(fmt.choices)
    record_flags = {s for a in sub["record"]._actions for s in a.option_strings if s.startswith("--m")}
    assert _complete(bash_script, "record", "--m") == record_flags and "--mcap" in record_flags


@pytest.mark.skipif(shutil.which("bash") is None, reason="needs bash")
def test_bash_completes_file_names_where_a_command_takes_a_file(bash_script, tmp_path):
    (tmp_path / "run.mcap").write_bytes(b"")
    (tmp_path / "runs").mkdir()
    assert _complete(bash_script, "mcap-info", "ru", cwd=tmp_path) == {"run.mcap", "runs"}
    assert _complete(bash_script, "record", "--mcap", "run.", cwd=tmp_path) == {"run.mcap"}
    assert _complete(bash_script, "demo", "--out-dir", "ru", cwd=tmp_path) == {"runs"}


def test_zsh_script_names_every_subcommand_and_a_bad_shell_is_refused(capsys):
    assert main(["completion", "zsh"]) == 0
    text = capsys.readouterr().out
    assert text.startswith("#compdef tr400")
    assert all(re.search(rf"\b{re.escape(c)}\b", text) for c in _subparsers(build_parser()).choices)
    if shutil.which("zsh"):
        subprocess.run(["zsh", "-n"], input=text, text=True, check=True, timeout=30)
    with pytest.raises(SystemExit) as e:
        main(["completion", "fish"])
    assert e.value.code == 2
    assert "invalid choice: 'fish'" in capsys.readouterr().err
