"""Words an animator reads (issue 31): labels that fit the sidebar, greyed where the preset
ignores a value, a cycle said as "No cycle" when there is none, the key words explained, and
tooltips that say what a value changes for the user, not how the algorithm works."""

import json

import pytest

import bs_segment as bs
import scene_utils as su

EXPERT = ("analysis_fps", "cut_penalty", "neighbor_share", "theta", "alpha", "beta")


class Layout:
    """A recording UILayout: every row or column is a child, so a property knows whether its
    row was made inactive or disabled."""

    def __init__(self, parent=None):
        self.parent, self.active, self.enabled = parent, True, True
        self.root = parent.root if parent else self
        if parent is None:
            self.labels, self.props = [], {}

    def _live(self):
        node, active, enabled = self, True, True
        while node is not None:
            active, enabled = active and node.active, enabled and node.enabled
            node = node.parent
        return active, enabled

    def __getattr__(self, name):
        if name in ("row", "column", "box", "split"):
            return lambda *a, **k: Layout(self)
        return lambda *a, **k: None

    def label(self, *, text="", icon='NONE'):
        self.root.labels.append(text)

    def operator(self, *_a, **_k):
        return type("OperatorProps", (), {})()

    def prop(self, data, name, **_kw):
        assert hasattr(data, name), name
        self.root.props[name] = self._live()

    def template_list(self, *_a, **_k):
        pass


def _draw(ext, context, which):
    panel = type("PanelSelf", (), {})()
    panel.layout = Layout()
    getattr(ext.ui.panels._BehaviorPanel, which)(panel, context)
    return panel.layout


@pytest.mark.parametrize("preset,greyed", [("default", {"theta"}), ("posture", {"theta"}),
                                           ("paper", {"cut_penalty"})])
def test_an_expert_value_the_preset_ignores_is_greyed(fresh, ext, preset, greyed):
    bpy = fresh
    su.build_rig(bpy, su.take(seed=1)[0])
    settings = bpy.context.scene.bs_segment
    settings.preset = preset
    settings.use_custom = True
    lay = _draw(ext, bpy.context, "draw_expert")
    assert {n for n in EXPERT if not lay.props[n][0]} == greyed
    assert all(lay.props[n][1] for n in EXPERT)                 # greyed, still editable
    settings.use_custom = False
    lay = _draw(ext, bpy.context, "draw_expert")
    assert not any(lay.props[n][1] for n in EXPERT)              # off: none is passed


def test_expert_labels_fit_and_tooltips_say_what_they_change(fresh, ext):
    bpy = fresh
    props = bpy.context.scene.bs_segment.bl_rna.properties
    # the longest label the default sidebar showed whole in the real window is "Close Pose Pairs"
    assert max(len(props[n].name) for n in EXPERT) <= len("Close Pose Pairs"), [props[n].name for n in EXPERT]
    assert props["theta"].name == "Group Cutoff"
    jargon = ("density", "standout", "denser", "quantile", "kernel", "gamma", "delta", "d_c", "Eq.", "cutoff distance")
    for n in EXPERT:
        text = props[n].description
        assert not [w for w in jargon if w in text], (n, text)
        # each says first what turning it up or down does for the user
        head = text.split(":")[0]
        assert head in ("Higher", "Lower", "Larger"), (n, text)
        assert any(w in text for w in ("more", "fewer", "faster", "ignored")), (n, text)


def test_no_cycle_reads_no_cycle_and_the_key_words_are_explained(fresh, ext):
    bpy = fresh
    motion, _truth = bs.synthetic.make_held_pose_take(seed=0)
    obj, action = su.build_rig(bpy, motion)
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    summary = json.loads(action["bs_segment_summary"])
    held = next(i for i, s in enumerate(summary["segments"]) if not s["cycle_frames"])
    obj.bs_segment_clip_index = held
    labels = _draw(ext, bpy.context, "draw_results").labels
    assert "No cycle" in labels
    assert not any("Cycle no cycle" in l or "cycle no cycle" in l for l in labels), labels
    text = " ".join(labels)
    assert "key word (the groups of poses it repeats, in order)" in text, labels
    for beh in summary["behaviors"]:
        words = ", ".join(beh.get("words") or ([beh["word"]] if beh.get("word") else []))
        want = f"{beh['name']}: key word {words}" if words else f"{beh['name']}: no key word"
        assert want in labels, (want, labels)
