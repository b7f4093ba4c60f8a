# SPDX-License-Identifier: GPL-3.0-or-later
"""Scene settings of the Segment operator (``scene.bs_segment``)."""

import bpy
from bpy.props import (BoolProperty, CollectionProperty, EnumProperty, FloatProperty, IntProperty, PointerProperty,
                       StringProperty)

from ..bs_segment import presets as _presets


def _preset_values(name):
    """The preset's resolved parameter values (dict), or {} when unknown."""
    try:
        return dict(_presets.resolve_params(name))
    except Exception:   # noqa: BLE001 - a preset the UI cannot read just keeps the fields
        return {}


#: Expert values a preset does not use: name -> test on the preset's values.
_IGNORED = {"theta": lambda v: v.get("center_rule") != "gap",          # only the paper's gap rule reads it
            "cut_penalty": lambda v: v.get("analysis") != "kernel"}    # the paper's cuts have no price


def ignored_by_preset(preset, name):
    """True when the preset ``preset`` does not use the expert value ``name`` (greyed in the panel)."""
    test = _IGNORED.get(name)
    return bool(test and test(_preset_values(preset)))


def _on_preset(self, _context):
    values = _preset_values(self.preset)
    for prop, key in (("theta", "theta"), ("alpha", "alpha"), ("beta", "beta")):
        if values.get(key) is not None:
            setattr(self, prop, float(values[key]))
    if values.get("neighbor_share") is not None:
        self.neighbor_share = float(values["neighbor_share"]) * 100.0
    fps = values.get("analysis_fps")
    self.analysis_fps = float(fps) if fps else 0.0
    if values.get("min_segment_seconds") is not None:
        self.min_segment_seconds = float(values["min_segment_seconds"])
    if values.get("cut_penalty") is not None:
        self.cut_penalty = float(values["cut_penalty"])


_DEFAULTS = _preset_values("default")


def _on_analysis_fps(self, _context):
    """0 is the action's own rate; from there on the core needs at least 1 sample per second."""
    if 0.0 < self.analysis_fps < 1.0:
        self.analysis_fps = 1.0


class BSSEG_PG_settings(bpy.types.PropertyGroup):
    preset: EnumProperty(
        name="Preset",
        description="Starting values for the analysis: Default is the benchmarked setting, "
                    "Posture the same for posture and locomotion only, Paper the published method as written",
        items=(
            ('default', "Default", "The benchmarked setting: compares the bones' rotations and how the root "
                                   "travels, cuts where the clips are told apart best for the price of a cut, "
                                   "and reads each clip's cycle from its poses"),
            ('posture', "Posture", "Cuts where the whole body's posture or locomotion changes (standing, "
                                   "walking, sitting, standing up, leaning down), not at gestures of the arms; "
                                   "clips of 1 s and more"),
            ('paper', "Paper", "The paper's method literally: raw Euler angles at the source rate"),
        ),
        default='default',
        update=_on_preset,
    )
    n_cuts: IntProperty(
        name="Number of Cuts",
        description="Cut the action into exactly this many + 1 clips; 0 = let the analysis decide (automatic)",
        default=0, min=0, soft_max=50,
    )
    min_segment_seconds: FloatProperty(
        name="Shortest Clip",
        description="No clip is shorter than this: the shortest behaviour you would keep. It does not change "
                    "how many cuts are made elsewhere (use Fewer / More Cuts after Segment for that). Left at "
                    "the preset's value with a Number of Cuts, it gives way to half an even share of the action",
        default=float(_DEFAULTS.get("min_segment_seconds") or 1.0), min=0.0, soft_max=20.0, unit='TIME_ABSOLUTE',
    )
    use_custom: BoolProperty(
        name="Use Expert Values",
        description="Pass the values below to the analysis instead of the preset's own "
                    "(for reproducing the paper or experimenting; the preset is the benchmarked setting)",
        default=False,
    )
    analysis_fps: FloatProperty(
        name="Analysis Rate",
        description="Lower: faster, but a behaviour shorter than a few of these steps may be missed; higher: "
                    "slower. Poses per second the analysis looks at, 1-1000 (0 = every frame of the action)",
        default=float(_DEFAULTS.get("analysis_fps") or 0.0), min=0.0, max=1000.0, soft_max=240.0,
        update=_on_analysis_fps,
    )
    cut_penalty: FloatProperty(
        name="Cut Threshold",
        description="Higher: fewer cuts, longer clips; lower: more cuts, shorter clips (Default and Posture "
                    "presets; Paper ignores it). A cut is made only where the clips on either side differ by "
                    "more than this many seconds of the action's own variation",
        default=float(_DEFAULTS.get("cut_penalty") or 1.5), min=0.001, soft_max=10.0, precision=2,
    )
    neighbor_share: FloatProperty(
        name="Close Pose Pairs",
        description="Larger: fewer, broader pose groups (letters), a shorter Behavior String; smaller: more, "
                    "finer groups. The percentage of all pairs of poses that count as alike",
        default=1.0, min=0.01, max=49.9, subtype='PERCENTAGE',
    )
    theta: FloatProperty(
        name="Group Cutoff",
        description="Lower: more pose groups (letters), higher: fewer, for the Paper preset only (Default and "
                    "Posture find the groups by the poses' own spread and ignore it)",
        default=0.05, min=0.0001, max=0.9999, precision=4,
    )
    alpha: FloatProperty(
        name="Pose Weight",
        description="Higher: the pose groups (letters) follow how the body is posed more, and its speed less "
                    "(Speed Weight)",
        default=1.0, min=0.001, soft_max=10.0,
    )
    beta: FloatProperty(
        name="Speed Weight",
        description="Higher: alike poses held at a different speed fall into different pose groups (letters); "
                    "0: speed is ignored",
        default=0.0, min=0.0, soft_max=10.0,
    )
    name_by_kind: BoolProperty(
        name="Name by Kind",
        description="Name behaviours by what the body does (Walk, Walk 2, Sit Down, Arms ...) where its measures "
                    "say it, else Behaviour N; off: always Behaviour N. Names you give always win",
        default=True,
    )
    bones: StringProperty(
        name="Bones",
        description="Comma-separated names of the bones to look at (empty = every keyed bone except the root)",
        default="",
    )

    def core_params(self):
        """Keyword arguments for ``bs_segment.segment``."""
        params = {"preset": self.preset}
        if "n_cuts" in _presets.PARAMETERS:
            params["n_cuts"] = int(self.n_cuts)
        if abs(self.min_segment_seconds - float(_preset_values(self.preset).get("min_segment_seconds") or 0)) > 1e-9:
            params["min_segment_seconds"] = float(self.min_segment_seconds)
        if self.use_custom:
            params.update(
                analysis_fps=(self.analysis_fps or None),
                cut_penalty=self.cut_penalty,
                neighbor_share=self.neighbor_share / 100.0,
                theta=self.theta,
                alpha=self.alpha,
                beta=self.beta,
            )
        bones = [b.strip() for b in self.bones.split(",") if b.strip()]
        if bones:
            params["bones"] = bones
        return params


