# SPDX-License-Identifier: GPL-3.0-or-later
"""The library's clips as one Blender asset library (``--library SRC --out DIR --assets``).

Once every take is segmented and the library behaviours are grouped, every segmented take is
imported again (as the library command imported it) and each of its clips becomes an Action
asset holding only its frames (keys inside the clip, the clip's ends evaluated), its frame
range stored on the action (``use_frame_range``: it plays its frames, the take's numbers),
in the catalogue of its library behaviour, tagged with its take, its seconds, its cycle and
its kind. Names, layout and catalogues: :mod:`.asset_catalogs`. ``DIR/assets`` added under
*Preferences › File Paths › Asset Libraries* shows them in the Asset Browser; the Use Clip
operator (:mod:`.library_clip`) puts one on a rig.

A rerun whose clips, catalogues' ids and settings are the last run's (its fingerprint) and
whose asset file is the one it wrote (size and time) leaves the file as it is; the catalogue
file is written only when its text changes.
"""

import csv
import json
import os

from ..bs_segment import output_files
from ..bs_segment.errors import BSSegmentError
from ..bs_segment.library import read_index
from ..bs_segment.library.behaviors import BEHAVIORS_NAME, library_title
from . import compat
from .asset_catalogs import (ASSETS_FOLDER, ASSETS_NAME, CATALOG_NAME, STATE_NAME, asset_name, catalog_id,
                             catalog_lines, catalog_text, fingerprint, read_state, skeleton_titles, take_titles)

__all__ = ["ASSETS_FOLDER", "ASSETS_NAME", "CATALOG_NAME", "catalog_id", "check_asset_outputs", "asset_specs",
           "write_asset_library"]


def _rows(path):
    with open(path, encoding="utf-8", newline="") as fh:
        return list(csv.DictReader(fh))


def _read_text(path, label):
    """The text of ``path`` ('' when there is none); a file that does not read is refused (its
    catalogues would be lost)."""
    from ..bs_segment.errors import MotionFileError
    from ..bs_segment.io._text import read_file, read_lines
    try:
        read_lines(path)                # a text file (not binary, not a FIFO, UTF-8): else its reason
        return read_file(path, lambda fh: fh.read()).decode("utf-8")
    except MotionFileError as exc:
        if exc.reason in ("no such file", "empty file"):
            return ""
        raise BSSegmentError(f"{label} {exc}: it is not replaced (the user's catalogues would be lost)") from None
    except UnicodeDecodeError:
        raise BSSegmentError(f"{label} {path}: not UTF-8: it is not replaced (the user's catalogues would be "
                             "lost)") from None


def _paths(out_dir):
    folder = os.path.join(out_dir, ASSETS_FOLDER)
    return folder, os.path.join(folder, ASSETS_NAME), os.path.join(folder, CATALOG_NAME)


def check_asset_outputs(out_dir, rels, inputs=()):
    """Before any work: the asset library's files may be written in ``out_dir`` (no link, folder,
    FIFO; the user's catalogues readable). Raises BSSegmentError (one line)."""
    del rels            # the takes' .blend files live in DIR/takes: none can be the asset file
    folder, assets, cats = _paths(out_dir)
    if os.path.islink(folder) or (os.path.lexists(folder) and not os.path.isdir(folder)):
        raise BSSegmentError(f"asset folder {folder} is not a folder of the library's: refusing to write there")
    for path, label in ((cats, "asset catalogues"), (assets, "asset library"),
                        (os.path.join(out_dir, CATALOG_NAME), "asset catalogues"),
                        (os.path.join(out_dir, STATE_NAME), "asset library record")):
        if os.path.islink(path):
            raise BSSegmentError(f"{label} {path} is a symlink (to {os.readlink(path)}): refusing to write "
                                 f"through a link in {out_dir}")
        if os.path.isdir(os.path.dirname(path)):
            output_files.check_output(path, inputs=inputs, label=label, probe=False, within=out_dir)
    _read_text(cats, "asset catalogues")
    _read_text(os.path.join(out_dir, CATALOG_NAME), "asset catalogues")


