"""``recover``: rebuild a motion file from the journal of a recording that did not finish.

Exit status: 0 recovered whole (a torn last line is the crash's own loss); 2 bad input (not a
journal, a journal still being written, one that holds no sample — removed —, an output the
policy refuses); :data:`EXIT_GAP` (5) the journal has a gap (a missing, damaged, duplicated or
reordered batch): the contiguous prefix before it was saved, the gap is named on stderr and the
journal is kept, so that ``--allow-gaps`` can keep everything with the gaps listed in ``meta``.
"""
from __future__ import annotations

import os

from trainer.cli._options import add_force

EXIT_GAP = 5


def register(sub) -> None:
    p = sub.add_parser("recover", help="rebuild a motion file from a recording's journal (after a crash)")
    p.add_argument("journal", metavar="JOURNAL", help="the journal, e.g. prog.motion.json.journal")
    p.add_argument("--out", metavar="FILE",
                   help="motion file to write (default: the journal's target, its name without .journal)")
    add_force(p)
    p.add_argument("--keep-journal", action="store_true",
                   help="keep the journal after saving (by default it is deleted once the file is verified)")
    p.add_argument("--allow-gaps", action="store_true",
                   help="keep every intact batch after a gap too (the gaps are listed in meta.recovery.gaps); "
                        f"without it a gap ends what is kept and the exit status is {EXIT_GAP}")
    p.set_defaults(func=run)


def describe_gap(g: dict) -> str:
    """One gap of ``meta["recovery"]["gaps"]`` in words (times in s, sample indices)."""
    miss = g.get("missing_samples") or []
    what = f"samples {miss[0]}..{miss[1]} missing" if miss else "batches out of order"
    after = g.get("after_t_s")
    before = g.get("before_t_s")
    span = ("" if after is None or before is None else f" between t = {after:.3f} s and t = {before:.3f} s")
    return f"{what}{span} ({g.get('cause')})"


def run(args) -> int:
    import sys

    from trainer.errors import MotionFileError
    from trainer.files.journal import SUFFIX, EmptyJournalError, live_message, live_writer, recover_journal
    from trainer.files.motion_file import save_program
    from trainer.files.outputs import check_outputs

    out = args.out
    if out is None:
        if not args.journal.endswith(SUFFIX):
            raise MotionFileError(f"{args.journal}: name does not end in {SUFFIX}; say where to save with --out FILE")
        out = args.journal[: -len(SUFFIX)]
    check_outputs([("--out", out)], [("journal", args.journal)], force=args.force)
    who = live_writer(args.journal)
    if who is not None:
        raise MotionFileError(live_message(args.journal, who))
    try:
        program = recover_journal(args.journal, allow_gaps=args.allow_gaps)
    except EmptyJournalError as exc:
        os.unlink(args.journal)  # nothing in it to lose: a recording that never got a sample
        raise MotionFileError(f"{exc} (a recording that failed to start); removed it") from None
    save_program(program, out)  # atomic, verified before it replaces anything
    rec = program.meta.get("recovery", {})
    gaps = rec.get("gaps") or []
    note = ""
    if rec.get("first_bad_line") is not None and not gaps:
        note = (f"; ignored {rec['lines_dropped']} line(s) from line {rec['first_bad_line']} "
                f"({rec['problem']})")
    print(f"recovered {len(program)} samples (t = {program.t[0]:.3f} .. {program.t[-1]:.3f} s) to {out}{note}")
    if gaps and not args.allow_gaps:
        print(f"tr400 recover: journal has a gap, kept the {len(program)} samples before it: "
              f"{describe_gap(gaps[0])}; the journal is kept ('recover --allow-gaps --force' keeps the rest)",
              file=sys.stderr)
        return EXIT_GAP
    for g in gaps:
        print(f"  gap: {describe_gap(g)}")
    if not args.keep_journal:
        os.unlink(args.journal)
        print(f"removed {args.journal}")
    return 0
