"""A take's key in the index: the same take whatever the command line that named it.

A take is first known by its path from the sources' common folder (``86_01.amc``), which
depends on how the sources were given: ``--library lib`` and ``--library lib lib2`` name the
same file ``86_01.amc`` and ``lib/86_01.amc``. So a take found under a path the index does not
hold is matched to an earlier line by its content (the SHA-256 of the take and of its skeleton,
the file's size first, so only candidates are read): the take keeps that line's key, its
report, its clips and their names, and its line takes the file's current path. A file moved or
renamed is the same take; two files with the same bytes found in one run are two takes.

An index written before this rule may hold one take twice (``86_01.amc`` and
``lib/86_01.amc``): a line not found in this run whose content is a take's of this run, and
whose key is that take's seen from another folder (one key ends with the other), is dropped
(:func:`match_takes` returns it), so the take is counted once. Files of the same bytes under
other names stay takes of their own.
"""

from __future__ import annotations

import dataclasses
import os

from ..errors import BSSegmentError
from .takes import file_sha256

__all__ = ["match_takes"]


def match_takes(takes, previous, asf_hash):
    """``(takes, dropped, hashes)``: ``takes`` with each one's ``rel`` the key of the earlier
    line it is (its own path when it is new), the keys of earlier lines that are copies of
    this run's takes, and the SHA-256 of each take read to know it (by path).

    ``previous``: the earlier index lines by key; ``asf_hash(take)``: the take's skeleton's
    hash (None without one). A take that cannot be read keeps its path (its run says why).
    """
    current = {t.rel for t in takes}
    unclaimed = {k: e for k, e in previous.items() if k not in current and e.get("sha256")}
    hashes = {}
    if not unclaimed:
        return list(takes), [], hashes
    sizes = {e.get("size") for e in unclaimed.values()}

    def content(take):
        """The take's (sha256, asf sha256, size), or None when it is no candidate or unreadable."""
        try:
            size = os.stat(take.path).st_size
            if size not in sizes:
                return None
            if take.path not in hashes:
                hashes[take.path] = file_sha256(take.path)
            return hashes[take.path], asf_hash(take), size
        except (OSError, BSSegmentError):
            return None

    out, contents = [], {}
    for t in takes:
        c = contents[t.rel] = content(t)
        if t.rel in previous or c is None:
            out.append(t)
            continue
        same = [k for k, e in unclaimed.items() if (e["sha256"], e.get("asf_sha256"), e.get("size")) == c]
        if not same:
            out.append(t)
            continue
        # the line of the same file name first (the take moved to another folder), then by key
        same.sort(key=lambda k: (os.path.basename(k) != os.path.basename(t.rel), k))
        key = same[0]
        del unclaimed[key]
        out.append(dataclasses.replace(t, rel=key))
    present = {}                    # each content's paths: as found now, and its key
    for found, kept in zip(takes, out):
        c = contents[found.rel]
        if c is not None:
            present.setdefault(c, []).extend({found.rel, kept.rel})
    dropped = sorted(k for k, e in unclaimed.items()
                     if any(_one_path(k, rel) for rel in present.get((e["sha256"], e.get("asf_sha256"), e.get("size")),
                                                                   ())))
    out.sort(key=lambda t: t.rel)
    return out, dropped, hashes


def _one_path(a, b):
    """Whether keys ``a`` and ``b`` name one file from two folders (``86_01.amc`` and
    ``lib/86_01.amc``): one ends with the other."""
    return a == b or a.endswith("/" + b) or b.endswith("/" + a)
