"""``sweep-speed``: the highest operator speed at which tracking holds, by bisection."""
from __future__ import annotations

from trainer.cli._options import add_common, add_preset, check_args_outputs, check_duration, config_from_args, maybe_report


def register(sub) -> None:
    p = sub.add_parser("sweep-speed", help="find the highest operator speed at which tracking holds (bisection)")
    add_preset(p)
    p.add_argument("--operator", default="line", help="zigzag, circle, figure8 or line (default line)")
    p.add_argument("--duration", type=float, default=None, help="simulated seconds per run (default: whole motion)")
    p.add_argument("--tol", type=float, default=0.05, help="relative tolerance of the bisection (default 0.05)")
    add_common(p)
    p.set_defaults(func=run)


def run(args) -> int:
    from trainer.errors import ConfigError
    from trainer.studies.speed_limit import highest_speed

    check_args_outputs(args, [])
    check_duration(args.duration)
    cfg = config_from_args(args)
    if not 0 < args.tol < 1:
        raise ConfigError(f"--tol must be in (0, 1), got {args.tol}")
    try:
        v, points = highest_speed(cfg, args.operator, args.duration, rel_tol=args.tol)
    except ValueError as exc:
        raise ConfigError(str(exc)) from None
    for pt in points:
        dev = "-" if pt.max_radial_deviation_m is None else f"{pt.max_radial_deviation_m * 1e3:6.2f} mm"
        print(f"  {pt.speed_mps:8.4f} m/s  {'holds' if pt.held else 'lost '}  max radial {dev}"
              + ("" if pt.held else f"  ({pt.stop_reason})"))
    print(f"preset {cfg.control.preset}: tracking holds up to {v:.4f} m/s on '{args.operator}'")
    maybe_report(args, {"preset": cfg.control.preset, "operator": args.operator, "max_speed_mps": v,
                        "points": [pt.__dict__ for pt in points]})
    return 0
