"""The panels draw the stored results (drawn into a recording layout: no UI headless)."""

import json

import pytest
import re

import scene_utils as su


class RecordingLayout:
    """Takes every UILayout call the panels make and keeps the label texts and operators."""

    def __init__(self):
        self.labels, self.operators, self.props = [], [], []

        self.lists = []

    def __getattr__(self, name):
        if name in ("row", "column", "box", "split"):
            return lambda *a, **k: self
        return lambda *a, **k: None

    def label(self, *, text="", icon='NONE'):
        self.labels.append(text)

    def operator(self, idname, **_kw):
        self.operators.append(idname)
        return type("OperatorProps", (), {})()

    def template_list(self, list_id, _id, data, prop, active_data, active_prop, **_kw):
        assert hasattr(data, prop) and hasattr(active_data, active_prop)
        self.lists.append((list_id, len(getattr(data, prop))))

    def prop(self, data, name, **_kw):
        assert hasattr(data, name), name
        self.props.append(name)


def _draw(ext, context, which):
    panel = type("PanelSelf", (), {})()
    panel.layout = RecordingLayout()
    getattr(ext.ui.panels._BehaviorPanel, which)(panel, context)
    return panel.layout


def test_settings_panel_offers_parameters_and_operators(fresh, ext):
    bpy = fresh
    su.build_rig(bpy, su.take(seed=1)[0])
    lay = _draw(ext, bpy.context, "draw_settings")
    # in view: the preset, the count and the shortest clip; the expert values are folded away
    assert {"preset", "n_cuts", "min_segment_seconds", "bones"} <= set(lay.props)
    assert not {"analysis_fps", "neighbor_share", "theta", "alpha", "beta"} & set(lay.props)
    assert lay.operators == ["bsseg.segment_action", "bsseg.clear_segmentation", "bsseg.use_library_clip"]
    assert "RigAction" in lay.labels
    expert = _draw(ext, bpy.context, "draw_expert")
    assert {"use_custom", "analysis_fps", "cut_penalty", "neighbor_share", "theta", "alpha", "beta"} <= set(expert.props)
    panels = ext.ui.panels
    assert [c.bl_options for c in panels.classes if c.__name__.endswith("_expert")] == [{'DEFAULT_CLOSED'}] * 2
    # every label a user reads is plain language, and every property says what it does
    props = bpy.context.scene.bs_segment.bl_rna.properties
    for name in ("preset", "n_cuts", "min_segment_seconds", "bones", "use_custom", "analysis_fps", "neighbor_share",
                 "theta", "alpha", "beta", "cut_penalty"):
        label = props[name].name
        assert label.isascii() and "_" not in label and "d_c" not in label, label
        assert not {"Price", "Radius"} & set(label.split()), label
        assert len(props[name].description) > 30 and "the paper's" not in props[name].description, name


def test_results_panel_shows_names_clip_list_and_the_string_on_run_boundaries(fresh, ext):
    bpy = fresh
    obj, action = su.build_rig(bpy, su.take(seed=1)[0])
    assert _draw(ext, bpy.context, "draw_results").labels == ["Not segmented yet"]
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    summary = json.loads(action["bs_segment_summary"])
    lay = _draw(ext, bpy.context, "draw_results")
    labels = lay.labels
    assert lay.lists == [("BSSEG_UL_clips", len(summary["segments"]))]
    assert {"bsseg.update_from_markers", "bsseg.merge_behaviors", "bsseg.split_behavior",
            "bsseg.copy_behavior_string", "bsseg.extract_cycle"} <= set(lay.operators)
    head = labels.index("Behavior String") + 1
    first = next(i for i in range(head, len(labels)) if re.fullmatch(r"(?:[A-Za-z]\d+)+", labels[i]))
    # the box first says what the letters and numbers are
    said = " ".join(labels[head:first])
    assert "Each letter is a group of alike poses" in said and "frames" in said, said
    last = next(i for i, l in enumerate(labels) if l.startswith("Each behaviour, its key word"))
    lines = labels[first:last]
    assert "".join(lines) == summary["behavior_string"]
    assert len(lines) > 1 and all(re.fullmatch(r"(?:[A-Za-z]\d+)+", line) for line in lines)   # no run broken
    assert f"{len(summary['behaviors'])} behaviours, {len(summary['cuts'])} cuts" in labels[0]
    fps = summary["fps"]
    for beh in summary["behaviors"]:
        words = ", ".join(beh["words"])
        k = labels.index(f"{beh['name']}: key word {words}")
        if beh["cycle_frames"]:          # the cycle says its unit, seconds first, as the clip list does
            assert labels[k + 1] == f"Cycle {beh['cycle_frames'] / fps:.2f} s ({beh['cycle_frames']:.0f} frames)"
    # the active clip's length and cycle under the list, with their units
    seg = summary["segments"][bpy.context.active_object.bs_segment_clip_index]
    assert f"Frames {seg['start']}-{seg['end']}, {(seg['end'] - seg['start'] + 1) / fps:.1f} s" in labels
    # cluster letters appear only in the string box: no other label holds a behaviour letter
    assert not any(l.startswith(("A:", "B:", "C:")) for l in labels)