def _on_rename(self, context):
    """A behaviour name edited in the clip list: rename the behaviour everywhere."""
    from ..operators import output
    obj = self.id_data
    if obj is None or obj.animation_data is None or obj.animation_data.action is None:
        return
    output.rename_behavior(obj, self.number, self.name)


def _on_active_clip(self, context):
    """A row clicked in the clip list: jump to the clip and select its strip."""
    from ..operators import output
    strip = output.show_clip(self, context, self.bs_segment_clip_index)
    screen = getattr(context, "screen", None)
    if strip is None or screen is None or context.window is None:
        return
    for area in screen.areas:                       # frame the strip in every NLA editor shown
        region = next((r for r in area.regions if r.type == 'WINDOW'), None)
        if area.type == 'NLA_EDITOR' and region is not None:
            try:
                with context.temp_override(window=context.window, area=area, region=region):
                    bpy.ops.nla.view_selected()
            except (RuntimeError, TypeError):
                pass


class BSSEG_PG_clip(bpy.types.PropertyGroup):
    """One row of the clip list (filled from the stored summary, see operators/output.py)."""
    name: StringProperty(
        name="Behaviour",
        description="Name of this clip's behaviour: edit it to rename the behaviour's track, strips and markers "
                    "(the name is kept when Segment runs again and finds the behaviour again)",
        update=_on_rename,
    )
    number: IntProperty(name="Behaviour Number", description="Behaviours are numbered in order of first appearance")
    start: IntProperty(name="Start", description="First frame of the clip")
    end: IntProperty(name="End", description="Last frame of the clip")
    seconds: FloatProperty(name="Seconds", description="Length of the clip in seconds")
    cycle_frames: FloatProperty(name="Cycle", description="The clip's own cycle length in frames (0: no cycle); "
                                                          "the list shows it in seconds")
    details: StringProperty(name="Measures", description="What the clip's kind was read from: speed, cycle, "
                                                         "turn rate, pelvis height, time in the air, limbs")


classes = (BSSEG_PG_settings, BSSEG_PG_clip)
_register, _unregister = bpy.utils.register_classes_factory(classes)


def register():
    _register()
    bpy.types.Scene.bs_segment = PointerProperty(type=BSSEG_PG_settings)
    bpy.types.Object.bs_segment_clips = CollectionProperty(type=BSSEG_PG_clip)
    bpy.types.Object.bs_segment_clip_index = IntProperty(
        name="Active Clip", description="Click a clip to jump to it and select its strip", update=_on_active_clip)


def unregister():
    del bpy.types.Object.bs_segment_clip_index
    del bpy.types.Object.bs_segment_clips
    del bpy.types.Scene.bs_segment
    _unregister()
