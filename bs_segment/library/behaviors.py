"""Library behaviours: the clips of every take grouped into one vocabulary
(:mod:`bs_segment.vocabulary`), their names kept across runs, and the files that hold them.

- ``clips.csv`` gains each clip's ``library_behavior`` (``L7``);
- ``behaviors.csv`` (:data:`BEHAVIOR_COLUMNS`): one row per library behaviour: its name, its
  skeleton, how many clips and takes, total seconds, median cycle, its most typical clip and its
  kind (``bs_segment.kinds``: the kind of more than half its clips' seconds, else empty);
- ``vocabulary.jsonl`` (schema :data:`VOCABULARY_SCHEMA`): one line per clip with its
  embedding, which ``bs-segment similar`` reads.

The grouping runs in the parent once every take is back (whatever ran the takes: the
process pool, Dask or Blender), from the clip summaries each take's report holds.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
from dataclasses import dataclass, field

import numpy as np

from ..errors import BSSegmentError, MotionFileError
from ..io._text import read_file
from ..output_files import write_text
from .. import vocabulary as voc

__all__ = ["BEHAVIORS_NAME", "VOCABULARY_NAME", "VOCABULARY_SCHEMA", "BEHAVIOR_COLUMNS", "OLD_BEHAVIOR_COLUMNS",
           "Vocabulary", "library_title",
           "previous_names", "build_vocabulary", "write_vocabulary", "read_vocabulary"]

BEHAVIORS_NAME = "behaviors.csv"
VOCABULARY_NAME = "vocabulary.jsonl"
VOCABULARY_SCHEMA = "bs_segment.vocabulary/1"
BEHAVIOR_COLUMNS = ("library_behavior", "skeleton", "clips", "takes", "seconds", "median_cycle_seconds",
                    "typical_take", "typical_clip", "kind")
#: The behaviour table's columns before kinds (an older library's table is still its own).
OLD_BEHAVIOR_COLUMNS = BEHAVIOR_COLUMNS[:-1]


@dataclass
class Vocabulary:
    """The library's behaviours: ``names`` by clip key ``(take, start, end)``, the
    ``behaviors.csv`` rows and the ``vocabulary.jsonl`` lines."""

    names: dict = field(default_factory=dict)
    behaviors: list = field(default_factory=list)
    lines: list = field(default_factory=list)


def _csv_rows(path):
    """The rows of an earlier run's table; none when it does not read as one (a field longer than
    csv reads, a stray quote): the names it held are given again."""
    try:
        text = read_file(path, lambda fh: fh.read()).decode("utf-8")
        return list(csv.DictReader(io.StringIO(text)))
    except (MotionFileError, UnicodeDecodeError, csv.Error):
        return []


def previous_names(out):
    """``(names, used)``: the library behaviour of each clip of the earlier run by
    ``(take, start, end)`` (from its ``clips.csv``), and every name it gave (``behaviors.csv``
    too)."""
    names, used = {}, set()
    for row in _csv_rows(os.path.join(out, "clips.csv")):
        name = row.get("library_behavior")
        if name:
            try:
                names[(row["take"], int(row["start"]), int(row["end"]))] = name
            except (KeyError, TypeError, ValueError):
                continue
            used.add(name)
    for row in _csv_rows(os.path.join(out, BEHAVIORS_NAME)):
        if row.get("library_behavior"):
            used.add(row["library_behavior"])
    return names, used


def _summaries(out, entry):
    """The report's clip summaries of one take, paired with its index clips, or None."""
    try:
        rep = json.loads(read_file(os.path.join(out, entry["report"]), lambda fh: fh.read()).decode("utf-8"))
        block = rep.get("vocabulary")
        if not isinstance(block, dict) or block.get("schema") != voc.SUMMARY_SCHEMA:
            return None
        clips = block["clips"]
        f0 = entry["frame_start"]
        if len(clips) != len(entry["clips"]) or any(
                (c["start"] + f0, c["end"] + f0) != (e["start"], e["end"]) for c, e in zip(clips, entry["clips"])):
            return None
        segs = rep.get("segments") or []
        kinds = [s.get("kind") for s in segs] if len(segs) == len(clips) else [None] * len(clips)
        return dict(block, kinds=kinds)
    except (BSSegmentError, ValueError, KeyError, TypeError, AttributeError, RecursionError):
        return None


