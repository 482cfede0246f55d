"""``film``: the coat a program paints on the panel (or an executed program's against it): figures, PNG map."""
from __future__ import annotations

import os

from trainer.cli._options import add_common, config_from_args, reporting


def register(sub) -> None:
    p = sub.add_parser("film", help="the coat a program paints on the panel, or an executed program's against it")
    p.add_argument("program", help="the program (*.motion.json, or a CSV with a spray column)")
    p.add_argument("--executed", default=None, metavar="EXEC.motion.json",
                   help="an executed program (playback --out): measure its coat against the program's")
    p.add_argument("--frame", default=None, metavar="dx,dy,dz,rx,ry,rz",
                   help="where the work piece was for --executed: the panel moved by this frame B "
                        "(m, degrees; default the executed file's own base frame, which playback writes)")
    p.add_argument("--png", default=None, metavar="FILE", help="draw the map(s) here, colour bar in µm")
    p.add_argument("--force", action="store_true", help="replace existing --png / --report files")
    add_common(p)
    p.set_defaults(func=run)


def _check_outputs(args) -> None:
    from trainer.errors import ConfigError

    inputs = [os.path.realpath(x) for x in (args.program, args.executed) if x]
    for flag, path in (("--png", args.png), ("--report", args.report)):
        if not path:
            continue
        if os.path.realpath(path) in inputs:
            raise ConfigError(f"{flag} {path}: is one of the inputs; name another file")
        if os.path.isdir(path):
            raise ConfigError(f"{flag} {path}: is a folder, name a file")
        if os.path.exists(path) and not args.force:
            raise ConfigError(f"{flag} {path}: exists (use --force to replace it)")


def run(args) -> int:
    _check_outputs(args)  # before the report context: a refused --report must not be written either
    with reporting(args) as report:
        report["program"] = args.program
        return _run(args, report)


def _run(args, report: dict) -> int:
    from trainer.files.motion_file import load_operator_file
    from trainer.paint.coat import film_difference, film_figures, program_coat
    from trainer.paint.report import film_line, gun_for

    cfg = config_from_args(args)
    program = load_operator_file(args.program)
    params = gun_for(program, cfg.paint)
    ref = program_coat(program, params)
    if args.executed is None:
        if args.frame is not None:
            from trainer.errors import ConfigError

            raise ConfigError("--frame: only with --executed (it says where the panel was for the executed run)")
        report.update(film_figures(ref))
        coats, titles = [ref], [f"coat of {os.path.basename(args.program)}"]
    else:
        from trainer.playback import frame_from_flag

        executed = load_operator_file(args.executed)
        B = frame_from_flag(args.frame) if args.frame is not None else None
        exe = program_coat(executed, params, work_frame=B)
        report["executed"] = args.executed
        report.update(film_figures(exe, ref))
        report["spray_assumed"] = ref.spray_assumed or exe.spray_assumed
        report.update(film_difference(exe, ref))
        coats, titles = [ref, exe], ["program", f"executed ({os.path.basename(args.executed)})"]
    print(f"{args.program}: {ref.grid.shape[1]} x {ref.grid.shape[0]} cells of {params.cell * 1e3:g} mm")
    print(film_line(report))
    if args.png:
        from trainer.paint.figure import coat_png

        coat_png(args.png, coats, titles, difference=args.executed is not None)
        report["png"] = args.png
        print(f"  map written to {args.png}")
    return 0
