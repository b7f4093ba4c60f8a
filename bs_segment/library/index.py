"""The index (``index.jsonl``, schema ``bs_segment.library/1``) and the clip table (``clips.csv``):
their lines, what decides a take's result, and which earlier outcome a rerun keeps."""

from __future__ import annotations

import csv
import io
import json
import os

from ..errors import BSSegmentError, MotionFileError
from ..io._text import read_file
from ..output_files import write_text

__all__ = ["INDEX_SCHEMA", "INDEX_NAME", "CLIPS_NAME", "CLIP_COLUMNS", "settings_key", "report_name",
           "entry_from_report", "failed_entry", "plain", "read_index", "entry_problem", "clip_rows", "index_texts",
           "write_index", "could_keep", "previous_outcome"]

INDEX_SCHEMA = "bs_segment.library/1"
INDEX_NAME = "index.jsonl"
CLIPS_NAME = "clips.csv"
CLIP_COLUMNS = ("take", "clip", "start", "end", "seconds", "behavior", "word", "cycle_frames", "cycle_seconds",
                "fps", "preset", "library_behavior")
#: The clip table's columns before library behaviours (an older library's table is still its own).
OLD_CLIP_COLUMNS = CLIP_COLUMNS[:-1]

def settings_key(preset, params, fps, extra=None):
    """What, besides the file, decides a take's result (compared for resuming); ``extra``: the
    runner's own settings (the Blender command's importer options)."""
    from .. import __version__
    from ..vocabulary import SUMMARY_SCHEMA
    # the clip summaries' schema too: a report without them cannot join the library's vocabulary
    key = {"preset": preset, "params": plain(params), "fps": fps, "version": __version__, "summary": SUMMARY_SCHEMA}
    if extra:
        key["runner"] = plain(extra)
    return key


def plain(v):
    if isinstance(v, dict):
        return {k: plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [plain(x) for x in v]
    return v


def report_name(rel):
    """The report of ``rel`` inside the output folder (``sub/86_01.amc`` -> ``sub/86_01.amc.json``)."""
    return rel + ".json"


def entry_from_report(rep, take, library):
    """The index line of a segmented take."""
    fps = rep["fps"]
    clips = [{"clip": i, "start": s["start"], "end": s["end"], "seconds": round((s["end"] - s["start"] + 1) / fps, 4),
              "behavior": s["behavior"], "word": s["word"], "cycle_frames": s["cycle_frames"],
              "cycle_seconds": s["cycle_seconds"]} for i, s in enumerate(rep["segments"])]
    return {"schema": INDEX_SCHEMA, "take": take.rel, "status": "ok", "error": None,
            "report": report_name(take.rel), **_identity(take, library),
            "frames": rep["n_frames"], "fps": fps, "frame_start": rep["frame_start"],
            "seconds": round(rep["n_frames"] / fps, 4), "analysis_fps": rep["analysis_fps"],
            "behaviors": len(rep["behaviors"]), "cuts": list(rep["cuts"]), "clips": clips}


def failed_entry(take, library, error, *, kind="failed"):
    """The index line of a take that could not be segmented (``kind`` "failed" or "refused")."""
    return {"schema": INDEX_SCHEMA, "take": take.rel, "status": kind, "error": error, "report": None,
            **_identity(take, library), "frames": None, "fps": None, "frame_start": None, "seconds": None,
            "analysis_fps": None, "behaviors": None, "cuts": [], "clips": []}


def _identity(take, library):
    return {"path": take.path, "asf": take.asf, "sha256": library.get("sha256"),
            "asf_sha256": library.get("asf_sha256"), "size": library.get("size"), "preset": library["settings"]["preset"],
            "params": library["settings"]["params"], "fps_given": library["settings"]["fps"],
            "version": library["settings"]["version"], "summary": library["settings"].get("summary"),
            **({"runner": library["settings"]["runner"]}
                                                           if "runner" in library["settings"] else {})}


def _matches(entry, library, *, content=True):
    """Whether ``entry`` was made from the same settings (and, with ``content``, the same bytes)."""
    return ((not content or entry.get("sha256") == library["sha256"])
            and entry.get("asf_sha256") == library["asf_sha256"]
            and entry.get("preset") == library["settings"]["preset"]
            and entry.get("params") == library["settings"]["params"]
            and entry.get("fps_given") == library["settings"]["fps"]
            and entry.get("version") == library["settings"]["version"]
            and entry.get("summary") == library["settings"].get("summary")
            and entry.get("runner") == library["settings"].get("runner"))


STATUSES = ("ok", "failed", "refused", "lost")


def _is_num(v, *, none=False):
    return (v is None and none) or (isinstance(v, (int, float)) and not isinstance(v, bool))


def _is_int(v):
    return isinstance(v, int) and not isinstance(v, bool)


def entry_problem(e):
    """Why ``e`` is not an index line as the library writes it (None when it is one)."""
    if not isinstance(e, dict) or e.get("schema") != INDEX_SCHEMA:
        return f"not a {INDEX_SCHEMA} line"
    if not isinstance(e.get("take"), str) or not e["take"]:
        return "no take"
    if e.get("status") not in STATUSES:
        return f"status {e.get('status')!r}"
    for key in ("sha256", "asf_sha256"):
        if not (e.get(key) is None or isinstance(e.get(key), str)):
            return f"{key} {e.get(key)!r}"
    if not isinstance(e.get("clips"), list) or not isinstance(e.get("cuts"), list):
        return "clips or cuts not a list"
    if e["status"] != "ok":
        return None if isinstance(e.get("error"), str) and not e["clips"] else "a failed take with no error"
    if e.get("report") != report_name(e["take"]):
        return f"report {e.get('report')!r}"
    if not (_is_num(e.get("fps")) and e["fps"] > 0 and _is_int(e.get("frames"))):
        return "fps or frames"
    if not all(_is_int(c) for c in e["cuts"]):
        return "cuts"
    for c in e["clips"]:
        if not (isinstance(c, dict) and all(_is_int(c.get(k)) for k in ("clip", "start", "end", "behavior"))
                and _is_num(c.get("seconds")) and (c.get("word") is None or isinstance(c.get("word"), str))
                and _is_num(c.get("cycle_frames"), none=True) and _is_num(c.get("cycle_seconds"), none=True)):
            return f"clip {c!r:.40}"
    return None


def read_index(path, problems=None):
    """The index lines of ``path`` by take (a missing file is empty).

    A line that does not read as the library wrote it (torn, not UTF-8, not JSON, a field
    missing or of the wrong type: :func:`entry_problem`) is dropped, so its take is done
    again; ``problems``, a list, gets ``(line number, why)`` for each.
    """
    out = {}
    problems = [] if problems is None else problems
    try:
        data = read_file(os.fspath(path), lambda fh: fh.read())
    except MotionFileError as exc:
        if exc.reason == "no such file":
            return out
        raise
    for n, raw in enumerate(data.splitlines(), start=1):
        if not raw.strip():
            continue
        try:
            e = json.loads(raw.decode("utf-8"))
        except (ValueError, RecursionError):      # Unicode/JSONDecodeError; nested deeper than json reads
            problems.append((n, "not JSON"))
            continue
        why = entry_problem(e)
        if why:
            problems.append((n, why))
        else:
            out[e["take"]] = e
    return out


def clip_rows(entries, names=None):
    """One row per clip of every segmented take (dicts keyed by :data:`CLIP_COLUMNS`);
    ``names``: the library behaviour of each clip by ``(take, start, end)``."""
    rows = []
    names = names or {}
    for e in entries:
        if e.get("status") != "ok":
            continue
        for c in e["clips"]:
            rows.append({"take": e["take"], **{k: c[k] for k in CLIP_COLUMNS[1:-3]}, "fps": e["fps"],
                         "preset": e["preset"], "library_behavior": names.get((e["take"], c["start"], c["end"]))})
    return rows


def index_texts(entries, names=None):
    """The index's and the clip table's text for ``entries`` (by take); ``names`` as in
    :func:`clip_rows`."""
    ordered = [entries[k] for k in sorted(entries)]
    index = "".join(json.dumps(e, sort_keys=True) + "\n" for e in ordered)
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=CLIP_COLUMNS, lineterminator="\n")
    w.writeheader()
    for row in clip_rows(ordered, names):
        w.writerow({k: ("" if v is None else v) for k, v in row.items()})
    return index, buf.getvalue()


