"""``mcap-info``: list the channels of an MCAP file (read with mcap's own reader); and the
``--mcap FILE`` flag that ``record`` and ``playback`` share."""
from __future__ import annotations



def register(sub) -> None:
    p = sub.add_parser("mcap-info", help="list the channels of an MCAP file (topic, schema, messages)")
    p.add_argument("file", help="an MCAP file, e.g. written by 'record --mcap run.mcap'")
    p.add_argument("--json", action="store_true", help="print the channels as JSON")
    p.set_defaults(func=run)


def add_mcap(parser) -> None:
    parser.add_argument("--mcap", default=None, metavar="FILE",
                        help="also write the run as MCAP (telemetry, poses, paths, log) for Foxglove/PlotJuggler")


def mcap_observers(args, program_path=None) -> list:
    """``[McapRunLog]`` for ``--mcap`` (the command checked the file with its other outputs), else ``[]``."""
    path = getattr(args, "mcap", None)
    if path is None:
        return []
    from trainer.exchange.mcap_log import McapRunLog

    return [McapRunLog(path, program_path=program_path, name=f"tr400 {args.command}")]


def run(args) -> int:
    import json

    from trainer.exchange.mcap_log import read_channels

    channels = read_channels(args.file)
    if args.json:
        print(json.dumps(channels, indent=1))
        return 0
    w = max([len(c["topic"]) for c in channels] + [5])
    ws = max([len(c["schema"]) for c in channels] + [6])
    print(f"{args.file}: {len(channels)} channels, {sum(c['messages'] for c in channels)} messages")
    print(f"  {'topic':<{w}}  {'schema':<{ws}}  {'encoding':<8}  messages")
    for c in channels:
        print(f"  {c['topic']:<{w}}  {c['schema']:<{ws}}  {c['encoding']:<8}  {c['messages']:>8}")
    return 0
