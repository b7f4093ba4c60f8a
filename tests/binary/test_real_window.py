"""The extension in a real Blender window (Xvfb, Mesa's software OpenGL): every panel draws.

The real binary (Debian 13's Blender 4.3, see scripts/setup_blender_binary.sh) starts with a
window on an Xvfb screen and runs tests/binary/blender_scripts/window_session.py, which
drives the UI the way a user does: the import dialog, File > Import of a take, Segment from
the sidebar (modal: cancelled with Esc, then run to the end), a click in the clip list, Copy,
a rename, a moved marker and Update from Markers, the preview toggle, the Action editor with
its pose markers, Segment while an extracted cycle plays (refused with the reason, nothing
changed), a Segment again with the posture preset (no name reused), no armature and no segmentation. Every draw of the extension's panels and
clip list is counted and any Python error from them fails the test.

No Xvfb/ImageMagick in the root: skipped with the reason, except under CI=true (fails).
The take is CMU 86_01 when ../shared/data/cmu86 holds it, else a generated 30 s take
written as ASF/AMC.
"""
from __future__ import annotations

import json
import os
import re
import shutil
from pathlib import Path

import pytest

from bsseg_binary_harness import EXT_MODULE, REPO, copy_window_session, unavailable
from test_real_blender import extension_zip, installed  # noqa: F401  (shared session fixtures)

SHARED_CMU = Path(os.environ.get("BSSEG_CMU86_DIR", REPO.parent / "shared" / "data" / "cmu86"))


@pytest.fixture(scope="module")
def session(blender, installed):  # noqa: F811
    why = blender.gui_missing()
    if why:
        unavailable(why)
    folder = installed.folder
    data = folder / "window-data"
    data.mkdir(exist_ok=True)
    if (SHARED_CMU / "86_01.amc").is_file():
        asf, amc = data / "86.asf", data / "86_01.amc"
        shutil.copy2(SHARED_CMU / "86.asf", asf)
        shutil.copy2(SHARED_CMU / "86_01.amc", amc)
        step = 4                                 # 30 fps: the same UI, a quarter of the work
    else:
        from bs_segment.synthetic import write_synthetic_library
        (amc, _truth), = write_synthetic_library(data, n_takes=1, seconds=30.0)
        amc, asf, step = Path(amc), data / "90.asf", 1
    # an asset library of the take, made by the binary's own library command, for the Asset Browser
    lib = folder / "window-library"
    r = installed.run(["-c", "bs_segment", "--library", blender.inner(amc), "--out", blender.inner(lib),
                       "--no-blend", "--assets"])
    assert r.returncode == 0, r.describe()
    script = copy_window_session(folder)
    args = ["--factory-startup", "--enable-event-simulate", "--addons", EXT_MODULE,
            "--python-exit-code", "17", "--python", blender.inner(script), "--",
            "--asf", blender.inner(asf), "--amc", blender.inner(amc), "--out", blender.inner(folder),
            "--frame-step", str(step), "--assets", blender.inner(lib / "assets")]
    r = blender.run_windowed(args, profile=installed.profile)
    logs = [ln for ln in r.stdout.splitlines() if ln.startswith("BSSEG_WINDOW ")]
    assert logs, f"the window session printed no result\n{r.describe()}"
    return r, json.loads(logs[-1][len("BSSEG_WINDOW "):])


def test_every_panel_draws_without_a_python_error(session):
    r, log = session
    assert r.returncode == 0, r.describe()
    assert log["errors"] == [], "\n".join(log["errors"])
    text = r.stdout + r.stderr
    ours = [m.group(0) for m in re.finditer(r"Traceback[\s\S]{0,2000}?behavior_string[^\n]*", text)]
    assert not ours, "Python errors from the extension:\n" + "\n\n".join(ours)
    drawn = log["drawn"]
    for editor in ("nla", "dopesheet"):
        for panel in ("segment", "expert", "results"):
            assert drawn.get(f"BSSEG_PT_{editor}_{panel}.draw", 0) > 0, (editor, panel, drawn)
    assert drawn.get("BSSEG_UL_clips.draw_item", 0) > 0, drawn
    assert drawn.get("BSSEG_OT_import_acclaim.draw", 0) > 0, drawn      # the import dialog
    assert [s["step"] for s in log["steps"]][-1] == "done", log["steps"]


def test_segment_is_modal_in_a_window_and_esc_cancels(session):
    _r, log = session
    c = log["checks"]
    # segment, cancel; segment; update; the edit loop's three updates
    assert c["modal_started"] == [["RUNNING_MODAL"]] * 7, c
    assert c["cancel_wrote_nothing"] and c["running_after_esc"] == 0, c
    assert set(c["modal_seconds"]) == {"segment", "update", "update_delete", "update_add", "update_move",
                                       "resegment"}, c


