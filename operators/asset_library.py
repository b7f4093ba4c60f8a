# SPDX-License-Identifier: GPL-3.0-or-later
"""The library's clips as one Blender asset library (``--library SRC --out DIR --assets``).

Once every take is segmented and the library behaviours are grouped, every segmented take is
imported again (as the library command imported it) and each of its clips becomes an Action
asset holding only its frames (keys inside the clip, the clip's ends evaluated; its frame
range the clip's), in the catalogue of its library behaviour, named by its kind
(``<skeleton>/Walk L7``, or ``<skeleton>/L7`` without one), tagged with its take, its seconds,
its cycle and its kind. They are saved in ``DIR/ASSETS_NAME`` beside the
catalogue file ``blender_assets.cats.txt``, so ``DIR`` added under *Preferences › File Paths
› Asset Libraries* shows them in the Asset Browser, one catalogue per behaviour. Catalogue
ids are derived from the skeleton and the behaviour's name, so a rerun keeps them, and knows
them from the catalogues a user added in that file (kept as they were).
"""

import csv
import os
import uuid

from ..bs_segment import output_files
from ..bs_segment.library import read_index
from ..bs_segment.library.behaviors import BEHAVIORS_NAME, library_title
from . import compat

__all__ = ["ASSETS_NAME", "CATALOG_NAME", "catalog_id", "check_asset_outputs", "write_asset_library"]

#: The asset library's .blend inside the output folder.
ASSETS_NAME = "library_assets.blend"
#: Blender's catalogue definition file, beside it.
CATALOG_NAME = "blender_assets.cats.txt"
_NAMESPACE = uuid.UUID("1b0e7c52-5a3c-4a4e-9d0c-6f2f8e3b9a10")


def catalog_id(skeleton, name):
    """The catalogue UUID of library behaviour ``name`` of ``skeleton`` (stable across runs)."""
    return str(uuid.uuid5(_NAMESPACE, f"{skeleton}/{name}"))


def _rows(path):
    with open(path, encoding="utf-8", newline="") as fh:
        return list(csv.DictReader(fh))


def _ours(line):
    """Whether a catalogue line is one this module writes: its id is derived from its skeleton and
    library behaviour, the last word of its name (``Walk L3`` or ``L3``: the kind may change, the id
    does not)."""
    uid, _, rest = line.partition(":")
    path = rest.partition(":")[0]
    skeleton, _, name = path.rpartition("/")
    label = name.rsplit(" ", 1)[-1]
    return bool(skeleton) and uid.strip() in (catalog_id(skeleton, label), catalog_id(skeleton, name))


def _users_catalogs(path):
    """The catalogue lines of ``path`` that are not ours (a user's, added in the Asset Browser, which
    writes this file once the folder is an asset library), in their order; [] for no file."""
    from ..bs_segment.errors import BSSegmentError, MotionFileError
    from ..bs_segment.io._text import read_lines
    try:
        lines = read_lines(path)
    except MotionFileError as exc:
        if exc.reason in ("no such file", "empty file"):
            return []
        raise BSSegmentError(f"asset catalogues {exc}: it is not replaced (the user's catalogues would be lost)") \
            from None
    return [text.strip() for _n, text in lines
            if text.strip() and not text.lstrip().startswith("#") and not text.startswith("VERSION")
            and not _ours(text)]


def _catalog_text(behaviors, kept=()):
    lines = ["# This is an Asset Catalog Definition file for Blender.", "#",
             "# Written by Behavior String: one catalogue per library behaviour; the other lines",
             "# (catalogues added in the Asset Browser) are kept as they were.", "", "VERSION 1", "", *kept]
    for b in behaviors:
        path = f"{b['skeleton']}/{library_title(b)}"
        lines.append(f"{catalog_id(b['skeleton'], b['library_behavior'])}:{path}:{path.replace('/', '-')}")
    return "\n".join(lines) + "\n"


