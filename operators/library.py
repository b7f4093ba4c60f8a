# SPDX-License-Identifier: GPL-3.0-or-later
"""Segment a capture library in Blender: ``blender -b -c bs_segment --library SRC... --out DIR``.

One Blender process serves every take: for each ``.amc`` (its ``.asf`` beside it or
``--asf``) or ``.bvh`` file it starts from an empty file, imports the take with the
extension's Acclaim importer (:mod:`.import_acclaim`) or Blender's own BVH importer, segments
the armature through the Segment operator's code path (:func:`.pipeline.segment_object`:
markers, NLA tracks, stored results) and saves ``DIR/takes/<take>.blend`` (through a temporary
file and a rename), unless ``--no-blend``; ``--assets`` adds the asset library in ``DIR/assets``
(:mod:`.asset_library`). The reports, ``index.jsonl``, ``clips.csv``,
resume, failure and Ctrl-C rules are the core's library command's
(:func:`bs_segment.library.run_library`), which this module hands a runner that works in
this process, one take after another; each report holds its clips' summaries, so the library
behaviours (``behaviors.csv``) are grouped once every take is done, as on the command line.
"""

import contextlib
import os
import tempfile

from ..bs_segment import output_files
from ..bs_segment.errors import BSSegmentError
from ..bs_segment.library import run_library
from ..bs_segment.library.folder import make_folders
from ..bs_segment.library.worker import one_line
from ..bs_segment.vocabulary import clip_summaries

__all__ = ["BLEND_SUFFIXES", "add_arguments", "run", "blend_name"]

#: The takes Blender imports (arrays hold no skeleton: ``python -m bs_segment library`` reads them).
BLEND_SUFFIXES = (".amc", ".bvh")


def add_arguments(p):
    """The ``--library`` options of the batch parser."""
    g = p.add_argument_group("capture library (instead of a .blend file)")
    g.add_argument("--library", nargs="+", default=None, metavar="SRC",
                   help="segment every .amc/.bvh take under these files or folders (recursive)")
    g.add_argument("--out", default=None, metavar="DIR",
                   help="with --library: a report per take (the sources' tree), its .blend under DIR/takes, index.jsonl, "
                        "clips.csv")
    g.add_argument("--no-blend", action="store_true", help="with --library: write the reports only, no .blend files")
    g.add_argument("--retry-failed", action="store_true", help="with --library: try takes that failed before again")
    g.add_argument("--assets", action="store_true",
                   help="with --library: also write DIR/assets/library_assets.blend, an asset library: every clip an "
                        "Action asset in the catalogue of its library behaviour (add DIR/assets under Preferences > "
                        "File Paths > Asset Libraries)")


#: The folder of the per-take .blend files inside the output folder (beside the asset folder,
#: never in it: Blender's asset indexer would open every one).
TAKES_FOLDER = "takes"


def blend_name(rel):
    """The .blend of take ``rel`` inside the output folder (``sub/86_01.amc`` -> ``takes/sub/86_01.blend``)."""
    return TAKES_FOLDER + "/" + os.path.splitext(rel)[0] + ".blend"


def _move_old_blends(out_dir):
    """An earlier version saved a take's .blend beside its report (``sub/86_01.blend``): it moves
    to ``takes/`` (the file is the library's own, named by its index line), so the take is not
    imported and segmented again."""
    from ..bs_segment.library import read_index
    for key, e in read_index(os.path.join(out_dir, "index.jsonl")).items():
        old = os.path.splitext(key)[0] + ".blend"
        if old not in (e.get("outputs") or ()):
            continue
        src, dst = os.path.join(out_dir, old), os.path.join(out_dir, blend_name(key))
        try:        # an index line naming a file outside the folder, or through a link in it: not ours
            output_files.check_within(src, out_dir, "old take file")
        except output_files.OutputFileError:
            continue
        if os.path.isfile(src) and not os.path.islink(src) and not os.path.lexists(dst):
            make_folders(dst, out_dir)
            os.replace(src, dst)


def _import_take(bpy, task, args):
    """The armature of one take, imported into the (empty) open file."""
    from .import_acclaim import find_asf_for, import_asf_amc

    if task.path.lower().endswith(".amc"):
        asf = task.asf or find_asf_for(task.path)
        if asf is None:
            raise BSSegmentError(f"{task.path}: no skeleton found beside it (give --asf)")
        return import_asf_amc(bpy.context, asf, task.path, scale=args.import_scale, step=args.import_step,
                              rotation_mode=args.import_rotation)
    # the core's reader first: one reader's rules for both paths (a NaN, a Frame Time of 0, a short
    # row, more Frames: than rows are refused with the file and line, never taken by Blender's importer
    # as "ok" nor ended in its traceback)
    from ..bs_segment.io.bvh import read_bvh
    read_bvh(task.path)
    if not _bvh_importer(bpy):
        raise BSSegmentError(f"{task.path}: Blender's BVH importer (the io_anim_bvh add-on) is not available")
    before = set(bpy.data.objects)
    with _without_bom(task.path) as path:
        result = bpy.ops.import_anim.bvh(filepath=path, global_scale=args.import_scale,
                                         rotate_mode='NATIVE', update_scene_fps=True, update_scene_duration=True)
    new = [o for o in bpy.data.objects if o not in before and o.type == 'ARMATURE']
    if 'FINISHED' not in result or not new:
        raise BSSegmentError(f"{task.path}: Blender's BVH importer made no armature")
    return new[0]


