"""Command line: ``python -m bs_segment segment|evaluate|library|similar|demo ...`` (also ``bs-segment``).

Exit status 0 on success, 2 on bad input (one ``error:`` line on stderr, no traceback).
Output files are written through a temporary file and a rename, so a failed run never
leaves a half-written report.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

from . import __version__
from .errors import BSSegmentError
from .evaluate import micro_average, precision_recall, read_ground_truth
from .io import input_files, read_motion
from .io._text import check_regular
from .output_files import check_outputs, commit_all, prepare
from .pipeline import segment
from .presets import PARAMETERS, PRESETS
from .report import json_text, to_report, write_text_atomic
from .svg import render_svg

__all__ = ["main"]

#: Whether :func:`main` said "interrupted" (``__main__`` says it for a Ctrl-C that came after).
said_interrupted = False


def _err(text):
    """A line on stderr, which may be closed or full (``2>&-``): never a traceback for it."""
    from .library.progress import say
    say(sys.stderr, text)


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        raise _UsageError(message)


class _UsageError(Exception):
    pass


def _parse_value(text):
    low = text.strip().lower()
    if low in ("none", "null"):
        return None
    if low in ("true", "yes", "on"):
        return True
    if low in ("false", "no", "off"):
        return False
    try:
        return int(text) if low.lstrip("+-").isdigit() else float(text)
    except ValueError:
        return text


def _add_params(p):
    p.add_argument("--preset", choices=sorted(PRESETS), default="default", help="starting parameters")
    g = p.add_argument_group("parameter overrides (see bs_segment.presets)")
    for name, (_, help_text) in PARAMETERS.items():
        g.add_argument("--" + name.replace("_", "-"), dest="param_" + name, metavar="V", help=help_text)


def _overrides(args):
    out = {}
    for name in PARAMETERS:
        raw = getattr(args, "param_" + name)
        if raw is not None:
            out[name] = raw if name == "bones" else _parse_value(raw)
    return out


class _Progress:
    """Progress on stderr, only once a run has taken more than two seconds."""

    def __init__(self, quiet=False):
        self.t0 = time.perf_counter()
        self.quiet = quiet
        self.shown = False
        self.last = -1.0

    def __call__(self, fraction, message):
        if self.quiet or time.perf_counter() - self.t0 < 2.0:
            return
        if fraction - self.last >= 0.05 or fraction >= 1.0:
            self.last = fraction
            self.shown = True
            _err(f"\r[{fraction * 100:5.1f}%] {message:<24}")
            if fraction >= 1.0:
                _err("\n")


#: --fps range: a source frame rate in frames per second
FPS_RANGE = (1.0, 10000.0)


def _fps(text):
    """argparse type of --fps: a finite frame rate in FPS_RANGE."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a frame rate in frames per second, got {text!r}") from None
    lo, hi = FPS_RANGE
    if not (lo <= value <= hi):     # also false for nan
        raise argparse.ArgumentTypeError(f"must be a frame rate from {lo:g} to {hi:g} frames per second, got {text}")
    return value


def _seed(text):
    """argparse type of demo --seed: a whole number from 0 to 2**32 - 1 (numpy's seed range)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a whole number, got {text!r}") from None
    if not 0 <= value < 2 ** 32:
        raise argparse.ArgumentTypeError(f"must be a whole number from 0 to {2 ** 32 - 1}, got {text}")
    return value


def _seconds(text):
    """argparse type of --dask-timeout: finite seconds from 0.1 to 3600."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number of seconds, got {text!r}") from None
    if not 0.1 <= value <= 3600:    # also false for nan
        raise argparse.ArgumentTypeError(f"must be from 0.1 to 3600 seconds, got {text}")
    return value


def _inputs(args):
    """Every file the command reads (never written over), each refused by type before it is
    opened: a FIFO, a device or a folder is an error, not a read that blocks."""
    files = input_files(args.file, asf=args.asf) if getattr(args, "file", None) else []
    files += [f for f in (getattr(args, "ground_truth", None),) if f]
    for f in files:
        check_regular(f)
    return files


