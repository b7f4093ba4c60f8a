"""Run inside a real Blender with a window (Xvfb): import a take, segment it through the UI,
draw every panel of the extension, optionally save screenshots.

    blender --factory-startup --enable-event-simulate --addons EXT --python window_session.py -- \
        --asf 86.asf --amc 86_01.amc --out DIR [--shots]

Everything is driven by one timer (a generator: each ``yield`` waits that many seconds).
The extension's panel and list draw functions are wrapped so that every call is counted and
every exception recorded (Blender itself only prints them). Prints one line
``BSSEG_WINDOW {json}`` and quits (exit status 0; the test reads the JSON).
Screenshots come from ImageMagick's ``import -window root`` (``bpy.ops.screen.screenshot``
gives black images under Xvfb's software OpenGL).
"""

import argparse
import json
import os
import subprocess
import sys
import threading
import time
import traceback

import bpy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))   # window_measures.py beside it
from window_measures import TextLayout, cycle_heading, root_gap, seam_steps  # noqa: E402


argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
ap = argparse.ArgumentParser()
ap.add_argument("--asf", required=True)
ap.add_argument("--amc", required=True)
ap.add_argument("--out", required=True)
ap.add_argument("--ext", default="bl_ext.user_default.behavior_string")
ap.add_argument("--shots", action="store_true")
ap.add_argument("--frame-step", type=int, default=1)
ap.add_argument("--assets", default=None,
                help="an asset library folder (--library ... --assets wrote it): browse it, put a clip on the rig")
ap.add_argument("--timeout", type=float, default=900.0,
                help="seconds after which the session gives up (a safety net, not a performance figure)")
ARGS = ap.parse_args(argv)
WATCHDOG_S = ARGS.timeout

bpy.context.preferences.view.show_splash = False
LOG = {"errors": [], "drawn": {}, "shots": {}, "steps": [], "reports": [], "checks": {}}
DRAWS = []                  # (time, running jobs) of every draw of a Segment panel
T0 = time.perf_counter()


def finish(code=0):
    print("BSSEG_WINDOW " + json.dumps(LOG), flush=True)
    sys.stdout.flush()
    os._exit(code)              # no quit.blend, no "save changes?" popup


def _watchdog():
    time.sleep(WATCHDOG_S)
    LOG["errors"].append(f"watchdog: the session did not end within {WATCHDOG_S:.0f} s; last step "
                         f"{LOG['steps'][-1] if LOG['steps'] else None}")
    finish(4)


threading.Thread(target=_watchdog, daemon=True).start()
try:
    EXT = sys.modules[ARGS.ext]
except KeyError:
    LOG["errors"].append(f"the extension {ARGS.ext} is not loaded")
    finish(3)


def step(name, **info):
    LOG["steps"].append({"step": name, "t": round(time.perf_counter() - T0, 2), **info})
    print(f"BSSEG_STEP {name} {json.dumps(info)}", flush=True)


def _wrap(cls, name):
    """Count and record every call of ``cls.name`` (Blender checks the arguments' count, so
    the wrapper spells them out)."""
    orig = getattr(cls, name)
    key = f"{cls.__name__}.{name}"

    def call(self, args):
        LOG["drawn"][key] = LOG["drawn"].get(key, 0) + 1
        if key.endswith("_segment.draw"):       # when the progress panels drew, and with how many jobs
            DRAWS.append((time.perf_counter(), len(EXT.operators.job.running())))
        try:
            return orig(self, *args)
        except Exception:
            LOG["errors"].append(traceback.format_exc())
            raise

    if name == "draw":
        def wrapped(self, context):
            return call(self, (context,))
    else:
        def wrapped(self, context, layout, data, item, icon, active_data, active_propname, index=0, flt_flag=0):
            return call(self, (context, layout, data, item, icon, active_data, active_propname, index, flt_flag))
    setattr(cls, name, wrapped)


# Every draw counted; without --shots every panel open (the expert panels are folded by
# default: registered open here), with --shots as a user first sees them.
for cls in reversed(EXT.ui.panels.classes):
    if issubclass(cls, bpy.types.Panel):
        bpy.utils.unregister_class(cls)
