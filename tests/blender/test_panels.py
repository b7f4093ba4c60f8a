"""The panels draw the stored results (drawn into a recording layout: no UI headless)."""

import json

import scene_utils as su


class RecordingLayout:
    """Takes every UILayout call the panels make and keeps the label texts and operators."""

    def __init__(self):
        self.labels, self.operators, self.props = [], [], []

    def __getattr__(self, name):
        if name in ("row", "column", "box", "split"):
            return lambda *a, **k: self
        return lambda *a, **k: None

    def label(self, *, text="", icon='NONE'):
        self.labels.append(text)

    def operator(self, idname, **_kw):
        self.operators.append(idname)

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
    assert {"preset", "analysis_fps", "neighbor_share", "theta", "alpha", "beta", "bones"} <= set(lay.props)
    assert lay.operators == ["bsseg.segment_action", "bsseg.split_to_actions",
                             "bsseg.extract_cycle", "bsseg.clear_segmentation"]
    assert "RigAction" in lay.labels


def test_results_panel_shows_string_words_cycles_and_clusters(fresh, ext):
    bpy = fresh
    _obj, action = su.build_rig(bpy, su.take(seed=1)[0])
    assert _draw(ext, bpy.context, "draw_results").labels == ["Not segmented yet"]
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    summary = json.loads(action["bs_segment_summary"])
    labels = _draw(ext, bpy.context, "draw_results").labels
    first = labels.index("Behavior String") + 1
    last = next(i for i, l in enumerate(labels) if l.startswith("Clusters:"))
    assert "".join(labels[first:last]) == summary["behavior_string"]
    assert f"Clusters: {summary['n_clusters']}   Cuts: {len(summary['cuts'])}" in labels
    for kw in summary["key_words"]:
        assert any(l.startswith(f"{kw['word']}  x{kw['count']}  window {kw['cycle_frames']:.1f} fr / ") for l in labels)
    for beh in summary["behaviors"]:
        assert any(l.startswith(f"{beh['letter']}: {beh['word']}") for l in labels)