def write_index(out, entries, *, inputs=(), names=None):
    """Write ``index.jsonl`` and ``clips.csv`` into ``out`` by the output rule (no link, no input)."""
    index, table = index_texts(entries, names)
    write_text(os.path.join(out, INDEX_NAME), index, inputs=inputs, label="index", within=out)
    write_text(os.path.join(out, CLIPS_NAME), table, inputs=inputs, label="clip table", within=out)


def could_keep(entry, take, library, out, outputs=None):
    """Whether an earlier outcome of ``take`` might be kept, judged without reading the take: its
    line was made with these settings (and its size, when recorded, is the file's), or the index
    lost it and its report is there. Only then is the take hashed before it is run."""
    if entry is not None and _matches(entry, library, content=False):
        return entry.get("size") in (None, library.get("size"))
    return entry is None and os.path.isfile(os.path.join(out, report_name(take.rel)))


def previous_outcome(entry, take, library, out, retry_failed, outputs=None):
    """The index line to keep for a take that needs no work, else None."""
    made = outputs(take.rel) if outputs else []
    have = all(os.path.isfile(os.path.join(out, f)) for f in made)
    if entry is not None and _matches(entry, library):
        if entry["status"] == "ok" and have and os.path.isfile(os.path.join(out, entry["report"])):
            return entry
        if entry["status"] == "failed" and not retry_failed:
            return entry
        return None
    # The index may have lost a finished take (a killed run): its report still says.
    path = os.path.join(out, report_name(take.rel))
    if entry is None and have and os.path.isfile(path):
        try:
            rep = json.loads(read_file(path, lambda fh: fh.read()).decode("utf-8"))
            lib = rep.get("library") or {}
            if (lib.get("sha256"), lib.get("asf_sha256"), lib.get("settings")) == (
                    library["sha256"], library["asf_sha256"], library["settings"]):
                e = dict(entry_from_report(rep, take, library), **({"outputs": made} if made else {}))
                return None if entry_problem(e) else e
        except (BSSegmentError, ValueError, KeyError, TypeError, AttributeError, ZeroDivisionError, RecursionError):
            return None
    return None