def _report(out_dir, entry):
    try:
        with open(os.path.join(out_dir, entry["report"]), encoding="utf-8") as fh:
            return json.load(fh)
    except (OSError, ValueError, KeyError, TypeError):
        return {}


def asset_specs(out_dir):
    """``(specs, behaviors, skeletons)``: one dict per clip asset (what the asset file holds: its
    take, frames, name, catalogue, description and tags), the ``behaviors.csv`` rows and the
    skeletons' titles. No Blender data."""
    entries = read_index(os.path.join(out_dir, "index.jsonl"))
    clips = _rows(os.path.join(out_dir, "clips.csv"))
    behaviors = _rows(os.path.join(out_dir, BEHAVIORS_NAME))
    skeleton = {b["library_behavior"]: b["skeleton"] for b in behaviors}
    title = {b["library_behavior"]: library_title(b) for b in behaviors}
    group_kind = {b["library_behavior"]: b.get("kind") or "none" for b in behaviors}
    reports = {k: _report(out_dir, e) for k, e in entries.items() if e.get("status") == "ok"}
    joints = {}
    for rep in reports.values():
        block = rep.get("vocabulary") or {}
        if block.get("skeleton"):
            joints.setdefault(block["skeleton"], len(block.get("features") or ()) // 3)
    skeletons = skeleton_titles(entries, behaviors, joints)
    takes = take_titles(sorted({row["take"] for row in clips if row["take"] in reports}))
    specs = []
    for row in clips:
        name, take = row.get("library_behavior"), row["take"]
        e = entries.get(take)
        if not name or name not in skeleton or e is None or take not in reports:
            continue
        segs = reports[take].get("segments") or []
        k = int(row["clip"])
        kind = segs[k].get("kind") if k < len(segs) and isinstance(segs[k], dict) else None
        start, end = int(row["start"]), int(row["end"])
        cycle = row.get("cycle_seconds")
        specs.append({
            "take": take, "path": e["path"], "asf": e.get("asf"), "preset": e["preset"], "sha256": e.get("sha256"),
            "asf_sha256": e.get("asf_sha256"), "start": start, "end": end,
            "name": asset_name(takes[take], k, kind),
            "catalog": catalog_id(skeleton[name], name),
            "description": (f"{title[name]}: clip {k} of {take}, frames {start}-{end}, {row['seconds']} s"
                            + (f", cycle {cycle} s" if cycle else "")),
            "tags": [f"take:{take}", f"seconds:{float(row['seconds']):.1f}",
                     f"cycle:{float(cycle):.2f}" if cycle else "cycle:none", f"behavior:{name}",
                     f"kind:{group_kind[name]}", f"clip kind:{kind or 'none'}"]})
    return specs, behaviors, skeletons


def _unchanged(state, assets, digest):
    """Whether the asset file is the one the last run wrote for the same fingerprint."""
    try:
        st = os.stat(assets)
    except OSError:
        return False
    return (state.get("fingerprint") == digest and state.get("size") == st.st_size
            and state.get("mtime_ns") == st.st_mtime_ns)


def write_asset_library(bpy, out_dir, import_take, save_copy, inputs, settings=None, progress=None):
    """Build and save the asset library of the segmented library in ``out_dir/assets``.

    ``import_take(task)`` imports one take into the open (empty) file and returns its armature;
    ``save_copy(path)`` saves the open file there by the output rule; ``settings``: what else
    decides the file (the importer's options). Returns ``(clips, behaviours, written)``,
    ``written`` False when the asset file was left as it was. A take that no longer imports is
    left out (named on ``progress``).
    """
    from ..bs_segment import __version__
    from ..bs_segment.library.folder import make_folders

    folder, assets, cats = _paths(out_dir)
    state = read_state(out_dir)
    old_cats = os.path.join(out_dir, CATALOG_NAME)        # before the asset folder (an earlier version)
    cats_now = _read_text(cats, "asset catalogues")
    lines = catalog_lines(cats_now or _read_text(old_cats, "asset catalogues"))
    specs, behaviors, skeletons = asset_specs(out_dir)
    text, written = catalog_text(behaviors, skeletons, lines, state.get("catalogs") or {})
    digest = fingerprint(specs, dict(settings or {}, version=__version__, blender=bpy.app.version_string))
    make_folders(cats, out_dir)
    if text != cats_now:
        output_files.write_text(cats, text, inputs=inputs, label="asset catalogues", within=out_dir)
    made = len(specs)
    fresh = not _unchanged(state, assets, digest)
    if fresh:
        made = _build(bpy, specs, import_take, progress)
        save_copy(assets)
        bpy.ops.wm.read_homefile(use_empty=True)
    st = os.stat(assets)
    state = {"fingerprint": digest, "size": st.st_size, "mtime_ns": st.st_mtime_ns, "catalogs": written,
             "clips": made}
    output_files.write_text(os.path.join(out_dir, STATE_NAME), json.dumps(state, indent=1, sort_keys=True) + "\n",
                            inputs=inputs, label="asset library record", within=out_dir)
    # an earlier version's layout (the asset file and catalogues beside the index): named as ours, but
    # nothing records them as the library's, so they stay and the run says so
    for old in (os.path.join(out_dir, ASSETS_NAME), old_cats):
        if os.path.lexists(old) and progress is not None:
            progress.write(f"note: asset library: {old} is left as it is (the layout before {ASSETS_FOLDER}/); "
                           f"remove it once Blender's asset library is {folder}\n")
    return state.get("clips", made), len(behaviors), fresh


def _build(bpy, specs, import_take, progress):
    """The clip actions of ``specs`` in the open (emptied) file; returns how many were made."""
    from .clips import _clip_keys, _set_keys
    from ..bs_segment.library.worker import Task

    made = 0
    bpy.ops.wm.read_homefile(use_empty=True)
    by_take = {}
    for s in specs:
        by_take.setdefault(s["take"], []).append(s)
    for take in sorted(by_take):
        first = by_take[take][0]
        task = Task(path=first["path"], rel=take, asf=first["asf"], fps=None, preset=first["preset"], overrides={})
        before = {"objects": set(bpy.data.objects), "actions": set(bpy.data.actions),
                  "armatures": set(bpy.data.armatures)}
        try:
            obj = import_take(task)
        except Exception as exc:  # noqa: BLE001 - one take that no longer imports is left out
            if progress is not None:
                progress.write(f"warning: asset library: {take} left out ({' '.join(str(exc).split())})\n")
            continue
        source = obj.animation_data.action if obj.animation_data else None
        fcurves = compat.action_fcurves(source, compat.object_slot(obj))
        for s in by_take[take]:
            start, end = s["start"], s["end"]
            action, _slot, new_curves = compat.new_action_for(obj.name, s["name"])
            for fc in fcurves:
                dst = compat.new_fcurve(new_curves, fc.data_path, fc.array_index, fc.group.name if fc.group else "")
                dst.extrapolation = fc.extrapolation
                _set_keys(dst, _clip_keys(fc, start, end))
            action.use_frame_range = True
            action.frame_start = start
            action.frame_end = max(end, start + 1)
            action.use_fake_user = True
            action.asset_mark()
            data = action.asset_data
            data.catalog_id = s["catalog"]
            data.description = s["description"]
            for tag in s["tags"]:
                data.tags.new(tag, skip_if_exists=True)
            made += 1
        # only the clip actions stay: the imported rig, its data and its action go
        for kind in ("objects", "armatures"):
            for block in [b for b in getattr(bpy.data, kind) if b not in before[kind]]:
                getattr(bpy.data, kind).remove(block)
        if source is not None and source not in before["actions"]:
            bpy.data.actions.remove(source)
    return made
