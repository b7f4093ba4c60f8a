"""The index (``index.jsonl``, schema ``bs_segment.library/1``) and the clip table (``clips.csv``):
their lines, what decides a take's result, and which earlier outcome a rerun keeps."""

from __future__ import annotations

import csv
import io
import json
import os

from ..report import write_text_atomic

__all__ = ["INDEX_SCHEMA", "INDEX_NAME", "CLIPS_NAME", "CLIP_COLUMNS", "settings_key", "report_name",
           "entry_from_report", "failed_entry", "plain", "read_index", "clip_rows", "write_index", "previous_outcome"]

INDEX_SCHEMA = "bs_segment.library/1"
INDEX_NAME = "index.jsonl"
CLIPS_NAME = "clips.csv"
CLIP_COLUMNS = ("take", "clip", "start", "end", "seconds", "behavior", "word", "cycle_frames", "cycle_seconds",
                "fps", "preset")

def settings_key(preset, params, fps, extra=None):
    """What, besides the file, decides a take's result (compared for resuming); ``extra``: the
    runner's own settings (the Blender command's importer options)."""
    from .. import __version__
    key = {"preset": preset, "params": plain(params), "fps": fps, "version": __version__}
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
            "asf_sha256": library.get("asf_sha256"), "preset": library["settings"]["preset"],
            "params": library["settings"]["params"], "fps_given": library["settings"]["fps"],
            "version": library["settings"]["version"], **({"runner": library["settings"]["runner"]}
                                                           if "runner" in library["settings"] else {})}


def _matches(entry, library):
    return (entry.get("sha256") == library["sha256"] and entry.get("asf_sha256") == library["asf_sha256"]
            and entry.get("preset") == library["settings"]["preset"]
            and entry.get("params") == library["settings"]["params"]
            and entry.get("fps_given") == library["settings"]["fps"]
            and entry.get("version") == library["settings"]["version"]
            and entry.get("runner") == library["settings"].get("runner"))


def read_index(path):
    """The index lines of ``path`` by take (a missing file is empty; unreadable lines are dropped)."""
    out = {}
    try:
        with open(path, encoding="utf-8") as fh:
            for line in fh:
                try:
                    e = json.loads(line)
                except ValueError:
                    continue
                if isinstance(e, dict) and e.get("schema") == INDEX_SCHEMA and isinstance(e.get("take"), str):
                    out[e["take"]] = e
    except FileNotFoundError:
        pass
    return out


def clip_rows(entries):
    """One row per clip of every segmented take (dicts keyed by :data:`CLIP_COLUMNS`)."""
    rows = []
    for e in entries:
        if e.get("status") != "ok":
            continue
        for c in e["clips"]:
            rows.append({"take": e["take"], **{k: c[k] for k in CLIP_COLUMNS[1:-2]}, "fps": e["fps"],
                         "preset": e["preset"]})
    return rows


def write_index(out, entries):
    ordered = [entries[k] for k in sorted(entries)]
    write_text_atomic("".join(json.dumps(e, sort_keys=True) + "\n" for e in ordered), os.path.join(out, INDEX_NAME))
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=CLIP_COLUMNS, lineterminator="\n")
    w.writeheader()
    for row in clip_rows(ordered):
        w.writerow({k: ("" if v is None else v) for k, v in row.items()})
    write_text_atomic(buf.getvalue(), os.path.join(out, CLIPS_NAME))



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
    if have and os.path.isfile(path):
        try:
            with open(path, encoding="utf-8") as fh:
                rep = json.load(fh)
            lib = rep.get("library") or {}
            if (lib.get("sha256"), lib.get("asf_sha256"), lib.get("settings")) == (
                    library["sha256"], library["asf_sha256"], library["settings"]):
                return dict(entry_from_report(rep, take, library), **({"outputs": made} if made else {}))
        except (OSError, ValueError, KeyError, TypeError):
            return None
    return None
