"""``film``: the coat a program paints on the panel (or an executed program's against it): figures, PNG map."""
from __future__ import annotations

import os

from trainer.cli._options import add_common, check_args_outputs, config_from_args, reporting


def register(sub) -> None:
    p = sub.add_parser("film", help="the coat a program paints on the panel, or an executed program's against it")
    p.add_argument("program", help="the program (*.motion.json, or a CSV with a spray column)")
    p.add_argument("--executed", default=None, metavar="EXEC.motion.json",
                   help="an executed program (playback --out): measure its coat against the program's")
    p.add_argument("--frame", default=None, metavar="dx,dy,dz,rx,ry,rz",
                   help="where the work piece was for --executed: the panel moved by this frame B "
                        "(m, degrees; default the executed file's own base frame, which playback writes)")
    p.add_argument("--png", default=None, metavar="FILE", help="draw the map(s) here, colour bar in µm")
    add_common(p)
    p.set_defaults(func=run)


def run(args) -> int:
    from trainer.files.outputs import Output

    check_args_outputs(args, [Output("--png", args.png, image=True)],
                       [("program", args.program), ("executed program", args.executed)])
    with reporting(args) as report:
        report["program"] = args.program
        return _run(args, report)


def _run(args, report: dict) -> int:
    from trainer.files.motion_file import load_operator_file
    from trainer.paint.coat import film_difference, film_figures, painted_threshold, program_coat
    from trainer.paint.report import film_line, gun_for

    B = None
    if args.frame is not None:  # before any work: a bad or misplaced --frame is refused at once
        if args.executed is None:
            from trainer.errors import ConfigError

            raise ConfigError("--frame: only with --executed (it says where the panel was for the executed run)")
        from trainer.playback import frame_from_flag

        B = frame_from_flag(args.frame)
    cfg = config_from_args(args)
    program = load_operator_file(args.program, "program file")
    params = gun_for(program, cfg.paint)
    ref = program_coat(program, params)
    if args.executed is None:
        report.update(film_figures(ref))
        coats, titles = [ref], [f"coat of {os.path.basename(args.program)}"]
    else:
        executed = load_operator_file(args.executed, "executed program file")
        exe = program_coat(executed, params, work_frame=B)
        report["executed"] = args.executed
        threshold = painted_threshold(ref)  # one median of the reference for both
        report.update(film_figures(exe, ref, threshold))
        report["spray_assumed"] = ref.spray_assumed or exe.spray_assumed
        report.update(film_difference(exe, ref, threshold))
        coats, titles = [ref, exe], ["program", f"executed ({os.path.basename(args.executed)})"]
    print(f"{args.program}: {ref.grid.shape[1]} x {ref.grid.shape[0]} cells of {params.cell * 1e3:g} mm")
    print(film_line(report))
    if args.png:
        from trainer.paint.figure import coat_png

        coat_png(args.png, coats, titles, difference=args.executed is not None)
        report["png"] = args.png
        print(f"  map written to {args.png}")
    return 0