for cls in EXT.ui.panels.classes:
    if issubclass(cls, bpy.types.Panel):
        if not ARGS.shots:
            cls.bl_options = set(getattr(cls, "bl_options", ())) - {'DEFAULT_CLOSED'}
        _wrap(cls, "draw")
        bpy.utils.register_class(cls)
    elif issubclass(cls, bpy.types.UIList):
        _wrap(cls, "draw_item")
_wrap(bpy.types.BSSEG_OT_import_acclaim, "draw")
_wrap(bpy.types.BSSEG_OT_merge_behaviors, "draw")
_wrap(bpy.types.BSSEG_OT_extract_cycle, "draw")


def _wrap_menu():
    """Count the draws of the extension's entry in the Asset Browser's context menu (and whether
    it offered the operator: only for an Action asset)."""
    mod = EXT.operators.library_clip
    menu = getattr(bpy.types, "ASSETBROWSER_MT_context_menu", None)
    if menu is None:
        LOG["checks"]["asset_menu"] = "no ASSETBROWSER_MT_context_menu"
        return
    menu.remove(mod._menu)
    orig = mod._menu

    def drawn(self, context):
        key = "ASSETBROWSER_MT_context_menu.bsseg"
        LOG["drawn"][key] = LOG["drawn"].get(key, 0) + 1
        asset = getattr(context, "asset", None)
        LOG["checks"]["asset_menu_asset"] = getattr(asset, "name", None)
        try:
            orig(self, context)
        except Exception:
            LOG["errors"].append(f"{key}: " + traceback.format_exc())
    menu.append(drawn)


_wrap_menu()


def window():
    return bpy.context.window_manager.windows[0]


def area_of(*types):
    return next((a for a in window().screen.areas if a.type in types), None)


def region_of(area, kind='WINDOW'):
    return next(r for r in area.regions if r.type == kind)


def override(area=None, region_kind='WINDOW'):
    kw = {"window": window()}
    if area is not None:
        kw.update(area=area, region=region_of(area, region_kind))
    return bpy.context.temp_override(**kw)


def redraw():
    with override():
        bpy.ops.wm.redraw_timer(type='DRAW_WIN_SWAP', iterations=2)


def shot(name, crop=None):
    """Screenshot of the whole X screen (or ``crop`` = (x, y, w, h) in window pixels from the
    bottom left, as Blender's regions give them) into OUT/name.png."""
    redraw()
    path = os.path.join(ARGS.out, name + ".png")
    cmd = ["import", "-window", "root"]
    if crop is not None:
        x, y, w, h = crop
        cmd += ["-crop", f"{w}x{h}+{x}+{window().height - y - h}", "+repage"]
    r = subprocess.run(cmd + [path], capture_output=True, text=True)
    LOG["shots"][name] = path if r.returncode == 0 else f"failed: {r.stderr.strip()}"


def sidebar(area, on=True):
    space = area.spaces.active
    space.show_region_ui = on
    redraw()
    ui = region_of(area, 'UI')
    try:
        ui.active_panel_category = "Behavior"
    except (AttributeError, TypeError, ValueError) as exc:
        LOG["checks"]["sidebar_tab"] = f"could not pick the Behavior tab: {exc}"
    return ui


def rig():
    return next((o for o in bpy.data.objects if o.type == 'ARMATURE'), None)


def summary_of(obj):
    act = obj.animation_data.action if obj and obj.animation_data else None
    raw = act.get("bs_segment_summary") if act is not None else None
    return json.loads(raw) if raw else None


def jobs():
    return EXT.operators.job.running()


def redrawn_since(t0):
    """True when a Segment panel drew after the job's end: the last draw since ``t0`` saw no job
    running (the session asks for no redraw meanwhile, and the mouse does not move)."""
    since = [n for t, n in DRAWS if t > t0]
    return bool(since) and since[-1] == 0


def wait_modal(area, op_call, limit=600.0, name="modal"):
    """Start a modal operator in ``area`` and wait until its worker is done."""
    with override(area):
        started = op_call()
    t0 = time.perf_counter()
    LOG["checks"].setdefault("modal_started", []).append(sorted(started))
    while jobs():
        if time.perf_counter() - t0 > limit:
            raise RuntimeError(f"the modal operator did not finish in {limit} s")
        yield 0.25
    yield 0.6                   # the operator's last timer event writes the output; the panels redraw
    LOG["checks"].setdefault("modal_seconds", {})[name] = round(time.perf_counter() - t0, 1)
    LOG["checks"].setdefault("redrawn_after_end", {})[name] = redrawn_since(t0)


