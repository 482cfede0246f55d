"""Entry point of tr400-trainer.

``python main.py`` with no arguments opens the desktop application (``ui``);
``python main.py SUBCOMMAND ...`` runs the headless engine (``trainer.cli``).
The split lives here, at the top, so that ``trainer`` never imports ``ui``.
"""
import sys


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if not argv:
        try:
            from ui.app import run
        except ImportError as exc:  # Qt missing or no display support
            print(f"tr400: cannot start the desktop application: {exc}", file=sys.stderr)
            print("tr400: run 'python main.py --help' for the headless commands", file=sys.stderr)
            return 1
        return run()
    if argv[0] == "regress" and "--gui-offscreen" in argv:
        _register_regress_gui()
    try:
        from trainer.cli import main as cli_main
    except KeyboardInterrupt:  # Ctrl-C while the engine is still importing
        return 130
    return cli_main(argv)


def _register_regress_gui() -> None:
    """``regress --gui-offscreen``: hand the engine the application's runner (ui/regress_gui.py)."""
    from trainer.studies.regress import hooks

    def gui_runner(*args, **kw):
        from ui.regress_gui import run

        return run(*args, **kw)

    hooks.register_gui_runner(gui_runner)


if __name__ == "__main__":
    sys.exit(main())