def _truth_for(args, motion):
    """The ground-truth Trial named by --trial (or the file name), None without --ground-truth."""
    if not args.ground_truth:
        return None
    gt = read_ground_truth(args.ground_truth)
    trial = args.trial or _guess_trial(motion.source)
    if trial not in gt:
        raise BSSegmentError(f"{args.ground_truth}: no trial {trial!r} (have {', '.join(gt)})")
    return gt[trial]


def _guess_trial(source):
    stem = os.path.basename(source or "").rsplit(".", 1)[0]
    return stem.replace("_", " ")


def cmd_segment(args):
    if args.json == "-" and sys.stdout is None:
        raise BSSegmentError("--json -: standard output is closed")
    if args.svg == "-":
        raise BSSegmentError("--svg -: a picture is written to a file, not to standard output: give a file name")
    inputs = _inputs(args)
    check_outputs({"--json": args.json, "--svg": args.svg}, inputs=inputs)
    t0 = time.perf_counter()
    motion = read_motion(args.file, asf=args.asf, fps=args.fps)
    t_read = time.perf_counter() - t0
    trial = _truth_for(args, motion)
    progress = _Progress(args.quiet)
    result = segment(motion, preset=args.preset, progress=progress, path=True, **_overrides(args))
    extra = None
    if trial is not None:
        pr = precision_recall([c + motion.frame_start for c in result.cuts], trial.windows)
        extra = {"evaluation": {"trial": trial.name, "tp": pr.tp, "reported": pr.n_reported, "true": pr.n_true,
                                "precision": pr.precision, "recall": pr.recall}}
    rep = to_report(result, motion, timing={"read": t_read}, extra=extra)
    # every output is written beside its target first, then all are renamed: together or not at all
    pending = []
    try:
        if args.svg:
            truth = None
            if trial is not None:
                truth = (trial.labels_per_frame(motion.n_frames, motion.frame_start),
                         [(lo - motion.frame_start, hi - motion.frame_start) for lo, hi in trial.windows])
            pending.append(prepare(args.svg, render_svg(result, title=motion.source or "",
                                                        frame_start=motion.frame_start, truth=truth,
                                                        score=extra["evaluation"] if extra else None),
                                   inputs=inputs, label="--svg"))
        if args.json not in (None, "-"):
            pending.append(prepare(args.json, json_text(rep), inputs=inputs, label="--json"))
        commit_all(pending)
    finally:
        for p in pending:
            p.discard()
    if args.json == "-":
        json.dump(rep, sys.stdout, indent=2)
        sys.stdout.write("\n")
    else:
        _print_summary(rep)
    return 0


def _print_summary(rep):
    from .kinds import measures_text

    print(f"{rep['source']}: {rep['n_frames']} frames at {rep['fps']:g} fps (analysed at {rep['analysis_fps']:g}), "
          f"preset {rep['preset']}")
    print(f"clusters: {rep['clusters']['count']}")
    bs = rep["behavior_string"]
    print(f"behavior string: {bs if len(bs) <= 300 else bs[:300] + '...'}")
    for k in rep["key_words"]:
        cyc = f"{k['cycle_frames']:.1f} frames ({k['cycle_seconds']:.2f} s)" if k["cycle_frames"] else "-"
        print(f"key word {k['word']}: seen {k['count']} times, mean window {cyc}")
    print(f"cuts: {', '.join(map(str, rep['cuts'])) or 'none'}")
    if rep.get("path"):
        counts = [st["n_cuts"] for st in rep["path"]]
        told = rep["params"].get("n_cuts")
        print(f"count: {len(rep['cuts'])} cuts, {'as told' if told else 'chosen by the take'}; --n-cuts N gives another "
              f"(the JSON report's path has the best cuts and their cost for {min(counts)}-{max(counts)} cuts)")
    for b in rep["behaviors"]:
        cyc = f", cycle {b['cycle_frames']:.1f} frames ({b['cycle_seconds']:.2f} s)" if b["cycle_frames"] else ""
        n = len(b["clips"])
        words = ", ".join(dict.fromkeys(rep["segments"][i]["word"] or "-" for i in b["clips"]))
        said = measures_text(b.get("measures"))
        print(f"{b['name']}: {n} clip{'s' if n != 1 else ''}, spelled {words}{cyc}" + (f"; {said}" if said else ""))
    for s in rep["segments"]:
        cyc = f", cycle {s['cycle_frames']:.1f} frames" if s["cycle_frames"] else ""
        print(f"  {s['start']:>6}-{s['end']:<6} {s['behavior_name']}{cyc}")
    if "evaluation" in rep:
        e = rep["evaluation"]
        print(f"evaluation {e['trial']}: {e['tp']} of {e['reported']} cuts correct, {e['true']} true: "
              f"precision {e['precision']:.3f}, recall {e['recall']:.3f}")


