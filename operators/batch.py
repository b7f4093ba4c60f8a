# SPDX-License-Identifier: GPL-3.0-or-later
"""Batch segmentation: ``blender scene.blend -c bs_segment ...`` and the pip-``bpy`` script.

Both call :func:`run_batch`, which uses the Segment operator's code path
(:func:`.pipeline.segment_object`): every armature with an action (or the ones named
with ``--armature``) is segmented and gets its markers, NLA tracks and stored results;
``--json`` writes one report entry per armature (the core's ``bs_segment.report/1``
schema), atomically; ``--save`` saves the .blend. ``--library SRC... --out DIR`` segments a
whole capture library instead, one .blend and report per take (:mod:`.library`).

Exit status: 0 done, 2 bad input (one ``bs_segment: error: ...`` line on stderr, nothing
written), 1 an unexpected failure (with ``--library``: some takes failed; 130 interrupted).
"""

import argparse
import os
import sys

from ..bs_segment import output_files
from ..bs_segment.report import json_text

PROG = "bs_segment"
BATCH_SCHEMA = "bs_segment.blender_batch/1"

__all__ = ["build_parser", "run_batch", "cli_command", "BadInput"]


class BadInput(Exception):
    """Reported as one line on stderr, exit status 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        raise BadInput(message)


def build_parser():
    """The argparse parser; later options (e.g. ``--import``) are added here."""
    p = _Parser(
        prog=PROG,
        description="Segment the armature actions of a .blend file into behaviours "
                    "(markers, NLA tracks, stored results) and write a JSON report.",
    )
    p.add_argument("blend", nargs="?", default=None,
                   help="the .blend file to open (default: the file Blender already loaded)")
    p.add_argument("--armature", action="append", default=None, metavar="NAME",
                   help="armature object to segment (repeatable; default: every armature with an action)")
    p.add_argument("--json", metavar="PATH", default=None, help="write the report here")
    p.add_argument("--save", action="store_true", help="save the .blend file afterwards")
    p.add_argument("--save-as", metavar="PATH", default=None, help="save to another .blend file")
    p.add_argument("--preset", default="default", help="core parameter preset (default: %(default)s)")
    p.add_argument("--analysis-fps", type=float, default=None, metavar="FPS")
    p.add_argument("--neighbor-share", type=float, default=None, metavar="SHARE",
                   help="d_c rule: share of pairwise distances, 0.01 = 1%%")
    p.add_argument("--theta", type=float, default=None)
    p.add_argument("--alpha", type=float, default=None)
    p.add_argument("--beta", type=float, default=None)
    p.add_argument("--bones", default=None, help="comma-separated bone names to use")
    p.add_argument("--dry-run", action="store_true",
                   help="report only: do not write markers or tracks into the file")
    p.add_argument("-q", "--quiet", action="store_true", help="no summary lines on stdout")
    p.add_argument("--import", dest="import_files", nargs="+", default=None, metavar="FILE",
                   help="first import Acclaim motion capture: an .asf and its .amc file(s) (an .amc alone "
                        "uses <subject>.asf beside it); only the imported armatures are segmented")
    p.add_argument("--asf", default=None, metavar="PATH", help="skeleton for the --import .amc files")
    p.add_argument("--import-step", type=int, default=1, metavar="K",
                   help="import every K-th AMC frame (4: 120 fps -> 30 fps)")
    p.add_argument("--import-scale", type=float, default=1.0, metavar="S", help="multiplier on real size (1.0: metres)")
    p.add_argument("--import-rotation", choices=("XYZ", "QUATERNION"), default="XYZ",
                   help="pose-bone rotation mode of imported armatures")
    from .library import add_arguments
    add_arguments(p)
    return p


def _params(args):
    params = {"preset": args.preset}
    for key in ("analysis_fps", "neighbor_share", "theta", "alpha", "beta"):
        value = getattr(args, key)
        if value is not None:
            params[key] = value
    if args.bones:
        params["bones"] = [b.strip() for b in args.bones.split(",") if b.strip()]
    return params


def _targets(bpy, names):
    if names:
        objs = []
        for name in names:
            obj = bpy.data.objects.get(name)
            if obj is None:
                raise BadInput(f"no object named '{name}' in the file")
            if obj.type != 'ARMATURE':
                raise BadInput(f"'{name}' is not an armature")
            objs.append(obj)
        return objs
    objs = [o for o in bpy.data.objects
            if o.type == 'ARMATURE' and o.animation_data is not None and o.animation_data.action is not None]
    if not objs:
        raise BadInput("the file has no armature with an action")
    return objs


def _scene_of(bpy, obj):
    scene = bpy.context.scene
    if scene is not None and obj.name in scene.objects:
        return scene
    return obj.users_scene[0] if obj.users_scene else scene


def _inputs(args):
    """Every file the run reads (never written over): the .blend and the Acclaim files, with the
    skeleton an ``.amc`` without ``--asf`` finds beside it."""
    files = [args.blend] if args.blend else []
    found = []
    if args.import_files and not args.asf:
        from .import_acclaim import find_asf_for
        found = [find_asf_for(p) for p in args.import_files if p.lower().endswith(".amc")]
    return files + list(args.import_files or []) + ([args.asf] if args.asf else []) + [p for p in found if p]


def _check_outputs(args, blend_path):
    """The output rule (:mod:`bs_segment.output_files`) for --json, --save-as and --save,
    before any work: a bad output is exit 2 with nothing written."""
    inputs = _inputs(args) + ([blend_path] if blend_path else [])
    saved = None
    if args.save_as:
        saved = args.save_as
        # the open file (also through a link) is an input: --save writes it, --save-as never does
        output_files.check_output(args.save_as, inputs=inputs, label="--save-as")
    elif args.save and blend_path:
        saved = blend_path
        output_files.check_output(blend_path, label="--save")
    if args.json not in (None, "-"):
        output_files.check_output(args.json, inputs=inputs, label="--json")
        if saved is not None:
            target = os.path.realpath(args.json)
            for other in (saved, saved + "1"):          # Blender keeps the old file as .blend1
                if target == os.path.realpath(other):
                    raise BadInput(f"--json {args.json} is the file the save writes ({other})")


def _import_acclaim(bpy, args):
    """``--import``: the Acclaim files into the open file's scene (BadInput on a bad file)."""
    from ..bs_segment.errors import BSSegmentError
    from .import_acclaim import import_asf_amc, resolve_files
    try:
        jobs = resolve_files([os.path.abspath(p) for p in args.import_files],
                             os.path.abspath(args.asf) if args.asf else None)
        return [import_asf_amc(bpy.context, asf, amc, scale=args.import_scale, step=args.import_step,
                               rotation_mode=args.import_rotation) for asf, amc in jobs]
    except BSSegmentError as exc:
        raise BadInput(str(exc)) from exc


