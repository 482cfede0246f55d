"""``recover``: rebuild a motion file from the journal of a recording that did not finish."""
from __future__ import annotations

import os


def register(sub) -> None:
    p = sub.add_parser("recover", help="rebuild a motion file from a recording's journal (after a crash)")
    p.add_argument("journal", metavar="JOURNAL", help="the journal, e.g. prog.motion.json.journal")
    p.add_argument("--out", metavar="FILE",
                   help="motion file to write (default: the journal's target, its name without .journal)")
    p.add_argument("--force", action="store_true", help="overwrite FILE if it exists")
    p.add_argument("--keep-journal", action="store_true",
                   help="keep the journal after saving (by default it is deleted once the file is verified)")
    p.set_defaults(func=run)


def run(args) -> int:
    from trainer.errors import MotionFileError
    from trainer.files.journal import SUFFIX, recover_journal
    from trainer.files.motion_file import save_program
    from trainer.files.outputs import check_outputs

    out = args.out
    if out is None:
        if not args.journal.endswith(SUFFIX):
            raise MotionFileError(f"{args.journal}: name does not end in {SUFFIX}; say where to save with --out FILE")
        out = args.journal[: -len(SUFFIX)]
    check_outputs([("--out", out)], [("journal", args.journal)], force=args.force)
    program = recover_journal(args.journal)
    save_program(program, out)  # atomic, then read back and verified
    rec = program.meta.get("recovery", {})
    note = ""
    if rec.get("first_bad_line") is not None:
        note = (f"; ignored {rec['lines_dropped']} line(s) from line {rec['first_bad_line']} "
                f"({rec['problem']})")
    print(f"recovered {len(program)} samples (t = {program.t[0]:.3f} .. {program.t[-1]:.3f} s) to {out}{note}")
    if not args.keep_journal:
        os.unlink(args.journal)
        print(f"removed {args.journal}")
    return 0