def test_importer_frames_the_take_and_the_clip_list_works(session):
    _r, log = session
    c = log["checks"]
    first, last, p0, p1 = c["scene_range"]
    assert first == p0 and last == p1 and last > first + 100, c["scene_range"]
    assert c["clicked_clip"][0] == c["clicked_clip"][1], c              # the click jumped to the clip
    assert c["copied"], "Copy did not put the Behavior String on the clipboard"
    before, after = c["updated_cuts"]
    assert after[:-1] == before[:-1] and after[-1] != before[-1], c["updated_cuts"]   # the moved marker's cut
    assert c["renamed"][0] == "Walk", c["renamed"]
    assert c["undo_redo_cuts"] == [before, after], c["undo_redo_cuts"]      # Update from Markers: one undo step


def _one_marker_per_cut(state):
    """Each cut has exactly one timeline marker and one pose marker, of the same name."""
    return all(len(t) == 1 and t == p for t, p in zip(state["timeline"], state["pose"])) and \
        len(state["timeline"]) == len(state["cuts"])


def test_the_panels_redraw_when_the_work_ends_or_is_cancelled(session):
    _r, log = session
    c = log["checks"]
    assert c["redrawn_after_esc"], "no Segment panel drew after Esc without the mouse passing over it"
    assert all(c["redrawn_after_end"].values()), c["redrawn_after_end"]


def test_edit_loop_keeps_names_and_one_marker_per_cut(session):
    _r, log = session
    e = log["checks"]["edit"]
    start = e["start"]
    assert _one_marker_per_cut(start), start
    seen = set(start["clips"])
    # a deleted cut: the two clips are one, which keeps one of their names; every other clip keeps its own
    cut, after = e["deleted"]
    k = start["cuts"].index(cut) + 1                       # the clip that started at the deleted cut
    assert after["cuts"] == [c for c in start["cuts"] if c != cut] and _one_marker_per_cut(after), after
    assert after["clips"] in (start["clips"][:k] + start["clips"][k + 1:], start["clips"][:k - 1] + start["clips"][k:])
    # an added marker (M, named F_ and its frame): the new cut's only marker in either set, named after
    # the behaviour that starts there like every other cut marker
    (name, frame), = e["added"][0]
    after_add = e["added"][1]
    assert name.startswith("F_") and frame in after_add["cuts"] and _one_marker_per_cut(after_add), after_add
    k = after_add["cuts"].index(frame)
    assert after_add["timeline"][k] == [after_add["clips"][k + 1]], after_add
    assert not any(n.startswith("F_") for names in after_add["timeline"] + after_add["pose"] for n in names)
    assert after_add["clips"][:1] + after_add["clips"][2:] == after["clips"]     # the first clip was cut in two
    assert all(n in seen or n not in start["clips"] for n in after_add["clips"])
    # moved: the cut follows the user's marker, still one marker
    moved_to, after_move, _moved_name = e["moved"]
    assert moved_to == frame + 10 and moved_to in after_move["cuts"] and frame not in after_move["cuts"]
    k = after_move["cuts"].index(moved_to)
    assert _one_marker_per_cut(after_move) and after_move["timeline"][k] == [after_move["clips"][k + 1]]
    assert after_move["clips"] == after_add["clips"]
    # merge Punch (renamed) into a behaviour with a default name: the user's name wins, the rest stay
    into, names, result, merged = e["merged"]
    assert result == ["FINISHED"] and _one_marker_per_cut(merged), merged
    assert merged["clips"] == ["Punch" if n in (into, "Punch") else n for n in names]
    # split: the split-off clip gets a name no behaviour had, the others keep theirs
    i, before, result, split = e["split"]
    assert result == ["FINISHED"] and _one_marker_per_cut(split)
    new = split["clips"][i]
    assert new not in before and new not in start["clips"] + after["clips"] + after_add["clips"]
    assert split["clips"][:i] + split["clips"][i + 1:] == before[:i] + before[i + 1:]