@contextlib.contextmanager
def _without_bom(path):
    """``path``, or, when it starts with a UTF-8 byte-order mark (which the core's reader reads and
    Blender's importer calls "not a BVH file"), a copy without it in a temporary folder (never in
    --out, never beside the take), under the same name: the armature is named after the file."""
    with open(path, "rb") as fh:
        data = fh.read()
    if not data.startswith(b"\xef\xbb\xbf"):
        yield path
        return
    with tempfile.TemporaryDirectory(prefix="bs_segment-bvh-") as folder:
        copy = os.path.join(folder, os.path.basename(path))
        with open(copy, "wb") as fh:
            fh.write(data[3:])
        yield copy


def _importer_error(text):
    """The reason of an importer's error: Blender flattens its Python traceback into the operator's
    error; the last line (``Exception: This is not a BVH file``) says it."""
    lines = [line.strip() for line in text.splitlines() if line.strip() and not line.strip().startswith("Location:")]
    last = lines[-1] if lines else text.strip()
    return last.removeprefix("Error: ")


def _bvh_importer(bpy):
    """Whether ``bpy.ops.import_anim.bvh`` exists (enabling Blender's bundled add-on if needed)."""
    try:
        bpy.ops.import_anim.bvh.get_rna_type()
        return True
    except (KeyError, AttributeError):
        pass
    try:
        import addon_utils
        addon_utils.enable("io_anim_bvh", default_set=False)
        bpy.ops.import_anim.bvh.get_rna_type()
        return True
    except Exception:  # noqa: BLE001 - any failure means: no BVH importer here
        return False


def _save_copy(bpy, path, out_dir, inputs):
    """Save the open file as ``path`` through a temporary file beside it and a rename, by the
    output rule inside ``out_dir`` (no link on the way, never over an input)."""
    from .blend_file import save_blend
    make_folders(path, out_dir)
    output_files.check_output(path, inputs=inputs, label=".blend", within=out_dir)
    save_blend(bpy, path)


def _segment_take(bpy, task, args, out_dir, params, inputs=()):
    """``("ok", report)`` or ``("failed", one line)`` for one take, in this Blender process."""
    from .output import _py
    from .pipeline import SegmentFailed, segment_object

    bpy.ops.wm.read_homefile(use_empty=True)
    try:
        obj = _import_take(bpy, task, args)
        scene = bpy.context.scene
        outcome = segment_object(obj, scene, params, write=not args.no_blend)
        report = dict(_py(outcome.report))
        report["source"] = task.rel
        report["library"] = dict(task.library)
        report["vocabulary"] = file_summaries(task, outcome, args)
        if not args.no_blend:
            _save_copy(bpy, os.path.join(out_dir, blend_name(task.rel)), out_dir, inputs)
        return "ok", report
    except (SegmentFailed, BSSegmentError) as exc:
        return "failed", " ".join(str(exc).split())
    except RuntimeError as exc:   # an operator's error (Blender's importers report through it)
        return "failed", f"{task.path}: Blender's importer: {_importer_error(str(exc))}"
    except Exception as exc:  # noqa: BLE001 - any failure of one take is recorded, the run goes on
        return "failed", one_line(exc)
    finally:
        bpy.ops.wm.read_homefile(use_empty=True)