def check_asset_outputs(out_dir, rels, inputs=()):
    """Before any work: the asset library's two files may be written in ``out_dir`` (no link, folder,
    FIFO; the user's catalogues readable), and no take's .blend is the asset file (``rels``: the
    takes' .blend names). Raises BSSegmentError (one line)."""
    from ..bs_segment.errors import BSSegmentError
    if ASSETS_NAME in rels:
        raise BSSegmentError(f"a take's .blend would be {ASSETS_NAME}, the asset library's name: rename the take")
    if not os.path.isdir(out_dir):
        return                          # made by the run: nothing in it yet
    for name, label in ((CATALOG_NAME, "asset catalogues"), (ASSETS_NAME, "asset library")):
        path = os.path.join(out_dir, name)
        if os.path.islink(path):
            raise BSSegmentError(f"{label} {path} is a symlink (to {os.readlink(path)}): refusing to write "
                                 f"through a link in {out_dir}")
        output_files.check_output(path, inputs=inputs, label=label, probe=False, within=out_dir)
    _users_catalogs(os.path.join(out_dir, CATALOG_NAME))


def write_asset_library(bpy, out_dir, import_take, save_copy, inputs, progress=None):
    """Build and save the asset library of the segmented library in ``out_dir``.

    ``import_take(task)`` imports one take into the open (empty) file and returns its armature;
    ``save_copy(path)`` saves the open file there by the output rule. Returns ``(clips,
    behaviours)`` written. A take that no longer imports is left out (named on ``progress``).
    """
    from .clips import _clip_keys, _set_keys
    from ..bs_segment.library.worker import Task

    kept = _users_catalogs(os.path.join(out_dir, CATALOG_NAME))
    entries = read_index(os.path.join(out_dir, "index.jsonl"))
    clips = _rows(os.path.join(out_dir, "clips.csv"))
    behaviors = _rows(os.path.join(out_dir, BEHAVIORS_NAME))
    skeleton = {b["library_behavior"]: b["skeleton"] for b in behaviors}
    title = {b["library_behavior"]: library_title(b) for b in behaviors}
    kind_of = {b["library_behavior"]: b.get("kind") or "none" for b in behaviors}
    by_take = {}
    for row in clips:
        if row.get("library_behavior"):
            by_take.setdefault(row["take"], []).append(row)
    made = 0
    bpy.ops.wm.read_homefile(use_empty=True)
    for take in sorted(by_take):
        e = entries.get(take)
        if e is None or e.get("status") != "ok":
            continue
        task = Task(path=e["path"], rel=take, asf=e.get("asf"), fps=None, preset=e["preset"], overrides={})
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
        stem = os.path.splitext(take)[0]
        for row in by_take[take]:
            start, end = int(row["start"]), int(row["end"])
            name = row["library_behavior"]
            action, _slot, new_curves = compat.new_action_for(obj.name, f"{stem} clip {row['clip']} {title[name]}")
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
            data.catalog_id = catalog_id(skeleton[name], name)
            data.description = (f"{title[name]}: clip {row['clip']} of {take}, frames {start}-{end}, {row['seconds']} s"
                                + (f", cycle {row['cycle_seconds']} s" if row.get("cycle_seconds") else ""))
            for tag in (f"take:{take}", f"seconds:{float(row['seconds']):.1f}",
                        f"cycle:{float(row['cycle_seconds']):.2f}" if row.get("cycle_seconds") else "cycle:none",
                        f"behavior:{name}", f"kind:{kind_of[name]}"):
                data.tags.new(tag, skip_if_exists=True)
            made += 1
        # only the clip actions stay: the imported rig, its data and its action go
        for kind in ("objects", "armatures"):
            for block in [b for b in getattr(bpy.data, kind) if b not in before[kind]]:
                getattr(bpy.data, kind).remove(block)
        if source is not None and source not in before["actions"]:
            bpy.data.actions.remove(source)
    output_files.write_text(os.path.join(out_dir, CATALOG_NAME), _catalog_text(behaviors, kept), inputs=inputs,
                            label="asset catalogues", within=out_dir)
    save_copy(os.path.join(out_dir, ASSETS_NAME))
    bpy.ops.wm.read_homefile(use_empty=True)
    return made, len(behaviors)
