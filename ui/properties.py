# SPDX-License-Identifier: GPL-3.0-or-later
"""Scene settings of the Segment operator (``scene.bs_segment``)."""

import bpy
from bpy.props import BoolProperty, EnumProperty, FloatProperty, PointerProperty, StringProperty

from ..bs_segment import presets as _presets


def _preset_values(name):
    """The preset's resolved parameter values (dict), or {} when unknown."""
    try:
        return dict(_presets.resolve_params(name))
    except Exception:   # noqa: BLE001 - a preset the UI cannot read just keeps the fields
        return {}


def _on_preset(self, _context):
    values = _preset_values(self.preset)
    for prop, key in (("theta", "theta"), ("alpha", "alpha"), ("beta", "beta")):
        if values.get(key) is not None:
            setattr(self, prop, float(values[key]))
    if values.get("neighbor_share") is not None:
        self.neighbor_share = float(values["neighbor_share"]) * 100.0
    fps = values.get("analysis_fps")
    self.analysis_fps = float(fps) if fps else 0.0


class BSSEG_PG_settings(bpy.types.PropertyGroup):
    preset: EnumProperty(
        name="Preset",
        description="Parameter set of the core",
        items=(
            ('default', "Default", "Rotation vectors, every density peak beyond d_c with 3 s of frames, "
                                   "behaviour units, a second look at long clips, cycles read from the poses "
                                   "(the benchmarked setting)"),
            ('paper', "Paper", "The paper's method literally: raw Euler angles at the source rate"),
        ),
        default='default',
        update=_on_preset,
    )
    use_custom: BoolProperty(
        name="Override Preset",
        description="Pass the values below to the core instead of the preset's own",
        default=False,
    )
    analysis_fps: FloatProperty(
        name="Analysis Rate",
        description="Samples per second the core analyses (0 = the action's frame rate)",
        default=120.0, min=0.0, max=1000.0, soft_max=240.0,
    )
    neighbor_share: FloatProperty(
        name="d_c Share",
        description="Cutoff distance rule: share of all pairwise distances below d_c, in percent",
        default=1.0, min=0.01, max=49.9, subtype='PERCENTAGE',
    )
    theta: FloatProperty(
        name="θ",
        description="Gap threshold on the normalised decision value gamma (the paper's centre rule only)",
        default=0.05, min=0.0001, max=0.9999, precision=4,
    )
    alpha: FloatProperty(
        name="α",
        description="Weight of the pose distance in the frame distance (Eq. 2)",
        default=1.0, min=0.001, soft_max=10.0,
    )
    beta: FloatProperty(
        name="β",
        description="Weight of the speed difference in the frame distance (Eq. 2)",
        default=0.0, min=0.0, soft_max=10.0,
    )
    bones: StringProperty(
        name="Bones",
        description="Comma-separated bone names to use (empty = every keyed bone except the root)",
        default="",
    )

    def core_params(self):
        """Keyword arguments for ``bs_segment.segment``."""
        params = {"preset": self.preset}
        if self.use_custom:
            params.update(
                analysis_fps=(self.analysis_fps or None),
                neighbor_share=self.neighbor_share / 100.0,
                theta=self.theta,
                alpha=self.alpha,
                beta=self.beta,
            )
        bones = [b.strip() for b in self.bones.split(",") if b.strip()]
        if bones:
            params["bones"] = bones
        return params


classes = (BSSEG_PG_settings,)
_register, _unregister = bpy.utils.register_classes_factory(classes)


def register():
    _register()
    bpy.types.Scene.bs_segment = PointerProperty(type=BSSEG_PG_settings)


def unregister():
    del bpy.types.Scene.bs_segment
    _unregister()