def cmd_evaluate(args):
    _inputs(args)
    motion = read_motion(args.file, asf=args.asf, fps=args.fps)
    trial = _truth_for(args, motion)
    result = segment(motion, preset=args.preset, progress=_Progress(args.quiet), **_overrides(args))
    cuts = [c + motion.frame_start for c in result.cuts]
    pr = precision_recall(cuts, trial.windows)
    print(f"trial {trial.name}: reported cuts {cuts}")
    print(f"ground-truth windows: {trial.windows}")
    print(f"precision {pr.precision:.4f} ({pr.tp}/{pr.n_reported}), recall {pr.recall:.4f} ({pr.tp}/{pr.n_true})")
    return 0


def cmd_demo(args):
    from .synthetic import make_synthetic_take

    if args.svg == "-":
        raise BSSegmentError("--svg -: a picture is written to a file, not to standard output: give a file name")
    check_outputs({"--svg": args.svg})
    motion, truth = make_synthetic_take(seed=args.seed, sequence=[0, 1, 2, 0, 3, 1])
    print(f"synthetic take (seed {args.seed}): {motion.n_frames} frames at {motion.fps:g} fps, "
          f"{len(set(truth.behaviors))} behaviours, clips {truth.behaviors}")
    print(f"true cuts: {', '.join(str(c + motion.frame_start) for c in truth.cuts)}; true cycles: "
          + ", ".join(f"{n} {p:.0f} frames" for n, p in zip(truth.names, truth.periods)))
    result = segment(motion, preset=args.preset)
    rep = to_report(result, motion)
    _print_summary(rep)
    pr = precision_recall([c + motion.frame_start for c in result.cuts],
                          [(lo + motion.frame_start, hi + motion.frame_start) for lo, hi in truth.windows])
    print(f"demo score: precision {pr.precision:.3f}, recall {pr.recall:.3f} ({pr.tp} of {pr.n_true} true cuts)")
    if args.svg:
        score = {"tp": pr.tp, "reported": pr.n_reported, "true": pr.n_true, "precision": pr.precision,
                 "recall": pr.recall}
        write_text_atomic(render_svg(result, title="synthetic demo", frame_start=motion.frame_start,
                                      truth=([truth.names[b] for b in truth.labels], truth.windows), score=score),
                          args.svg,
                          label="--svg")
        print(f"picture: {args.svg}")
    return 0