def build_vocabulary(out, entries, *, previous=None, used=(), penalty=voc.LIBRARY_PENALTY,
                     travel_weight=voc.TRAVEL_WEIGHT, posture_weight=voc.POSTURE_WEIGHT):
    """Group the clips of every segmented take of ``entries`` (index lines by take) into
    library behaviours, one skeleton at a time, and name them (see the module docstring);
    ``penalty`` is a share of each skeleton's spread (:func:`bs_segment.vocabulary.spread`).

    A take whose report holds no clip summaries (written by an earlier version) has no library
    behaviour. Returns a :class:`Vocabulary`.
    """
    previous = previous or {}
    by_skeleton = {}
    for take in sorted(entries):
        e = entries[take]
        if e.get("status") != "ok" or not e.get("clips"):
            continue
        block = _summaries(out, e)
        if block is None:
            continue
        key = (block["skeleton"], tuple(block["features"]))
        for c, clip, kind in zip(block["clips"], e["clips"], block["kinds"]):
            by_skeleton.setdefault(key, []).append((e, clip, dict(c, kind=kind), block["travel"]))
    result = Vocabulary()
    next_used = set(used)
    for (skeleton, features), members in sorted(by_skeleton.items()):
        clips = [{"rows": voc.rows_array(c["rows"]), "travel": has,
                  "root": voc.rows_array(c["root"]) if c.get("root") else None} for _, _, c, has in members]
        E = voc.embed_clips(clips, features=list(features), travel_weight=travel_weight,
                            posture_weight=posture_weight)
        sizes = np.array([clip["seconds"] for _, clip, _, _ in members], dtype=np.float64)
        ids = voc.library_groups(E, sizes, penalty=penalty)
        keys = [(e["take"], clip["start"], clip["end"]) for e, clip, _, _ in members]
        names = voc.name_groups(keys, ids, previous, used=next_used)
        next_used |= set(names.values())
        for key, g in zip(keys, ids):
            result.names[key] = names[g]
        for g in sorted(set(ids), key=lambda g: voc.name_number(names[g])):
            rows = [k for k, i in enumerate(ids) if i == g]
            typical = members[voc.typical_member(E, rows, sizes)]
            cycles = [members[k][1]["cycle_seconds"] for k in rows if members[k][1]["cycle_seconds"] is not None]
            result.behaviors.append({
                "library_behavior": names[g], "skeleton": skeleton, "clips": len(rows),
                "takes": len({members[k][0]["take"] for k in rows}), "seconds": round(float(sizes[rows].sum()), 3),
                "median_cycle_seconds": round(float(np.median(cycles)), 4) if cycles else None,
                "typical_take": typical[0]["take"], "typical_clip": typical[1]["clip"],
                "kind": _main_kind([(members[k][2]["kind"], sizes[k]) for k in rows])})
        for (e, clip, _, _), key, row in zip(members, keys, E):
            result.lines.append({"schema": VOCABULARY_SCHEMA, "take": e["take"], "clip": clip["clip"],
                                 "start": clip["start"], "end": clip["end"], "seconds": clip["seconds"],
                                 "skeleton": skeleton, "library_behavior": result.names[key],
                                 "embedding": [round(float(v), 6) for v in row]})
    result.behaviors.sort(key=lambda b: voc.name_number(b["library_behavior"]))
    return result


def _main_kind(kinds):
    """The kind of more than half the seconds of ``[(kind, seconds), ...]``, else None."""
    total = {}
    for kind, seconds in kinds:
        total[kind] = total.get(kind, 0.0) + float(seconds)
    best = max(total, key=total.get) if total else None
    return best if best is not None and total[best] * 2 > sum(total.values()) else None


def library_title(row):
    """How a library behaviour is shown (catalogue, asset): ``"Walk L7"`` by its kind, else ``"L7"``."""
    from ..kinds import kind_title

    kind = row.get("kind")
    return f"{kind_title(kind)} {row['library_behavior']}" if kind else row["library_behavior"]


def write_vocabulary(out, vocab, *, inputs=()):
    """Write ``behaviors.csv`` and ``vocabulary.jsonl`` into ``out`` by the output rule."""
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=BEHAVIOR_COLUMNS, lineterminator="\n")
    w.writeheader()
    for row in vocab.behaviors:
        w.writerow({k: ("" if v is None else v) for k, v in row.items()})
    write_text(os.path.join(out, BEHAVIORS_NAME), buf.getvalue(), inputs=inputs, label="behaviour table", within=out)
    text = "".join(json.dumps(line, sort_keys=True) + "\n" for line in vocab.lines)
    write_text(os.path.join(out, VOCABULARY_NAME), text, inputs=inputs, label="vocabulary", within=out)


def read_vocabulary(out):
    """The clips' lines of ``out``'s ``vocabulary.jsonl`` (BSSegmentError when it is missing or
    not the library's)."""
    path = os.path.join(os.fspath(out), VOCABULARY_NAME)
    try:
        data = read_file(path, lambda fh: fh.read()).decode("utf-8")
    except MotionFileError as exc:
        raise BSSegmentError(f"{out}: no library vocabulary ({VOCABULARY_NAME}: {exc.reason}); "
                             "run `bs-segment library` into it first") from None
    except UnicodeDecodeError:
        raise BSSegmentError(f"{path}: not the library's vocabulary (not UTF-8)") from None
    lines, widths = [], {}
    for n, raw in enumerate(data.splitlines(), start=1):
        try:
            e = json.loads(raw)
        except (ValueError, RecursionError):      # RecursionError: nested deeper than json reads
            e, why = None, "not JSON"
        else:
            why = _vocabulary_problem(e)
        if not why:
            width = widths.setdefault(e["skeleton"], len(e["embedding"]))
            if len(e["embedding"]) != width:
                why = f"an embedding of {len(e['embedding'])} values, its skeleton's have {width}"
        if why:
            raise BSSegmentError(f"{path}: line {n} is not the library's vocabulary ({why})") from None
        lines.append(e)
    return lines


def _finite(v):
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return False
    try:
        return math.isfinite(float(v))
    except OverflowError:                          # an integer of hundreds of digits
        return False


def _vocabulary_problem(e):
    """Why ``e`` is not a vocabulary line as the library writes it (None when it is one)."""
    if not isinstance(e, dict) or e.get("schema") != VOCABULARY_SCHEMA:
        return f"not a {VOCABULARY_SCHEMA} line"
    for key in ("take", "skeleton"):
        if not isinstance(e.get(key), str) or not e[key]:
            return f"no {key}"
    for key in ("clip", "start", "end"):
        if isinstance(e.get(key), bool) or not isinstance(e.get(key), int):
            return f"{key} {e.get(key)!r:.40}"
    if not _finite(e.get("seconds")):
        return f"seconds {e.get('seconds')!r:.40}"
    if not (e.get("library_behavior") is None or isinstance(e["library_behavior"], str)):
        return f"library_behavior {e['library_behavior']!r:.40}"
    emb = e.get("embedding")
    if not isinstance(emb, list) or not emb:
        return f"embedding {emb!r:.40}"
    if not all(_finite(v) for v in emb):
        return "an embedding value that is not a finite number"
    return None