def file_summaries(task, outcome, args):
    """The clip summaries of a take as the core's library command makes them: from the file as
    the core reads it (its units, its joints' axes), the clips the Blender run cut.

    The imported action's channels are the file's motion in Blender's terms: the root in metres
    (times the import scale), each bone's rotation in its rest frame (``K^-1 M K``: the same
    angle, its axis turned, so rotation-vector components change sign or mix). The library's
    vocabulary is of the takes, whichever reader segmented them: one vocabulary for both paths.
    The action's rows are the file's every ``--import-step``-th frame; a take whose rows do not
    match the file's (an importer that dropped frames) is summarised from the action.
    """
    from types import SimpleNamespace

    from ..bs_segment.io import read_motion
    from .import_acclaim import find_asf_for

    segments = outcome.result.segments
    amc = task.path.lower().endswith(".amc")
    step = int(args.import_step) if amc else 1
    try:
        motion = read_motion(task.path, asf=(task.asf or find_asf_for(task.path)) if amc else None)
    except BSSegmentError:
        return clip_summaries(outcome.motion, segments)
    if -(-motion.n_frames // step) != outcome.motion.n_frames:
        return clip_summaries(outcome.motion, segments)
    rows = [SimpleNamespace(start=int(s.start) * step, end=min(motion.n_frames - 1, int(s.end) * step + step - 1))
            for s in segments]
    block = clip_summaries(motion, rows)
    for clip, s in zip(block["clips"], segments):       # the report's rows are the action's
        clip["start"], clip["end"] = int(s.start), int(s.end)
    return block


def run(args, out, err, params):
    """The ``--library`` form of the batch command; returns the exit status (0, 1, 2 or 130)."""
    import bpy

    from .batch import BadInput

    if not args.out:
        raise BadInput("--library needs --out DIR")
    if args.blend is not None or args.json or args.save or args.save_as or args.armature or args.import_files:
        raise BadInput("--library runs on its own files: leave out the .blend file, --json, --save, --save-as, "
                       "--armature and --import")
    preset = params.pop("preset")
    out_dir = os.path.abspath(args.out)
    if args.assets:
        _check_assets(args, out_dir)
    if os.path.isdir(out_dir) and not args.no_blend:
        try:
            _move_old_blends(out_dir)
        except (BSSegmentError, OSError) as exc:
            raise BadInput(f"--out {out_dir}: {' '.join(str(exc).split())}") from exc
    core_params = {"preset": preset, **params}

    def runner(tasks, on_result, check):
        inputs = output_files.Inputs([t.path for t in tasks] + sorted({t.asf for t in tasks if t.asf}))
        for task in tasks:
            check()
            status, payload = _segment_take(bpy, task, args, out_dir, core_params, inputs)
            on_result(task, status, payload)

    # "summaries": the clip summaries are the file's (file_summaries): a take an earlier version
    # summarised from the imported action is done again once, so the library has one vocabulary
    settings = {"via": "blender", "blend": not args.no_blend, "import_step": args.import_step,
                "import_scale": args.import_scale, "import_rotation": args.import_rotation, "summaries": "file"}
    needs = (lambda rel: []) if args.no_blend else (lambda rel: [blend_name(rel)])
    try:
        res = run_library(args.library, out_dir, asf=args.asf, preset=preset, overrides=params, jobs=1,
                          retry_failed=args.retry_failed, quiet=args.quiet, runner=runner, suffixes=BLEND_SUFFIXES,
                          settings_extra=settings, outputs=needs, progress=err)
    except BSSegmentError as exc:
        raise BadInput(str(exc)) from exc
    print(f"library {res.out}: {len(res.segmented)} segmented, {len(res.skipped)} skipped, {len(res.failed)} failed "
          f"in {res.seconds:.1f} s; index {os.path.join(res.out, 'index.jsonl')}", file=out)
    for take, error in res.failed:
        print(f"  failed {take}: {error}", file=out)
    if res.unwritten:
        print(f"bs_segment: error: {res.unwritten}: the reports written are in --out; run again once there is room",
              file=err)
    if args.assets and not res.interrupted and not res.unwritten:
        _assets(bpy, args, out_dir, out, err, settings)
    if res.interrupted:
        print("bs_segment: error: interrupted: finished takes are in the index; run again to go on", file=err)
    return res.exit_status



def _check_assets(args, out_dir):
    """--assets: its own outputs are checked before any work (exit 2 means nothing changed)."""
    from .asset_library import check_asset_outputs
    from .batch import BadInput
    from ..bs_segment.library.takes import find_takes
    try:
        _, takes = find_takes(args.library, asf=args.asf, exclude=out_dir, suffixes=BLEND_SUFFIXES)
        check_asset_outputs(out_dir, {blend_name(t.rel) for t in takes}, [t.path for t in takes])
    except BSSegmentError as exc:
        raise BadInput(str(exc)) from exc


def _assets(bpy, args, out_dir, out, err, settings):
    """The asset library of the segmented library (:mod:`.asset_library`)."""
    from .asset_library import ASSETS_FOLDER, ASSETS_NAME, write_asset_library
    from .batch import BadInput
    from ..bs_segment.library import read_index

    entries = read_index(os.path.join(out_dir, "index.jsonl"))
    inputs = output_files.Inputs([e["path"] for e in entries.values()] +
                                 sorted({e["asf"] for e in entries.values() if e.get("asf")}))
    try:
        clips, behaviors, fresh = write_asset_library(
            bpy, out_dir, lambda task: _import_take(bpy, task, args),
            lambda path: _save_copy(bpy, path, out_dir, inputs), inputs, settings=settings, progress=err)
    except (BSSegmentError, OSError) as exc:
        raise BadInput(" ".join(str(exc).split())) from exc
    folder = os.path.join(out_dir, ASSETS_FOLDER)
    print(f"asset library {os.path.join(folder, ASSETS_NAME)}: {clips} clip actions in {behaviors} catalogues"
          + ("" if fresh else " (unchanged: not rewritten)")
          + f"; add {folder} under Preferences > File Paths > Asset Libraries", file=out)