def clip_names(obj):
    return [c.name for c in obj.bs_segment_clips]


def marker_state(obj, sc):
    """Per cut: the timeline markers and the pose markers at its frame (name lists), and the
    names of every behaviour, for the edit-loop checks."""
    summary = summary_of(obj)
    act = obj.animation_data.action
    return {"cuts": summary["cuts"], "clips": clip_names(obj),
            "timeline": [[m.name for m in sc.timeline_markers if m.frame == c] for c in summary["cuts"]],
            "pose": [[m.name for m in act.pose_markers if m.frame == c] for c in summary["cuts"]],
            "n_timeline": len(sc.timeline_markers), "n_pose": len(act.pose_markers)}


def take_state(obj, source):
    """What a refused Segment must leave as it was: the take's results and markers, the tracks,
    the actions and which one plays."""
    act = bpy.data.actions.get(source)
    sc = bpy.context.scene
    return {"summary": act.get("bs_segment_summary") if act else None,
            "timeline": sorted((m.name, m.frame) for m in sc.timeline_markers),
            "pose": sorted((m.name, m.frame) for m in act.pose_markers) if act else None,
            "tracks": [t.name for t in obj.animation_data.nla_tracks],
            "actions": sorted(a.name for a in bpy.data.actions), "active": obj.animation_data.action.name}


def refused_segment(area, obj, source):
    """Segment pressed while an extracted cycle is the active action: the panel's reason for the
    greyed button and what the operator answers."""
    before = take_state(obj, source)
    with override(area, 'UI'):
        why = EXT.ui.panels.why_greyed(bpy.types.BSSEG_OT_segment_action, bpy.context)
        try:
            answer = sorted(bpy.ops.bsseg.segment_action('INVOKE_DEFAULT'))
        except RuntimeError as exc:
            answer = str(exc)
    return {"why": why, "answer": answer, "active": obj.animation_data.action.name, "before": before}


def key(win, kind, x, y):
    """A key press and release with the mouse at window pixel (x, y)."""
    win.event_simulate(type='MOUSEMOVE', value='NOTHING', x=x, y=y)
    win.event_simulate(type=kind, value='PRESS', x=x, y=y)
    win.event_simulate(type=kind, value='RELEASE', x=x, y=y)


def cut_off(area):
    """The texts of the extension's panels and clip rows that do not fit the sidebar of
    ``area`` as drawn now (Blender's UI font at the UI scale; margins and icons counted)."""
    import blf
    ui = region_of(area, 'UI')
    scale = bpy.context.preferences.system.ui_scale
    blf.size(0, 11 * scale)
    texts = []
    panel = type("PanelSelf", (), {})()
    with override(area, 'UI'):
        for which in ("draw_settings", "draw_results"):
            panel.layout = TextLayout(texts=texts)
            getattr(EXT.ui.panels._BehaviorPanel, which)(panel, bpy.context)
        obj = bpy.context.active_object
        ul = EXT.ui.panels.BSSEG_UL_clips
        for item in obj.bs_segment_clips:
            ul.draw_item(None, bpy.context, TextLayout(share=1.0, texts=texts), obj, item, 0, obj,
                         "bs_segment_clip_index")
    usable = ui.width - 40 * scale                    # panel and box margins
    room = [(t, blf.dimensions(0, t)[0] / (share * usable - (20 * scale if icon else 0))) for t, share, icon in texts]
    return ui.width, [t for t, r in room if r > 1.0], sorted(room, key=lambda p: -p[1])[:3]


