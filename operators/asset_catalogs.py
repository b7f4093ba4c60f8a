# SPDX-License-Identifier: GPL-3.0-or-later
"""What the asset library holds, before any Blender data: its layout, the clips' asset names,
the catalogue file (the user's renames kept) and the fingerprint that tells a rerun nothing
changed. No ``bpy`` here.

Layout inside the library's output folder ``DIR``:

- ``DIR/assets/`` (:data:`ASSETS_FOLDER`), the folder to add under *Preferences › File Paths ›
  Asset Libraries*: only the asset file (:data:`ASSETS_NAME`) and Blender's catalogue file
  (:data:`CATALOG_NAME`), so Blender's indexer opens one file;
- ``DIR/takes/`` the per-take .blend files (:mod:`.library`);
- ``DIR/asset_library.json`` (:data:`STATE_NAME`): what the last run wrote (the asset file's
  fingerprint, size and time; each catalogue's name as written), outside the asset folder.

Names. A catalogue per skeleton, named by its file and joints (``86 (28 joints)``), and in it a
catalogue per library behaviour, ``<skeleton>/<Kind> L7``, their ids derived from the skeleton's
id and the behaviour (stable across runs). An asset is named by its take and clip and the clip's own kind
(``86_01 clip 3 · Walk``, ``S1 Walking 2 clip 0 · Walk``), never by its group: a clip that
changes group keeps its name; the take's path is in its description.

A catalogue renamed in the Asset Browser (Blender rewrites the file: same id, new name) keeps
the user's name: a catalogue line of ours whose name is not the one this module last wrote is
the user's. Lines of other ids (catalogues the user added) are kept as they were.
"""

import hashlib
import json
import os
import re
import uuid

from ..bs_segment.library.behaviors import library_title

__all__ = ["ASSETS_FOLDER", "ASSETS_NAME", "CATALOG_NAME", "STATE_NAME", "catalog_id", "take_titles",
           "asset_name", "skeleton_titles", "catalog_lines", "catalog_text", "fingerprint", "read_state"]

ASSETS_FOLDER = "assets"
#: The asset library's .blend inside :data:`ASSETS_FOLDER`.
ASSETS_NAME = "library_assets.blend"
#: Blender's catalogue definition file, beside it.
CATALOG_NAME = "blender_assets.cats.txt"
#: What the last run wrote, in the output folder (not the asset folder).
STATE_NAME = "asset_library.json"
#: Bytes of an ID name Blender keeps (63 in 4.2-4.5).
NAME_BYTES = 63
_NAMESPACE = uuid.UUID("1b0e7c52-5a3c-4a4e-9d0c-6f2f8e3b9a10")
_HEADER = ["# This is an Asset Catalog Definition file for Blender.", "#",
           "# Written by Behavior String: one catalogue per library behaviour (a name changed in the",
           "# Asset Browser is kept); the other lines (catalogues added there) are kept as they were.", "",
           "VERSION 1", ""]


def catalog_id(skeleton, name):
    """The catalogue UUID of library behaviour ``name`` of ``skeleton`` (stable across runs)."""
    return str(uuid.uuid5(_NAMESPACE, f"{skeleton}/{name}"))


def _short(stem):
    """A file stem as a person reads it: ``S1_walking_2`` -> ``S1 Walking 2``; a stem without
    letters (``86_01``, CMU's subject_take) is kept."""
    if not re.search(r"[A-Za-z]", stem):
        return stem
    words = [w for w in re.split(r"[_\s]+", stem) if w]
    return " ".join(w.capitalize() if w.islower() else w for w in words)


def take_titles(keys):
    """The short title of each take key (``lib2/S1_walking_2.bvh`` -> ``S1 Walking 2``); two takes
    of one title get their folder's name after it."""
    short = {k: _short(os.path.splitext(os.path.basename(k))[0]) for k in keys}
    count = {}
    for v in short.values():
        count[v] = count.get(v, 0) + 1
    out = {}
    for k, v in short.items():
        folder = os.path.dirname(k)
        out[k] = f"{v} ({folder})" if count[v] > 1 and folder else (v if count[v] == 1 else k)
    return out


def asset_name(title, clip, kind):
    """The asset name of clip ``clip`` of a take: ``<title> clip <n> · <Kind>`` (no group label),
    the title cut to keep within Blender's name length."""
    from ..bs_segment.kinds import kind_title
    tail = f" clip {clip}" + (f" · {kind_title(kind)}" if kind else "")
    room = NAME_BYTES - len(tail.encode("utf-8"))
    head = title
    while len(head.encode("utf-8")) > room:
        head = head[:-2] + "…"
    return head + tail