def test_extract_cycle_loops_without_a_jump_in_the_real_binary(session):
    _r, log = session
    cycles = log["checks"]["cycles"]
    assert log["drawn"].get("BSSEG_OT_extract_cycle.draw", 0) > 0 and log["drawn"].get("BSSEG_OT_merge_behaviors.draw", 0) > 0
    for travel in ("IN_PLACE", "CARRY"):
        got = cycles[travel]
        assert got["result"] == ["FINISHED"], got
        tag, steps = got["tag"], got["steps"]
        assert tag["travel"] == travel and tag["root_bone"] and tag["loop_travel_cm"] > 20, tag
        # the loop is the one in the clip that closes best (86_01's walk turns round and changes step
        # in its middle): its pose gap is small; the root's turn about up, if any, is travel, reported
        # on its own (the source root's twist about up, whole turns apart) and taken out, so the loop
        # faces one way at both ends and does not spin round within the cycle
        gap = got["root_gap"]
        assert abs((tag["loop_turn_deg"] - gap["twist_deg"] + 180.0) % 360.0 - 180.0) < 5.0, (tag, gap)
        if "86_01" in tag["source"]:
            assert tag["loop_pose_deg"] < 20.0, (tag, gap)
        heading = got["heading"]
        assert abs(heading["end_deg"]) < 1.0 and max(-heading["min_deg"], heading["max_deg"]) < 90.0, heading
        print("BSSEG_CYCLE_FIGURES", travel, got["heading"], gap, {k: tag[k] for k in tag if k.startswith("loop_")})
        for what in ("root_cm", "rotation_deg"):        # no step across the seam beyond the largest inside a loop
            assert steps["seam"][what] <= 1.5 * steps["inside"][what] + 1e-6, (travel, what, steps)
        travel_m = (steps["travel_m"][0] ** 2 + steps["travel_m"][1] ** 2) ** 0.5
        if travel == "IN_PLACE":
            assert travel_m < 0.01, steps                # three loops, no travel
        else:
            assert abs(travel_m - 3 * tag["loop_travel_cm"] / 100) < 0.02, (steps, tag)
    assert cycles["played"][0].startswith(cycles["IN_PLACE"]["tag"]["source"] + " cycle ")
    assert cycles["back"] == cycles["IN_PLACE"]["tag"]["source"]
    # Play Cycle plays one loop over the preview range (frame 0 to the frame before the first pose
    # comes again); Back gives the range before it back, on or off (issue 31)
    length = cycles["CARRY"]["tag"]["end"] - cycles["CARRY"]["tag"]["start"]
    assert cycles["preview_playing"] == [True, 0, length - 1], cycles
    assert cycles["preview_back"] == cycles["preview_before"], cycles


def test_a_cycle_is_not_a_take_segment_is_refused_with_the_reason(session):
    _r, log = session
    got = log["checks"]["cycles"]["segment_refused"]
    source = log["checks"]["cycles"]["IN_PLACE"]["tag"]["source"]
    assert got["active"].startswith(source + " cycle "), got
    assert got["why"] == f"'{got['active']}' is a cycle extracted from '{source}', not a take: " \
                         f"Back to '{source}' and segment that", got
    assert isinstance(got["answer"], str) and "not a take" in got["answer"], got      # the operator refuses
    assert got["unchanged"] and got["jobs"] == 0, got


def test_names_after_a_resegment_with_another_preset_are_never_reused(session):
    _r, log = session
    before, after = log["checks"]["resegment"]
    assert (before["preset"], after["preset"]) == ("default", "posture")
    old = {b["name"]: b for b in before["behaviors"]}
    used = set(before["names_used"])
    assert len(used) > len(before["behaviors"])          # the edit loop renamed, merged and split

    def frames(clips):
        return sum(e - s + 1 for s, e in clips)
    for beh in after["behaviors"]:
        if beh["name"] in used:         # only a behaviour found again keeps a name of the past: its own
            was = old.get(beh["name"])
            assert was is not None, (beh["name"], before, after)
            shared = sum(max(0, min(e1, e2) - max(s1, s2) + 1) for s1, e1 in was["clips"] for s2, e2 in beh["clips"])
            assert shared >= 0.5 * min(frames(was["clips"]), frames(beh["clips"])), (beh, was)
    assert set(after["names_used"]) >= used | {b["name"] for b in after["behaviors"]}
    assert sorted(set(log["checks"]["resegment_clips"])) == sorted(b["name"] for b in after["behaviors"])


def test_nothing_is_cut_off_in_the_dope_sheet_sidebar_at_its_default_width(session):
    _r, log = session
    width, cut, tightest = log["checks"]["dopesheet_cut_off"]
    assert width > 100 and cut == [], (width, cut, tightest)
    assert len(tightest) == 3 and tightest[0][1] > 0.5, tightest       # the texts were measured


def test_a_clip_from_the_asset_browser_goes_onto_the_rig(session):
    """The asset library in the Asset Browser: the selected clip's context menu offers Use Clip on
    Active Rig; the operator links it onto the rig and the preview range is the clip's frames."""
    _r, log = session
    c = log["checks"]["asset_browser"]
    assert c["assets"] > 0 and c["selected"] == c["asset"] and c["id_type"] == "ACTION", c
    assert c["menu_drawn"] > 0 and log["checks"]["asset_menu_asset"] == c["asset"], (c, log["checks"])
    used = c["used"]
    assert used["result"] == ["FINISHED"] and used["action"] == c["asset"] and used["linked"], used
    start, end = used["range"]
    assert used["preview"] == [True, start, end] and used["frame"] == start, used
