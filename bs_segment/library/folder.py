"""The output folder is the library's own: empty, or holding what an earlier run wrote.

Checked before any work (:func:`check_out_folder`): a folder that holds files but no index
of the library's schema (an empty one beside the lock; the lock alone only with the library's
temporary files), or whose index, clip table,
behaviour table or vocabulary is a link, not a regular file, or not the library's, is
refused with one line. What is
written inside it afterwards follows :mod:`bs_segment.output_files` with ``within`` the
folder: never through a link, never over an input.
"""

from __future__ import annotations

import json
import os
import stat

from ..errors import BSSegmentError
from ..output_files import OutputFileError, check_within
from .behaviors import BEHAVIOR_COLUMNS, BEHAVIORS_NAME, OLD_BEHAVIOR_COLUMNS, VOCABULARY_NAME, VOCABULARY_SCHEMA
from .index import CLIP_COLUMNS, CLIPS_NAME, INDEX_NAME, INDEX_SCHEMA, OLD_CLIP_COLUMNS
from .lock import LOCK_NAME

__all__ = ["check_out_folder", "make_folders"]

#: The bytes of the index read to find its schema.
_HEAD = 1 << 16


def _regular(path):
    """lstat of ``path`` when it is a regular file (not a link), None when missing; else raises."""
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        return None
    if stat.S_ISLNK(st.st_mode):
        raise _refuse(path, f"is a symlink (to {os.readlink(path)})")
    if not stat.S_ISREG(st.st_mode):
        raise _refuse(path, "is not a regular file")
    return st


def _refuse(path, what):
    folder = os.path.dirname(path)
    return BSSegmentError(f"--out {folder}: its {os.path.basename(path)} {what}: the library writes only "
                          "its own files there; give an empty folder or one an earlier run wrote")


def _head(path):
    fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOFOLLOW", 0))
    try:
        return os.read(fd, _HEAD)
    finally:
        os.close(fd)


def _has_schema(path, schema=INDEX_SCHEMA):
    for raw in _head(path).splitlines():
        try:
            e = json.loads(raw.decode("utf-8"))
        except (ValueError, RecursionError):      # RecursionError: a line nested deeper than json reads
            continue
        if isinstance(e, dict) and e.get("schema") == schema:
            return True
    return False


def _header_in(*headers):
    def check(path):
        return _head(path).split(b"\n", 1)[0] in {",".join(h).encode() for h in headers}
    return check


#: The library's other files in ``--out`` and how each is known as its own (the index is
#: checked apart: an interrupted first run may leave the lock without it).
_OWN_FILES = {
    CLIPS_NAME: ("clip table", _header_in(CLIP_COLUMNS, OLD_CLIP_COLUMNS)),
    BEHAVIORS_NAME: ("behaviour table", _header_in(BEHAVIOR_COLUMNS, OLD_BEHAVIOR_COLUMNS)),
    VOCABULARY_NAME: ("vocabulary", lambda path: not _head(path) or _has_schema(path, VOCABULARY_SCHEMA)),
}


def check_out_folder(out):
    """Refuse ``out`` (BSSegmentError, one line) unless the library may write there."""
    if not os.path.lexists(out):
        return
    if not os.path.isdir(out):
        raise BSSegmentError(f"--out {out}: not a folder")
    try:
        names = os.listdir(out)
    except OSError as exc:
        raise BSSegmentError(f"--out {out}: cannot be read ({exc.strerror or exc})") from None
    if not names:
        return
    index, lock = os.path.join(out, INDEX_NAME), os.path.join(out, LOCK_NAME)
    try:
        index_st = _regular(index)
        has_lock = _regular(lock) is not None
        if index_st is None and not (has_lock and all(n.startswith(".bs_segment-") for n in names)):
            raise BSSegmentError(f"--out {out}: holds files the library did not write (no {INDEX_NAME}): "
                                 "give an empty folder or one an earlier run wrote")
        own = []
        for name, (what, ours) in _OWN_FILES.items():
            path = os.path.join(out, name)
            if _regular(path) is not None:
                if not ours(path):
                    raise _refuse(path, f"is not the library's {what}")
                own.append(name)
        # An index is the library's by its schema line. Without one (empty: a run of no takes yet;
        # damaged) only beside the lock and a table of the library's; a lock alone (a first run
        # stopped before its index) only with the library's temporary files: a stale lock vouches
        # for nothing else.
        if index_st is not None and not (_has_schema(index) or (has_lock and (own or index_st.st_size == 0))):
            raise _refuse(index, f"is not the library's (no {INDEX_SCHEMA} line)")
    except OSError as exc:
        raise BSSegmentError(f"--out {out}: cannot be read ({exc.strerror or exc})") from None


def make_folders(path, out):
    """Make the folders of ``path`` below ``out``, none of them through a link (OutputFileError)."""
    folder = os.path.dirname(os.path.abspath(path))
    check_within(folder, out, "folder")
    rel = os.path.relpath(folder, os.path.abspath(out))
    here = os.path.abspath(out)
    for part in ([] if rel == "." else rel.split(os.sep)):
        here = os.path.join(here, part)
        if os.path.islink(here) or (os.path.lexists(here) and not os.path.isdir(here)):
            raise OutputFileError(f"folder {here} is not a folder of the library's: refusing to write there")
        if not os.path.lexists(here):
            try:
                os.mkdir(here)
            except FileExistsError:
                pass
            except OSError as exc:
                raise OutputFileError(f"folder {here}: cannot be made ({exc.strerror or exc})") from None