def skeleton_titles(entries, behaviors, joints):
    """A name a person knows for each skeleton: its .asf file's stem (else its first take's
    folder or stem) and its joints, ``86 (28 joints)``; ``joints``: joints by skeleton id."""
    out = {}
    for skeleton in sorted({b["skeleton"] for b in behaviors}):
        takes = sorted({b["typical_take"] for b in behaviors if b["skeleton"] == skeleton})
        e = entries.get(takes[0]) if takes else None
        if e and e.get("asf"):
            stem = os.path.splitext(os.path.basename(e["asf"]))[0]
        elif e:
            stem = os.path.basename(os.path.dirname(takes[0])) or os.path.splitext(os.path.basename(takes[0]))[0]
        else:
            stem = skeleton
        n = joints.get(skeleton)
        out[skeleton] = f"{stem} ({n} joints)" if n else stem
    if len(set(out.values())) < len(out):        # two skeletons, one name: their ids tell them apart
        out = {s: f"{t} {s}" for s, t in out.items()}
    return out


def _parse(line):
    uid, _, rest = line.partition(":")
    path, _, simple = rest.partition(":")
    return uid.strip(), path, simple


def catalog_lines(text):
    """The catalogue lines of a catalogue file's text (no comments, no VERSION line)."""
    return [t.strip() for t in text.splitlines()
            if t.strip() and not t.lstrip().startswith("#") and not t.startswith("VERSION")]


def _older_default(line):
    """Whether a line is as an earlier version wrote it (``<skeleton id>/<Kind> L3``, its id from
    the skeleton and the name's last word): not a user's rename."""
    uid, path, _ = _parse(line)
    skeleton, _, name = path.rpartition("/")
    label = name.rsplit(" ", 1)[-1]
    return bool(skeleton) and uid in (catalog_id(skeleton, label), catalog_id(skeleton, name))


def catalog_text(behaviors, skeletons, lines, written):
    """``(text, written)``: the catalogue file for ``behaviors`` and what this run wrote.

    Parameters
    ----------
    behaviors : list of dict
        ``behaviors.csv`` rows.
    skeletons : dict
        The skeletons' titles (:func:`skeleton_titles`).
    lines : list of str
        The catalogue lines in the file now (:func:`catalog_lines`).
    written : dict
        Each catalogue id's name as the last run wrote it (``STATE_NAME``).
    """
    ours, parent_of = {}, {}
    for b in behaviors:         # the skeleton's catalogue (a real one: Blender would make it and mark it unsaved)
        parent = catalog_id(b["skeleton"], "")
        ours.setdefault(parent, skeletons[b["skeleton"]])
        uid = catalog_id(b["skeleton"], b["library_behavior"])
        ours[uid] = f"{skeletons[b['skeleton']]}/{library_title(b)}"
        parent_of[uid] = (parent, library_title(b))
    kept, renamed = [], {}
    for line in lines:
        uid, path, _simple = _parse(line)
        if uid in ours or uid in written or _older_default(line):
            before = written.get(uid)
            if (path != before) if before is not None else not _older_default(line):
                renamed[uid] = line             # the user's name for it
            continue
        kept.append(line)
    out, now = list(kept), {}
    for uid, (parent, title) in parent_of.items():      # a new behaviour of a skeleton the user renamed
        if uid not in renamed and parent in renamed:
            ours[uid] = f"{_parse(renamed[parent])[1]}/{title}"
    for uid, path in ours.items():
        if uid in renamed:
            out.append(renamed.pop(uid))
            now[uid] = written.get(uid, path)
        else:
            out.append(f"{uid}:{path}:{path.replace('/', '-')}")
            now[uid] = path
    for uid, line in renamed.items():          # a renamed catalogue whose behaviour is gone: the user's
        out.append(line)
    return "\n".join(_HEADER + out) + "\n", now


def fingerprint(specs, settings):
    """A hash of everything the asset file holds (``specs``: one dict per clip asset) and how it is
    made (``settings``: importer options, versions)."""
    text = json.dumps({"specs": specs, "settings": settings}, sort_keys=True)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def read_state(out_dir):
    """What the last run wrote (``STATE_NAME``), ``{}`` when there is none or it does not read."""
    path = os.path.join(out_dir, STATE_NAME)
    if not os.path.isfile(path) or os.path.islink(path):       # a FIFO would block, a link is not ours
        return {}
    try:
        with open(path, encoding="utf-8") as fh:
            state = json.load(fh)
        return state if isinstance(state, dict) else {}
    except (OSError, ValueError):
        return {}
