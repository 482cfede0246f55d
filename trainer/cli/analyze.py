"""``analyze FIGURE``: one of the dissertation's control-analysis figures, drawn from this project's models."""
from __future__ import annotations

from trainer.cli._options import add_common, check_args_outputs, config_from_args, maybe_report

FIGURES = ("5.3", "5.4", "6.3", "6.4", "6.5", "8.1", "8.2", "8.3", "8.4")


def register(sub) -> None:
    p = sub.add_parser("analyze", help="Bode/Nyquist/pole-zero figures of Sections 5, 6.3, 8 from the models",
                       description="Draw figure 5.3, 5.4 (1-DOF servo h(s), error transfer N(s)), 6.3, 6.4, 6.5 "
                                   "(coordinated 2-DOF example of Section 6.3) or 8.1-8.4 (poles and zeros of the "
                                   "servo 2-3 model of Fig. 7.3). Parameters: --set analysis.*, hydraulics.*, arm.*.")
    p.add_argument("figure", choices=FIGURES, metavar="FIGURE", help="one of " + " ".join(FIGURES))
    p.add_argument("--preset", default=None,
                   help="controller preset: 1..6 (Table A4.1), zn-p, zn-pi, fb-p, fb-pi (default: 8.1 zn-p, "
                        "8.2 zn-pi, 8.3 fb-p, 8.4 fb-pi, otherwise control.preset)")
    p.add_argument("--out", metavar="PNG", help="draw the figure to this PNG file")
    add_common(p)
    p.set_defaults(func=run)


def run(args) -> int:
    from trainer.studies.analysis.figures import USES_PRESET, compute

    from trainer.files.outputs import Output

    check_args_outputs(args, [Output("--out", args.out, image=True)])
    cfg = config_from_args(args)
    rep = compute(args.figure, cfg, args.preset)
    if args.preset is not None and args.figure not in USES_PRESET:
        print(f"note: figure {args.figure} is the Section 6.3 example; --preset does not change it "
              "(use --set analysis.S1=..., analysis.omega0=...)")
    print(rep["title"])
    for line in _summary(rep):
        print("  " + line)
    if args.out:
        from trainer.studies.analysis.plot import save

        save(rep, args.out)
        print(f"figure written to {args.out}")
    maybe_report(args, rep)
    return 0


def _summary(rep: dict) -> list[str]:
    f = rep["figure"]
    if f in ("5.3", "5.4"):
        out = [f"preset {rep['preset']} ({rep['structure']}), servo {rep['parameters']['servo']}: "
               f"ωx = {rep['omega_x_per_s']:.1f} 1/s, ωφ = {rep['omega_phi_rad_s']:.1f} rad/s, α = {rep['alpha']:.3f}"]
        for c in rep.get("curves", []):
            perf = (f"v_P = {c['v_P_mps']:.3g} m/s" if c["type"] == "P" else f"a_PI = {c['a_PI_mps2']:.3g} m/s²")
            out.append(f"{c['label']}: kp = {c['kp_per_s']:.3g} 1/s, {perf}, "
                       f"{'stable' if c['stable'] else 'UNSTABLE'}")
        return out
    if f.startswith("6"):
        key = "curves" if f == "6.5" else "S"
        return [f"{e['name']}: v = {100 * e['v_mps']:.3g} cm/s, w = {e['w_rad_s']:.3g} rad/s, "
                f"N'11 = 1/{1 / abs(e['slopes_s'][0][0]):.4g} s, N'22 = 1/{1 / abs(e['slopes_s'][1][1]):.4g} s, "
                f"{'stable' if e['stable'] else 'UNSTABLE'}" for e in rep[key]]
    out = [f"preset {rep['preset']} ({rep['structure']})"]
    for c in rep["configurations"]:
        out.append(f"q = {c['q_rad']} rad: {'stable' if c['stable'] else 'UNSTABLE'}, "
                   f"max Re p = {c['max_real_part_per_s']:.3g} 1/s")
    return out
