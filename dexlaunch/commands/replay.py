"""`dexlaunch replay`: one module's core against a log, in lockstep on log time (thesis 5.1)."""

from __future__ import annotations

import argparse

from dexlaunch.commands._args import count, non_negative

DESCRIPTION = """\
Run one module against a log with no bus and no wall-clock sleeps, as fast as it can: its
inputs and handlers are fed from the log, its periodic steps fire on log time, and its outputs
go to OUT (MCAP). Two runs give byte-identical files: the regression test of an algorithm,
like openpilot's process_replay.

--compare diffs the outputs against those recorded in FILE (or in REF), message by message,
with numeric tolerances, and prints where they differ (exit 1 if they do). OUT must be neither
an input nor REF (exit 2).

A damaged or truncated FILE is replayed up to its damage (the replay stops there, steps too)
with a warning naming the file and byte: exit 1. A damaged REF is compared up to its damage,
with a warning: exit 1. A FILE that is not MCAP is an error (exit 2).

MODULE is an entry point package.module:Class, or a module's name in --manifest (its entry,
params, remaps and timeouts are used).
"""


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("replay", help="run one module against a log, deterministically",
                       description=DESCRIPTION,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("module", metavar="MODULE", help="package.module:Class or a manifest name")
    p.add_argument("files", nargs="+", metavar="FILE", help="input log(s)")
    p.add_argument("-o", "--output", metavar="OUT", help="write the outputs to this MCAP file")
    p.add_argument("--compare", nargs="?", const="", default=None, metavar="REF",
                   help="diff against the outputs in FILE (or in REF)")
    p.add_argument("--manifest", metavar="YAML", help="find MODULE by name in this manifest")
    p.add_argument("--params", default=None, metavar="JSON", help="parameters (JSON object)")
    p.add_argument("--name", default="", help="module name (default: the manifest's or class)")
    p.add_argument("--atol", type=non_negative, default=1e-9, help="absolute tolerance (default 1e-9)")
    p.add_argument("--rtol", type=non_negative, default=1e-9, help="relative tolerance (default 1e-9)")
    p.add_argument("--ignore", action="append", default=[], metavar="FIELD",
                   help="field name to leave out of the comparison, e.g. stamp (repeatable)")
    p.add_argument("--max-diffs", type=count, default=20, help="differences to print (default 20)")
    p.set_defaults(func=run)


def _resolve(args: argparse.Namespace) -> tuple[str, str, dict, dict, dict] | str:
    """(entry, name, params, remaps, timeouts), or an error message."""
    import json

    params: dict = {}
    remaps: dict = {}
    timeouts: dict = {}
    entry, name = args.module, args.name
    if args.manifest:
        from dexlaunch.manifest import ManifestError, load_manifest

        try:
            man = load_manifest(args.manifest)
        except ManifestError as exc:
            return str(exc)
        spec = next((m for m in man.all_modules() if m.name == args.module), None)
        if spec is None:
            names = ", ".join(m.name for m in man.all_modules())
            return f"{args.manifest}: no module named {args.module!r} (modules: {names})"
        entry, name = spec.entry, name or spec.name
        params, remaps, timeouts = dict(spec.params), dict(spec.remap), dict(spec.timeouts)
    elif ":" not in entry:
        return f"MODULE {entry!r} is not package.module:Class; give --manifest to use a name"
    if args.params is not None:
        try:
            extra = json.loads(args.params)
        except json.JSONDecodeError as exc:
            return f"--params: not JSON ({exc.msg} at column {exc.colno}): {args.params!r}"
        if not isinstance(extra, dict):
            return f"--params must be a JSON object, not {args.params!r}"
        params.update(extra)
    return entry, name, params, remaps, timeouts


def run(args: argparse.Namespace) -> int:
    import time

    from pydantic import ValidationError

    from dexlaunch.commands._args import fail, warn
    from logs.compare import compare
    from logs.reader import LogOpenError, LogReader, same_file
    from logs.replay import Replay, replay_metadata, write_outputs
    from topics.runtime import EntryError, Module, load_entry

    got = _resolve(args)
    if isinstance(got, str):
        return fail(got)
    entry, name, params, remaps, timeouts = got
    try:
        cls = load_entry(entry)
    except EntryError as exc:
        return fail(str(exc))
    if not (isinstance(cls, type) and issubclass(cls, Module)):
        return fail(f"{entry} is not a topics.runtime.Module subclass")
    try:
        params = cls.Params.model_validate(params).model_dump(mode="json")
    except ValidationError as exc:
        return fail(f"parameters of {entry}: {exc}")
    import asyncio

    refs = [args.compare] if args.compare else args.files
    if args.output:
        for path in [*args.files, *(refs if args.compare is not None else [])]:
            if same_file(path, args.output):
                what = "an input" if path in args.files else "the --compare reference"
                return fail(f"-o {args.output} is {what} ({path}): replay would write over it "
                            "(and compare its outputs with themselves); write OUT elsewhere")
    t = time.perf_counter()
    try:
        rep = Replay(cls, args.files, name=name, params=params, remaps=remaps, timeouts=timeouts)
        res = asyncio.run(rep.run())
    except LogOpenError as exc:
        return fail(str(exc))
    dt = time.perf_counter() - t
    for d in res.damage:
        warn(f"{d}; replayed up to there")
    print(f"replayed {entry}: {res.inputs} inputs, {res.steps} steps, {len(res.outputs)} outputs "
          f"in {dt:.2f} s; {res.errors} errors, {res.malformed} malformed inputs")
    code = 1 if res.errors or res.damage else 0
    if args.output:
        try:
            write_outputs(res.outputs, args.output, replay_metadata(entry, args.files, params))
        except OSError as exc:
            return fail(str(exc), 1)
        print(f"wrote {args.output}")
    if args.compare is None:
        return code
    topics = {o.topic for o in res.outputs} | rep.output_topics
    want: list[tuple[str, int, bytes]] = []
    stop = res.stopped_at
    try:
        for path in refs:
            with LogReader(path) as r:
                want += [(m.topic, m.log_time, m.data) for m in r.messages(keep=topics.__contains__)]
                if r.damage:
                    if args.compare:  # a damaged input was warned about already
                        warn(f"{path}: {r.damage}; compared up to there")
                    code = 1
                    if r.damage_time is not None:
                        stop = r.damage_time if stop is None else min(stop, r.damage_time)
    except LogOpenError as exc:
        return fail(str(exc))
    want.sort(key=lambda x: x[1])
    got = [(o.topic, o.log_time, o.data) for o in res.outputs]
    if stop is not None:  # compare only where both sides are whole
        got = [g for g in got if g[1] < stop]
        want = [w for w in want if w[1] < stop]
        print(f"compared up to log time {stop} (the damage)")
    diffs = compare(got, want, topics, atol=args.atol, rtol=args.rtol, ignore=args.ignore)
    if not diffs:
        print(f"outputs match the reference on {len(topics)} topic(s)")
        return code
    print(f"{len(diffs)} difference(s):")
    for d in diffs[: args.max_diffs]:
        print(f"  {d}")
    if len(diffs) > args.max_diffs:
        print(f"  ... and {len(diffs) - args.max_diffs} more")
    return 1