def cmd_library(args):
    from .library import parse_size, run_library

    if args.dask is not None and not args.dask.strip():
        raise _UsageError("--dask needs a scheduler address or 'local'")
    if not args.out.strip():
        raise _UsageError("--out '' names no folder: give one (. for the current folder)")
    res = run_library(args.sources, args.out, asf=args.asf, fps=args.fps, preset=args.preset,
                      overrides=_overrides(args), jobs=args.jobs,
                      max_memory=parse_size(args.max_memory) if args.max_memory is not None else None,
                      dask=args.dask, dask_timeout=args.dask_timeout, retry_failed=args.retry_failed,
                      quiet=args.quiet)
    print(f"library {res.out}: {len(res.segmented)} segmented, {len(res.skipped)} skipped, {len(res.failed)} failed "
          f"in {res.seconds:.1f} s; index {os.path.join(res.out, 'index.jsonl')}")
    for take, error in res.failed:
        print(f"  failed {take}: {error}")
    if res.unwritten:
        _err(f"error: {res.unwritten}: the reports written are in --out; run again once there is room\n")
    if res.interrupted:
        _err("error: interrupted: finished takes are in the index; run again to go on\n")
    return res.exit_status


def _whole(text):
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"invalid whole number: {text!r}") from None


def cmd_similar(args):
    """The clips of other takes nearest one clip, as CSV on stdout."""
    import csv

    from .library.behaviors import read_vocabulary
    import numpy as np

    from .vocabulary import nearest_clips

    if args.top < 1:
        raise _UsageError(f"--top must be a whole number >= 1, got {args.top}")
    lines = read_vocabulary(args.out)
    mine = [k for k, e in enumerate(lines) if e.get("take") == args.take]
    if not mine:
        raise BSSegmentError(f"no take {args.take} in the library {args.out} (takes as in its clips.csv)")
    at = [k for k in mine if lines[k].get("clip") == args.clip]
    if not at:
        clips = sorted(lines[k].get("clip") for k in mine)
        raise BSSegmentError(f"{args.take} has no clip {args.clip} (clips {clips[0]}-{clips[-1]})")
    i = at[0]
    width = len(lines[i]["embedding"])
    same = [k for k, e in enumerate(lines) if e.get("skeleton") == lines[i]["skeleton"]
            and len(e["embedding"]) == width]
    E = np.zeros((len(lines), width))
    E[same] = [lines[k]["embedding"] for k in same]
    others = [k for k in same if lines[k]["take"] != args.take]
    if not others:
        _err(f"warning: no other take of skeleton {lines[i]['skeleton']} in {args.out}: "
                         "no clip to compare with\n")
    w = csv.writer(sys.stdout, lineterminator="\n")
    w.writerow(["take", "clip", "start", "end", "seconds", "distance", "library_behavior"])
    for k, d in nearest_clips(E, i, others, top=args.top):
        e = lines[k]
        w.writerow([e["take"], e["clip"], e["start"], e["end"], e["seconds"], f"{d:.6g}", e["library_behavior"]])
    return 0


