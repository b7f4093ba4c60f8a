"""Finding a library's takes: files or folders walked recursively, with their skeletons."""

from __future__ import annotations

import hashlib
import os
from dataclasses import dataclass

from ..errors import BSSegmentError
from ..io._text import read_file
from .lock import LOCK_NAME

__all__ = ["TAKE_SUFFIXES", "Take", "find_takes", "file_sha256"]

TAKE_SUFFIXES = (".amc", ".bvh", ".npy", ".csv")


@dataclass(frozen=True)
class Take:
    """One motion file of the library: absolute ``path``, ``rel`` (posix, from the common folder)."""

    path: str
    rel: str
    asf: str | None = None


def find_takes(sources, *, asf=None, exclude=None, suffixes=TAKE_SUFFIXES):
    """Every take under ``sources`` (files or folders, recursive), sorted, and the folder their
    ``rel`` paths start from: the common folder of the source folders (and of the files' folders).

    Files whose names end with one of ``suffixes`` are takes. Hidden files and folders and the
    ``exclude`` folder (the output) are not walked into.
    An ``.amc`` file takes ``asf`` when given, else the ``<subject>.asf`` beside it (None when
    there is none: the take then fails with the reader's message).

    Raises
    ------
    BSSegmentError
        A source that does not exist, a file of an unsupported type, or no take at all.
    """
    exclude = os.path.realpath(exclude) if exclude else None
    files, tops = [], []
    for src in sources:
        p = os.path.abspath(os.fspath(src))
        tops.append(p if os.path.isdir(p) else os.path.dirname(p))
        if os.path.isdir(p):
            for folder, dirs, names in os.walk(p):
                # another library's output folder (it holds the lock a run leaves) holds no take:
                # its clips.csv and behaviors.csv would be read as array takes
                dirs[:] = sorted(d for d in dirs if not d.startswith(".")
                                 and os.path.realpath(os.path.join(folder, d)) != exclude
                                 and not os.path.isfile(os.path.join(folder, d, LOCK_NAME)))
                files += [os.path.join(folder, n) for n in sorted(names)
                          if not n.startswith(".") and n.lower().endswith(suffixes)]
        elif os.path.isfile(p):
            if not p.lower().endswith(suffixes):
                raise BSSegmentError(f"{src}: not a take (use {', '.join(suffixes)} files or folders)")
            files.append(p)
        else:
            raise BSSegmentError(f"{src}: no such file or folder")
    seen, unique = set(), []
    for f in files:
        key = os.path.realpath(f)
        if key not in seen:
            seen.add(key)
            unique.append(f)
    if not unique:
        raise BSSegmentError(f"no takes ({', '.join(suffixes)}) in {', '.join(map(str, sources))}")
    root = os.path.commonpath(tops)
    skeleton = os.path.abspath(asf) if asf else None
    takes = []
    for f in unique:
        rel = os.path.relpath(f, root).replace(os.sep, "/")
        take_asf = None
        if f.lower().endswith(".amc"):
            take_asf = skeleton or _sibling_asf(f)
        takes.append(Take(path=f, rel=rel, asf=take_asf))
    takes.sort(key=lambda t: t.rel)
    return root, takes


def _sibling_asf(amc_path):
    from ..io import _sibling_asf as sibling
    return sibling(amc_path)


def file_sha256(path, chunk=1 << 20):
    """Hex SHA-256 of a file's bytes (a MotionFileError for what is not a readable regular file)."""
    def digest(fh):
        h = hashlib.sha256()
        for block in iter(lambda: fh.read(chunk), b""):
            h.update(block)
        return h.hexdigest()
    return read_file(path, digest)