def _run(argv, out):
    import bpy

    from .output import _py
    from .pipeline import SegmentFailed, segment_object

    args = build_parser().parse_args(list(argv))
    _check_numbers(args)
    if args.library:
        from . import library
        return library.run(args, out, sys.stderr, _params(args))
    if args.assets:
        raise BadInput("--assets is for --library SRC --out DIR (the asset library of a segmented library)")
    if (args.save or args.save_as) and args.dry_run:
        raise BadInput("--save and --dry-run exclude each other")
    if args.json == "-" and (out is None or getattr(out, "closed", False)):
        raise BadInput("--json -: standard output is closed")
    if args.blend is not None and not os.path.isfile(args.blend):
        from ..bs_segment.errors import MotionFileError
        from ..bs_segment.io._text import check_regular
        try:
            check_regular(args.blend)
        except MotionFileError as exc:
            if exc.reason == "no such file":
                raise BadInput(f"no such .blend file: {args.blend}") from None
            raise BadInput(str(exc)) from None
    if args.save and not (args.blend or bpy.data.filepath):
        raise BadInput("--save needs a .blend file (give one, or use --save-as)")
    try:
        _check_outputs(args, os.path.abspath(args.blend) if args.blend else (bpy.data.filepath or None))
    except output_files.OutputFileError as exc:
        raise BadInput(str(exc)) from exc
    if args.blend is not None:
        try:
            bpy.ops.wm.open_mainfile(filepath=os.path.abspath(args.blend), load_ui=False)
        except RuntimeError as exc:
            raise BadInput(f"cannot open {args.blend}: {' '.join(str(exc).split())}") from exc
    params = _params(args)
    names = args.armature
    if args.import_files:
        imported = _import_acclaim(bpy, args)
        names = names or [o.name for o in imported if o.animation_data and o.animation_data.action]
    objs = _targets(bpy, names)

    # Run the core on every armature first; write into the file only when all succeeded.
    outcomes = []
    for obj in objs:
        try:
            outcomes.append((obj, segment_object(obj, _scene_of(bpy, obj), params, write=False,
                                                       require_editable=not args.dry_run)))
        except SegmentFailed as exc:
            raise BadInput(f"{obj.name}: {exc}") from exc

    entries = []
    for obj, outcome in outcomes:
        if not args.dry_run:
            from .output import write_output
            outcome.removal = write_output(obj, _scene_of(bpy, obj), outcome.source, outcome.summary,
                                           outcome.report)
        entries.append({
            "armature": obj.name,
            "action": outcome.source.action.name,
            "frame_start": outcome.source.frame_start,
            "frame_end": outcome.source.frame_end,
            "report": _py(outcome.report),
        })
        if not args.quiet:
            # with --json - the summaries go to stderr: stdout carries the report alone
            _tell(sys.stderr if args.json == "-" else out,
                  f"{obj.name} ({outcome.source.action.name}): {outcome.message()}: {outcome.summary['behavior_string']}")

    # The report waits, fully written beside its target, until the .blend is saved.
    pending = None
    if args.json is not None:
        text = json_text({
            "schema": BATCH_SCHEMA,
            "blend_file": bpy.data.filepath or None,
            "params": _py(params),
            "armatures": entries,
        })
        if args.json == "-":
            _write_stdout(out, text)        # before the save: a report that cannot go out saves nothing
        else:
            try:
                pending = output_files.prepare(args.json, text, inputs=_inputs(args), label="--json")
            except output_files.OutputFileError as exc:
                raise BadInput(str(exc)) from exc
    try:
        _save(bpy, args)
    except (RuntimeError, output_files.OutputFileError) as exc:
        if pending is not None:
            pending.discard()
        if isinstance(exc, output_files.OutputFileError):
            raise BadInput(str(exc)) from exc
        raise BadInput(f"cannot save the .blend file: {' '.join(str(exc).split())}") from exc
    if pending is not None:
        pending.commit()
    return 0