def test_string_wraps_on_run_boundaries_to_the_width(ext):
    wrap = ext.ui.panels.wrap_runs
    text = "A512C84B1200A3D77"
    assert wrap(text, 8) == ["A512C84", "B1200A3", "D77"]
    assert wrap(text, 100) == [text]
    assert wrap("A123456789", 4) == ["A123456789"]                   # a long run stays whole
    assert wrap("", 10) == []


def test_copy_puts_the_whole_string_on_the_clipboard(fresh):
    bpy = fresh
    _obj, action = su.build_rig(bpy, su.take(seed=1)[0])
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    wm = bpy.context.window_manager
    wm.clipboard = "probe"
    if wm.clipboard != "probe":
        import pytest
        pytest.skip("this background session has no clipboard (the real-window test copies)")
    assert bpy.ops.bsseg.copy_behavior_string() == {'FINISHED'}
    assert wm.clipboard == json.loads(action["bs_segment_summary"])["behavior_string"]


def test_number_of_cuts_reaches_the_core(fresh, ext):
    bpy = fresh
    _obj, action = su.build_rig(bpy, su.take(seed=1)[0])
    settings = bpy.context.scene.bs_segment
    settings.n_cuts = 2
    assert settings.core_params()["n_cuts"] == 2
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    assert len(json.loads(action["bs_segment_summary"])["cuts"]) == 2
    settings.n_cuts = 0                                             # automatic again
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    assert len(json.loads(action["bs_segment_summary"])["cuts"]) == 3


def test_the_cut_price_is_the_presets_until_expert_values_are_used(fresh, ext):
    bpy = fresh
    import bs_segment as bs
    settings = bpy.context.scene.bs_segment
    assert settings.cut_penalty == pytest.approx(bs.PRESETS["default"]["cut_penalty"])
    assert settings.analysis_fps == pytest.approx(bs.PRESETS["default"]["analysis_fps"])
    settings.cut_penalty = 10 * bs.PRESETS["default"]["cut_penalty"]
    assert "cut_penalty" not in settings.core_params()                # the preset's own price
    settings.use_custom = True
    assert settings.core_params()["cut_penalty"] == pytest.approx(10 * bs.PRESETS["default"]["cut_penalty"])
    _obj, action = su.build_rig(bpy, su.take(seed=1)[0])
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}            # a high price: fewer cuts than 3
    assert len(json.loads(action["bs_segment_summary"])["cuts"]) < 3


def test_a_greyed_edit_button_says_why_in_the_panel(fresh, ext):
    bpy = fresh
    obj, action = su.build_rig(bpy, su.take(seed=1)[0])
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    obj.bs_segment_clip_index = 1                       # Behaviour 2's only clip: it cannot be split off
    said = " ".join(_draw(ext, bpy.context, "draw_results").labels)
    assert "Split: The selected clip is the only clip of Behaviour 2" in said, said
    obj.bs_segment_clip_index = 0                       # Behaviour 1 has two clips: nothing to explain
    assert "Split:" not in " ".join(_draw(ext, bpy.context, "draw_results").labels)
    with pytest.raises(RuntimeError, match="only clip of Behaviour 2"):
        obj.bs_segment_clip_index = 1
        bpy.ops.bsseg.split_behavior()


def test_the_merge_dialog_names_its_target_and_does_not_offer_it(fresh, ext):
    bpy = fresh
    obj, action = su.build_rig(bpy, su.take(seed=1)[0])
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    obj.bs_segment_clip_index = 1
    props = bpy.ops.bsseg.merge_behaviors.get_rna_type().properties
    assert props["into"].is_hidden
    fake = type("Props", (), {"into": 0})()
    items = ext.operators.edit._merge_items(fake, bpy.context)
    assert [i[1] for i in items] == ["Behaviour 1", "Behaviour 3"]


def test_an_extracted_cycle_is_shown_with_its_seam_and_can_be_played(fresh, ext):
    bpy = fresh
    obj, action = su.build_rig(bpy, su.take(seed=1)[0], root_travel=True)
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    assert bpy.ops.bsseg.extract_cycle(travel='CARRY') == {'FINISHED'}
    lay = _draw(ext, bpy.context, "draw_results")
    assert "bsseg.play_cycle" in lay.operators
    # what the loop closed (the source clip's mismatch, now gone), not a pop in the loop (issue 31)
    assert any(re.fullmatch("Closed a \\d+\\.\\d\u00b0 pose gap at the loop", l) for l in lay.labels), lay.labels
    assert any(re.fullmatch("and a \\d+\\.\\d\u00b0/frame speed gap", l) for l in lay.labels), lay.labels
    assert any(re.fullmatch(r"Root: closed a \d+\.\d cm height gap", l) for l in lay.labels), lay.labels
    assert not any("Seam" in l or " deg" in l for l in lay.labels), lay.labels
    assert any(re.fullmatch(r"Travel \d+ cm carried on", l) for l in lay.labels), lay.labels
    cycle = next(a for a in bpy.data.actions if "bs_segment_clip" in a)
    assert bpy.ops.bsseg.play_cycle(action=cycle.name) == {'FINISHED'}
    lay = _draw(ext, bpy.context, "draw_results")          # the cycle is active: its figures and the way back
    assert cycle.name in lay.labels and "bsseg.play_cycle" in lay.operators
    assert any(l.startswith("Closed a ") for l in lay.labels)