def build_parser(prog="bs-segment"):
    p = _Parser(prog=prog, description="Segment motion capture into behaviours (Behavior String).")
    p.add_argument("--version", action="version", version=f"bs_segment {__version__}")
    sub = p.add_subparsers(dest="command", parser_class=_Parser)
    s = sub.add_parser("segment", help="segment a motion file")
    s.add_argument("file", help=".amc, .bvh, .npy or .csv")
    s.add_argument("--asf", help="skeleton for an .amc file (default: SUBJECT.asf beside it)")
    s.add_argument("--fps", type=_fps, help="frame rate in frames per second, 1-10000 (required for arrays; "
                                            "AMC default 120)")
    s.add_argument("--json", metavar="OUT", help="write the JSON report here ('-' for stdout)")
    s.add_argument("--svg", metavar="OUT", help="write a picture of the decision graph and segments")
    s.add_argument("--ground-truth", metavar="GT", help="ground-truth file to score against and draw")
    s.add_argument("--trial", help="trial name in the ground truth (default from the file name: '86 01')")
    s.add_argument("--quiet", action="store_true", help="no progress on stderr")
    _add_params(s)
    s.set_defaults(func=cmd_segment)
    e = sub.add_parser("evaluate", help="segment a file and score it against ground truth")
    e.add_argument("file")
    e.add_argument("--asf")
    e.add_argument("--fps", type=_fps)
    e.add_argument("--ground-truth", required=True, metavar="GT")
    e.add_argument("--trial")
    e.add_argument("--quiet", action="store_true")
    _add_params(e)
    e.set_defaults(func=cmd_evaluate)
    lib = sub.add_parser("library", help="segment every take of a capture library into reports and one index")
    lib.add_argument("sources", nargs="+", metavar="SRC", help="take files or folders (recursive): .amc, .bvh, .npy, .csv")
    lib.add_argument("--out", required=True, metavar="DIR",
                     help="output folder: a report per take (the source tree mirrored), index.jsonl, clips.csv")
    lib.add_argument("--asf", help="skeleton for every .amc (default: SUBJECT.asf beside each)")
    lib.add_argument("--fps", type=_fps, help="frame rate of array takes in frames per second, 1-10000 "
                                              "(overrides BVH/AMC rates)")
    lib.add_argument("--jobs", type=int, default=None, metavar="N", help="takes at once (default: the cores)")
    lib.add_argument("--max-memory", metavar="SIZE",
                     help="memory the running takes may use together, e.g. 8G (default: 80%% of the free memory); "
                          "a take that does not fit waits, one that never fits is refused")
    lib.add_argument("--dask", metavar="ADDRESS",
                     help="run the takes on a Dask cluster (scheduler address, or 'local' for a LocalCluster "
                          "of --jobs workers); needs dask.distributed")
    lib.add_argument("--dask-timeout", type=_seconds, default=10.0, metavar="S",
                     help="seconds the --dask scheduler has to answer, 0.1-3600 (default: %(default)g)")
    lib.add_argument("--retry-failed", action="store_true", help="try takes that failed before again")
    lib.add_argument("--quiet", action="store_true", help="no progress on stderr")
    _add_params(lib)
    lib.set_defaults(func=cmd_library)
    sim = sub.add_parser("similar", help="the clips of other takes most like one clip of a segmented library")
    sim.add_argument("out", metavar="OUT", help="the library's output folder (bs-segment library --out)")
    sim.add_argument("take", metavar="TAKE", help="the take as in clips.csv (e.g. sub/86_01.amc)")
    sim.add_argument("clip", metavar="CLIP", type=_whole, help="the clip number as in clips.csv")
    sim.add_argument("--top", type=_whole, default=5, metavar="N", help="how many clips (default: %(default)s)")
    sim.set_defaults(func=cmd_similar)
    d = sub.add_parser("demo", help="run the whole pipeline on a generated take with known answers")
    d.add_argument("--seed", type=_seed, default=0)
    d.add_argument("--preset", choices=sorted(PRESETS), default="default")
    d.add_argument("--svg", metavar="OUT")
    d.set_defaults(func=cmd_demo)
    return p


def main(argv=None, prog="bs-segment"):
    """The command line; ``prog`` is the name the usage line and ``--help`` show (``bs-segment`` for
    the console script, ``python -m bs_segment`` when run as a module)."""
    try:
        parser = build_parser(prog)     # argparse's gettext import: a Ctrl-C here too is the clean line
        args = parser.parse_args(argv)
        if not getattr(args, "func", None):
            raise _UsageError("choose a command: segment, evaluate, library, similar or demo")
        status = args.func(args)
        if sys.stdout is not None:
            sys.stdout.flush()      # a closed pipe shows here, not at exit
        return status
    except _UsageError as exc:
        _err(f"error: {exc} (try --help)\n")
        return 2
    except BSSegmentError as exc:
        _err(f"error: {' '.join(str(exc).split())}\n")
        return 2
    except BrokenPipeError:
        # the reader of stdout went away (``| head``): no message, the shell's status for SIGPIPE
        try:
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
        except (OSError, ValueError):
            pass
        return 141
    except OSError as exc:
        where = f"{exc.filename}: " if exc.filename else ""
        _err(f"error: {where}{exc.strerror or exc}\n")
        return 2
    except KeyboardInterrupt:
        global said_interrupted
        said_interrupted = True
        _err("error: interrupted\n")
        return 130