def session():
    yield 1.0
    win = window()
    step("window", width=win.width, height=win.height, version=bpy.app.version_string)
    big = area_of('VIEW_3D')

    # the import dialog draws (its labels) and closes again
    with override(big):
        bpy.ops.bsseg.import_acclaim('INVOKE_DEFAULT')
    browser = None
    for _ in range(80):                   # the file browser opens, then draws the operator's options
        yield 0.25
        browser = next(((w, a) for w in bpy.context.window_manager.windows for a in w.screen.areas
                        if a.type == 'FILE_BROWSER'), None)
        if browser is not None and LOG["drawn"].get("BSSEG_OT_import_acclaim.draw"):
            break
    LOG["checks"]["import_dialog_opened"] = browser is not None
    if browser is not None:
        if ARGS.shots:
            shot("import_dialog")
        w, a = browser
        with bpy.context.temp_override(window=w, area=a, region=region_of(a)):
            bpy.ops.file.cancel()
        yield 0.5

    with override(big):
        r = bpy.ops.bsseg.import_acclaim(filepath=ARGS.amc, asf_filepath=ARGS.asf, frame_step=ARGS.frame_step)
    obj = rig()
    sc = bpy.context.scene
    step("imported", result=sorted(r), object=obj.name if obj else None, frames=[sc.frame_start, sc.frame_end])
    LOG["checks"]["scene_range"] = [sc.frame_start, sc.frame_end, sc.frame_preview_start, sc.frame_preview_end]

    # the big area becomes the NLA editor with our sidebar; nothing segmented yet
    big.type = 'NLA_EDITOR'
    yield 0.3
    sidebar(big)
    redraw()

    # Segment from the UI (modal): Esc cancels and nothing is written
    with override(big):
        started = bpy.ops.bsseg.segment_action('INVOKE_DEFAULT')
    LOG["checks"]["modal_started"] = [sorted(started)]
    yield 0.2
    LOG["checks"]["running_before_esc"] = [j.status() for j in jobs()]
    with override(big):
        win.event_simulate(type='ESC', value='PRESS')
        win.event_simulate(type='ESC', value='RELEASE')
    t_esc = time.perf_counter()
    yield 1.0                   # no redraw asked by the session: the panels must redraw by themselves
    LOG["checks"]["redrawn_after_esc"] = redrawn_since(t_esc)
    LOG["checks"]["cancel_wrote_nothing"] = summary_of(obj) is None and "bs_segment_output" not in obj.keys()
    LOG["checks"]["running_after_esc"] = len(jobs())
    step("cancelled", nothing_written=LOG["checks"]["cancel_wrote_nothing"])

    # Segment again to the end (a picture of the progress on the way)
    gen = wait_modal(big, lambda: bpy.ops.bsseg.segment_action('INVOKE_DEFAULT'), name="segment")
    next(gen)
    yield 0.6
    LOG["checks"]["progress_seen"] = [j.status() for j in jobs()]
    if ARGS.shots and jobs():
        shot("progress")
    yield from gen
    summary = summary_of(obj)
    step("segmented", cuts=summary["cuts"], behaviours=[b["name"] for b in summary["behaviors"]])
    with override(big):
        bpy.ops.nla.view_all()
    obj.bs_segment_clip_index = 1                       # click a row: jump, select and frame its strip
    LOG["checks"]["clicked_clip"] = [sc.frame_current, obj.bs_segment_clips[1].start]
    with override(big):
        bpy.ops.nla.view_all()
    redraw()
    if ARGS.shots:
        shot("nla_editor")
        ui = region_of(big, 'UI')
        with override(big, 'UI'):
            bpy.ops.view2d.scroll_down(deltay=200)        # the Results panel in view
        shot("clip_list", crop=(ui.x, ui.y, ui.width, ui.height))
        with override(big, 'UI'):
            bpy.ops.view2d.scroll_up(deltay=200)

    # copy the string (a real window has a clipboard)
    with override(big, 'UI'):
        bpy.ops.bsseg.copy_behavior_string()
    LOG["checks"]["copied"] = bpy.context.window_manager.clipboard == summary["behavior_string"]

    # rename, move a marker, Update from Markers (modal too), merge, split, preview
    obj.bs_segment_clips[0].name = "Walk"
    marker = next(m for m in sc.timeline_markers if m.frame == summary["cuts"][-1])
    marker.frame += 30
    yield from wait_modal(big, lambda: bpy.ops.bsseg.update_from_markers('INVOKE_DEFAULT'), name="update")
    after = summary_of(obj)
    LOG["checks"]["updated_cuts"] = [summary["cuts"], after["cuts"]]
    LOG["checks"]["renamed"] = [b["name"] for b in after["behaviors"]]
    # the modal operators are undo steps like any other: undo goes back to Segment's result
    with override(big):
        bpy.ops.ed.undo()
    yield 0.3
    undone = summary_of(rig())
    with override(big):
        bpy.ops.ed.redo()
    yield 0.3
    obj, sc = rig(), bpy.context.scene                 # undo frees the old references
    LOG["checks"]["undo_redo_cuts"] = [undone["cuts"] if undone else None, summary_of(obj)["cuts"]]
    with override(big, 'UI'):
        bpy.ops.bsseg.preview_behavior(number=1)
        redraw()
        bpy.ops.bsseg.preview_behavior(number=1)
    redraw()


    # the edit loop, as an animator does it: names stay, one marker per cut
    obj, sc = rig(), bpy.context.scene
    edit = LOG["checks"].setdefault("edit", {})
    main = region_of(big)
    cx, cy = main.x + main.width // 2, main.y + main.height // 2
    edit["start"] = marker_state(obj, sc)
    # delete the second cut's timeline marker (select it, Delete in the NLA editor), Update
    cut = summary_of(obj)["cuts"][1]
    with override(big):
        bpy.ops.marker.select_all(action='DESELECT')
    next(m for m in sc.timeline_markers if m.frame == cut).select = True
    with override(big):
        bpy.ops.marker.delete()
    yield 0.2
    yield from wait_modal(big, lambda: bpy.ops.bsseg.update_from_markers('INVOKE_DEFAULT'), name="update_delete")
    obj, sc = rig(), bpy.context.scene
    edit["deleted"] = [cut, marker_state(obj, sc)]
    # add a marker with M in the middle of the first clip, Update: it is that cut's only marker
    first = obj.bs_segment_clips[0]
    sc.frame_current = (first.start + first.end) // 2
    before = {m.name for m in sc.timeline_markers}
    key(win, 'M', cx, cy)
    yield 0.5
    added = [(m.name, m.frame) for m in sc.timeline_markers if m.name not in before]
    yield from wait_modal(big, lambda: bpy.ops.bsseg.update_from_markers('INVOKE_DEFAULT'), name="update_add")
    obj, sc = rig(), bpy.context.scene
    edit["added"] = [added, marker_state(obj, sc)]
    # move that marker 10 frames (marker.move, G's operator), Update: the cut follows, still one marker
    if added:                   # Update named it after the behaviour that starts there: found by its frame
        with override(big):
            bpy.ops.marker.select_all(action='DESELECT')
        mark = next(m for m in sc.timeline_markers if m.frame == added[0][1])
        mark.select, mark_name = True, mark.name
        with override(big):
            bpy.ops.marker.move(frames=10)
        yield 0.2
        yield from wait_modal(big, lambda: bpy.ops.bsseg.update_from_markers('INVOKE_DEFAULT'), name="update_move")
        obj, sc = rig(), bpy.context.scene
        edit["moved"] = [added[0][1] + 10 if any(m.frame == added[0][1] + 10 for m in sc.timeline_markers) else None,
                         marker_state(obj, sc), mark_name]
    # rename a behaviour, merge another into it through the dialog (drawn, then confirmed), split one off
    next(c for c in obj.bs_segment_clips if c.number != obj.bs_segment_clips[0].number).name = "Punch"
    yield 0.2
    names = clip_names(obj)
    target = next(c for c in obj.bs_segment_clips if c.name not in ("Punch", names[0]))
    obj.bs_segment_clip_index = list(obj.bs_segment_clips).index(target)
    into_name = target.name
    ui = region_of(big, 'UI')
    with override(big, 'UI'):
        bpy.ops.bsseg.merge_behaviors('INVOKE_DEFAULT')
    yield 0.5
    key(win, 'ESC', ui.x + ui.width // 2, ui.y + ui.height // 2)
    yield 0.3
    punch = next(c.number for c in obj.bs_segment_clips if c.name == "Punch")
    with override(big, 'UI'):
        merged = bpy.ops.bsseg.merge_behaviors(other=str(punch))
    yield 0.3
    edit["merged"] = [into_name, names, sorted(merged), marker_state(rig(), bpy.context.scene)]
    obj = rig()
    several = [i for i, c in enumerate(obj.bs_segment_clips)
               if sum(d.number == c.number for d in obj.bs_segment_clips) > 1]
    split_from = clip_names(obj)
    if several:
        obj.bs_segment_clip_index = several[-1]
        with override(big, 'UI'):
            done = bpy.ops.bsseg.split_behavior()
        yield 0.3
        edit["split"] = [several[-1], split_from, sorted(done), marker_state(rig(), bpy.context.scene)]
    redraw()

    # Extract Cycle on the take (its root travels): in place and carried on, the dialog drawn once
    obj = rig()
    with override(big, 'UI'):
        bpy.ops.bsseg.extract_cycle('INVOKE_DEFAULT')
    yield 0.5
    key(win, 'ESC', ui.x + ui.width // 2, ui.y + ui.height // 2)
    yield 0.3
    cycles = LOG["checks"].setdefault("cycles", {})
    for travel in ('IN_PLACE', 'CARRY'):
        with override(big, 'UI'):
            r = bpy.ops.bsseg.extract_cycle(travel=travel)
        act = next((a for a in bpy.data.actions if "bs_segment_clip" in a
                    and json.loads(a["bs_segment_clip"]).get("kind") == "cycle"), None)
        cycles[travel] = {"result": sorted(r), "tag": json.loads(act["bs_segment_clip"]) if act else None,
                          "steps": seam_steps(obj, act) if act else None,
                          "root_gap": root_gap(obj, json.loads(act["bs_segment_clip"])) if act else None,
                          "heading": cycle_heading(obj, act) if act else None}
    sc = bpy.context.scene
    preview = lambda: [sc.use_preview_range, sc.frame_preview_start, sc.frame_preview_end]   # noqa: E731
    cycles["preview_before"] = preview()
    with override(big, 'UI'):
        bpy.ops.bsseg.play_cycle(action=act.name)
    yield 1.0
    cycles["played"] = [obj.animation_data.action.name, window().screen.is_animation_playing]
    cycles["preview_playing"] = preview()
    if ARGS.shots:
        ui = region_of(big, 'UI')
        shot("cycle", crop=(ui.x, ui.y, ui.width, ui.height))
    with override(big):
        bpy.ops.screen.animation_cancel(restore_frame=True)
    # the cycle is active: Segment is refused with the reason (greyed in the panel), nothing changes
    cycles["segment_refused"] = refused_segment(big, obj, cycles["IN_PLACE"]["tag"]["source"])
    yield 0.3
    cycles["segment_refused"]["unchanged"] = cycles["segment_refused"].pop("before") == take_state(
        obj, cycles["IN_PLACE"]["tag"]["source"])
    cycles["segment_refused"]["jobs"] = len(jobs())
    with override(big, 'UI'):
        bpy.ops.bsseg.play_cycle()
    cycles["back"] = obj.animation_data.action.name
    cycles["preview_back"] = preview()
    redraw()

    # the action editor with the pose markers and our sidebar
    big.type = 'DOPESHEET_EDITOR'
    yield 0.3
    space = big.spaces.active
    space.ui_mode = 'ACTION'
    space.show_pose_markers = True
    sidebar(big)
    with override(big):
        bpy.ops.action.view_all()
    redraw()
    LOG["checks"]["dopesheet_cut_off"] = cut_off(big)       # the sidebar at its default width
    if ARGS.shots:
        shot("action_editor")

    # Segment again with another preset: no behaviour gets a name any behaviour of this take has had
    obj = rig()
    before = summary_of(obj)
    bpy.context.scene.bs_segment.preset = 'posture'
    yield from wait_modal(big, lambda: bpy.ops.bsseg.segment_action('INVOKE_DEFAULT'), name="resegment")
    obj = rig()
    after = summary_of(obj)
    LOG["checks"]["resegment"] = [{k: s[k] for k in ("behaviors", "names_used", "preset")} for s in (before, after)]
    LOG["checks"]["resegment_clips"] = clip_names(obj)
    bpy.context.scene.bs_segment.preset = 'default'
    if ARGS.assets:
        yield from asset_browser(obj, big)

    # nothing selected, then nothing segmented: the panels say so
    bpy.context.view_layer.objects.active = None
    redraw()
    bpy.context.view_layer.objects.active = obj
    with override(big, 'UI'):
        bpy.ops.bsseg.clear_segmentation()
    redraw()
    big.type = 'NLA_EDITOR'
    yield 0.3
    redraw()
    step("done")


def select_asset(space, big, name, *, tries):
    """Select the action asset ``name`` in the Asset Browser ``space`` (area ``big``), trying
    every quarter second ``tries`` times; the selected asset or None."""
    asset = None
    for _ in range(tries):
        redraw()
        yield 0.25
        with override(big):
            space.activate_file_by_relative_path(relative_path=f"library_assets.blend/Action/{name}")
            asset = getattr(bpy.context, "asset", None)
        if asset is not None:
            break
    return asset


def asset_browser(obj, big):
    """The asset library in the Asset Browser: a clip selected, the context menu with Use Clip on
    Active Rig, the clip put on the rig (linked) and the preview range set to it."""
    lib_file = os.path.join(ARGS.assets, "library_assets.blend")
    with bpy.data.libraries.load(lib_file, assets_only=True) as (src, _dst):
        names = list(src.actions)
    name = next((n for n in names if "Walk" in n), names[0] if names else None)
    checks = LOG["checks"]["asset_browser"] = {"assets": len(names), "asset": name}
    libs = bpy.context.preferences.filepaths.asset_libraries
    with override():
        bpy.ops.preferences.asset_library_add(directory=ARGS.assets)
    lib = next(x for x in libs if os.path.realpath(bpy.path.abspath(x.path)) == os.path.realpath(ARGS.assets))
    lib.name = "Behavior Clips"
    lib.import_method = 'LINK'
    big.type = 'FILE_BROWSER'
    yield 0.3
    big.ui_type = 'ASSETS'
    yield 0.5
    space = big.spaces.active
    for _ in range(20):
        if space.params is not None:
            break
        redraw()
        yield 0.25
    space.params.asset_library_reference = lib.name
    space.params.import_method = 'FOLLOW_PREFS'
    asset = yield from select_asset(space, big, name, tries=120)    # the library is read in the background
    checks["selected"] = getattr(asset, "name", None)
    checks["id_type"] = getattr(asset, "id_type", None)
    redraw()
    if asset is None:
        return
    # its behaviour's catalogue opened in the tree (the grid shows that behaviour's clips)
    catalog = asset.metadata.catalog_id
    space.params.catalog_id = catalog
    asset = yield from select_asset(space, big, name, tries=20)
    checks["catalog"] = [catalog, getattr(getattr(asset, "metadata", None), "catalog_id", None)]
    if asset is None:
        return
    # the context menu (right click) offers the operator for the selected clip
    region = region_of(big)
    x, y = region.x + region.width // 3, region.y + region.height // 2
    with override(big):
        bpy.ops.wm.call_menu(name="ASSETBROWSER_MT_context_menu")
    yield 0.5
    redraw()
    checks["menu_drawn"] = LOG["drawn"].get("ASSETBROWSER_MT_context_menu.bsseg", 0)
    if ARGS.shots:
        shot("asset_browser")
    key(window(), 'ESC', x, y)
    yield 0.3
    before = obj.animation_data.action
    with override(big):
        r = bpy.ops.bsseg.use_library_clip('INVOKE_DEFAULT')
    sc = bpy.context.scene
    act = obj.animation_data.action
    checks["used"] = {"result": sorted(r), "action": act.name if act else None,
                      "linked": bool(act is not None and act.library is not None),
                      "range": [int(v) for v in act.frame_range] if act else None,
                      "preview": [sc.use_preview_range, sc.frame_preview_start, sc.frame_preview_end],
                      "frame": sc.frame_current}
    # the rest of the session works on the take's action again (undo is tested headless)
    EXT.operators.compat.assign_action(obj, before, EXT.operators.library_clip._slot(before))
    sc.use_preview_range = False
    big.type = 'DOPESHEET_EDITOR'
    yield 0.3
    redraw()


def driver(gen=session()):
    try:
        wait = next(gen)
        return max(0.01, float(wait))
    except StopIteration:
        pass
    except Exception:
        LOG["errors"].append("session: " + traceback.format_exc())
    finish()
    return None


bpy.app.timers.register(driver, first_interval=1.0)