class _ReaderGone(Exception):
    """The reader of standard output went away (``| head``): exit 141, as SIGPIPE, quietly."""


def _tell(stream, line):
    """A summary line; one that cannot be shown (a closed or full stream) does not end the run."""
    try:
        print(line, file=stream, flush=True)
    except (OSError, ValueError, AttributeError):
        pass


def _write_stdout(out, text):
    try:
        out.write(text)
        out.flush()
    except BrokenPipeError:
        _silence(out)
        raise _ReaderGone() from None
    except (OSError, ValueError) as exc:
        _silence(out)
        raise BadInput(f"--json -: cannot be written ({getattr(exc, 'strerror', None) or exc})") from None


def _silence(out):
    """Point ``out``'s file at /dev/null: what is still buffered for it (and Python's flush at exit)
    goes nowhere, instead of a second error on stderr."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, out.fileno())
        os.close(devnull)
    except (OSError, ValueError, AttributeError):
        pass


def _save(bpy, args):
    """--save-as / --save: a copy under a temporary name beside the target, read back, then renamed
    over it (:func:`.blend_file.save_blend`: a full disk never leaves a broken .blend); --save keeps
    the file replaced as .blend1, as Blender does."""
    from .blend_file import save_blend
    if args.save_as:
        save_blend(bpy, args.save_as, label="--save-as")
    elif args.save:
        save_blend(bpy, bpy.data.filepath, label="--save", backup=bpy.context.preferences.filepaths.save_version > 0)


def _check_numbers(args):
    """Numeric options the core does not see, checked at the boundary."""
    import math
    if args.import_step < 1:
        raise BadInput(f"--import-step must be a whole number of frames >= 1, got {args.import_step}")
    from .import_acclaim import SCALE_RANGE
    if not (math.isfinite(args.import_scale) and SCALE_RANGE[0] <= args.import_scale <= SCALE_RANGE[1]):
        raise BadInput(f"--import-scale must be a finite multiplier from {SCALE_RANGE[0]:g} to {SCALE_RANGE[1]:g}, "
                       f"got {args.import_scale:g}")


def run_batch(argv, *, out=None, err=None):
    """Run the batch command; returns the exit status (0, 1 or 2)."""
    out = sys.stdout if out is None else out
    err = err or sys.stderr
    argv = list(argv)
    if any(a in ("-h", "--help") for a in argv):
        build_parser().print_help(file=out)
        return 0
    try:
        return _run(argv, out)
    except _ReaderGone:
        return 141
    except BadInput as exc:
        print(f"{PROG}: error: {' '.join(str(exc).split())}", file=err)
        return 2
    except Exception as exc:   # noqa: BLE001 - last resort: a message and status 1
        import traceback
        traceback.print_exc(file=err)
        print(f"{PROG}: internal error: {exc}", file=err)
        return 1


def cli_command(argv):
    """Handler for ``bpy.utils.register_cli_command`` (``blender -c bs_segment ...``)."""
    return run_batch(argv)
