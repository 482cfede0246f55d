"""``step``: the step experiment of Appendix A4.2 for one servo under a controller preset."""
from __future__ import annotations

from trainer.cli._options import add_common, add_preset, check_args_outputs, check_duration, config_from_args, maybe_report


def register(sub) -> None:
    p = sub.add_parser("step", help="step response of one servo to a tool-marker step (Appendix A4.2)")
    p.add_argument("--servo", type=int, default=3, help="servo 1..5 (default 3)")
    p.add_argument("--size-mm", type=float, default=10.0, help="step of the tool marker in mm (default 10)")
    add_preset(p)
    p.add_argument("--duration", type=float, default=1.0, help="simulated seconds (default 1)")
    p.add_argument("--plot", metavar="PNG", help="draw the response to this PNG file")
    add_common(p)
    p.set_defaults(func=run)


def run(args) -> int:
    from trainer.studies.step import plot_steps, run_step

    from trainer.files.outputs import Output

    check_args_outputs(args, [Output("--plot", args.plot, image=True)])
    cfg = config_from_args(args)
    check_duration(args.duration, cfg=cfg)
    res = run_step(cfg, servo=args.servo, size=args.size_mm * 1e-3, preset=cfg.control.preset,
                   duration=args.duration)
    f = res.figures

    def fmt(v, scale=1.0, unit=""):
        return "—" if v is None else f"{v * scale:.1f}{unit}"

    print(f"step of {abs(res.size_m) * 1e3:.1f} mm, servo {res.servo}, preset {res.preset}, "
          f"{res.t[-1] if len(res.t) else 0:.2f} s simulated")
    print(f"  rise time (10-90 %) : {fmt(f['rise_time_s'], 1e3, ' ms')}")
    print(f"  overshoot           : {fmt(f['overshoot'], 100, ' %')}")
    print(f"  settling (±5 %)     : {fmt(f['settling_time_s'], 1e3, ' ms')}")
    print(f"  oscillation         : {fmt(f['oscillation_rad_s'], 1, ' rad/s')}")
    print(f"  peak pressure       : {fmt(f['peak_pressure_pa'], 1e-5, ' bar')} (supply {cfg.hydraulics.ps / 1e5:.0f} bar)")
    print(f"  final value         : {fmt(f['final_value'], 100, ' % of the step')}")
    if res.stopped:
        print(f"  {res.stopped}")
    if args.plot:
        plot_steps([res], args.plot)
        print(f"plot written to {args.plot}")
    maybe_report(args, res.report())
    return 0
