"""What the real-window session measures in the file it drives (window_session.py imports it;
both are copied beside each other into the Blender root): the root's leftover gap and heading
over an extracted cycle, the per-frame steps across its seam, and a stand-in layout that
collects the texts a panel draws."""

import json

import bpy

def root_gap(obj, tag, root="root"):
    """The source root's rotation gap between the cycle's first and last frame in world axes: its
    whole angle, its turn about up (the twist, -180..180) and the angle left once that turn is
    taken out (the swing; degrees)."""
    import math
    from mathutils import Euler
    src = bpy.data.actions[tag["source"]]
    slot = getattr(obj.animation_data, "action_slot", None)
    if slot is not None and not hasattr(src, "fcurves"):
        from bpy_extras import anim_utils
        fcs = list(anim_utils.action_get_channelbag_for_slot(src, slot).fcurves)
    else:
        fcs = list(src.fcurves)
    path = f'pose.bones["{root}"].rotation_euler'
    idx = {fc.array_index: fc for fc in fcs if fc.data_path == path}
    mode = obj.pose.bones[root].rotation_mode
    a = (obj.matrix_world.to_3x3() @ obj.pose.bones[root].bone.matrix_local.to_3x3()).normalized().to_quaternion()
    world = [a @ Euler([idx[i].evaluate(f) if i in idx else 0.0 for i in range(3)], mode).to_quaternion()
             @ a.inverted() for f in (tag["start"], tag["end"])]
    d = world[1] @ world[0].inverted()
    if d.w < 0.0:
        d.negate()
    whole = math.degrees(d.angle)
    return {"whole_deg": min(whole, 360.0 - whole),
            "twist_deg": math.degrees(2.0 * math.atan2(d.z, d.w)),
            "swing_deg": math.degrees(2.0 * math.acos(min(1.0, math.hypot(d.w, d.z))))}


def cycle_heading(obj, act, root="root"):
    """The extracted cycle's root heading over one loop (degrees from frame 0, the vertical part
    of each frame's world rotation step summed): its smallest and largest, and at the last frame
    (the twist about up of its rotation from frame 0's, -180..180)."""
    import math
    from mathutils import Euler
    tag = json.loads(act["bs_segment_clip"])
    slot = act.slots[0] if hasattr(act, "slots") and len(act.slots) else None
    if slot is not None and not hasattr(act, "fcurves"):
        from bpy_extras import anim_utils
        fcs = list(anim_utils.action_get_channelbag_for_slot(act, slot).fcurves)
    else:
        fcs = list(act.fcurves)
    idx = {fc.array_index: fc for fc in fcs if fc.data_path == f'pose.bones["{root}"].rotation_euler'}
    mode = obj.pose.bones[root].rotation_mode
    a = (obj.matrix_world.to_3x3() @ obj.pose.bones[root].bone.matrix_local.to_3x3()).normalized().to_quaternion()
    world = [a @ Euler([idx[i].evaluate(f) if i in idx else 0.0 for i in range(3)], mode).to_quaternion()
             @ a.inverted() for f in range(tag["end"] - tag["start"] + 1)]
    heading = [0.0]
    for q0, q1 in zip(world, world[1:]):
        step = q1 @ q0.inverted()
        if step.w < 0.0:
            step.negate()
        heading.append(heading[-1] + math.degrees(2.0 * math.atan2(step.z, step.w)))
    end = world[-1] @ world[0].inverted()
    if end.w < 0.0:
        end.negate()
    return {"end_deg": math.degrees(2.0 * math.atan2(end.z, end.w)), "min_deg": min(heading), "max_deg": max(heading)}


def seam_steps(obj, act, root="root"):
    """The largest step of the root's world position (cm) and of any bone's rotation (degrees)
    between half frames across the loop's seams and inside the loops, over three loops."""
    import math
    from mathutils import Euler, Quaternion, Vector
    tag = json.loads(act["bs_segment_clip"])
    length = tag["end"] - tag["start"]
    slot = act.slots[0] if hasattr(act, "slots") and len(act.slots) else None
    if slot is not None and not hasattr(act, "fcurves"):
        from bpy_extras import anim_utils
        fcs = list(anim_utils.action_get_channelbag_for_slot(act, slot).fcurves)
    else:
        fcs = list(act.fcurves)
    curves = {(fc.data_path, fc.array_index): fc for fc in fcs}
    frames = [0.5 * i for i in range(6 * length + 1)]            # the loop starts at frame 0
    seam = {i for i in range(len(frames) - 1) for t in (float(length), 2.0 * length)
            if frames[i] <= t <= frames[i + 1]}
    axes = obj.matrix_world.to_3x3() @ obj.pose.bones[root].bone.matrix_local.to_3x3()
    pos = [axes @ Vector([curves[(f'pose.bones["{root}"].location', i)].evaluate(f) for i in range(3)])
           for f in frames]
    out = {"length": length, "travel_m": list((pos[-1] - pos[0])[:]), "seam": {}, "inside": {}}
    steps = {"root_cm": [100 * (pos[i + 1] - pos[i]).length for i in range(len(frames) - 1)]}
    rot = []
    for pb in obj.pose.bones:
        path = f'pose.bones["{pb.name}"].rotation_euler'
        idx = [curves.get((path, i)) for i in range(3)]
        if any(idx):
            qs = [Euler([fc.evaluate(f) if fc else 0.0 for fc in idx], pb.rotation_mode).to_quaternion()
                  for f in frames]
            # the shortest arc: two Euler sets of one rotation can give quaternions of opposite sign
            rot.append([math.degrees(min(a, 2 * math.pi - a)) for a in
                        (qs[i].rotation_difference(qs[i + 1]).angle for i in range(len(frames) - 1))])
    steps["rotation_deg"] = [max(col) for col in zip(*rot)] if rot else [0.0]
    euler = [max(abs(curves[(f'pose.bones["{root}"].rotation_euler', i)].evaluate(frames[k + 1])
                     - curves[(f'pose.bones["{root}"].rotation_euler', i)].evaluate(frames[k]))
                 for i in range(3) if (f'pose.bones["{root}"].rotation_euler', i) in curves)
             for k in range(len(frames) - 1)]
    steps["root_euler_rad"] = euler
    for k, v in steps.items():
        out["seam"][k] = max(v[i] for i in seam)
        out["inside"][k] = max(v[i] for i in range(len(v)) if i not in seam)
    return out


class TextLayout:
    """Stands in for a UILayout: keeps each text a panel puts in a row, with the share of the
    row's width it gets (``split`` factors) and whether an icon takes room before it."""

    def __init__(self, share=1.0, texts=None):
        self.share, self.texts = share, texts if texts is not None else []
        self.use_property_split = self.use_property_decorate = False
        self.enabled, self.alignment = True, 'EXPAND'

    def row(self, *a, **k):
        return TextLayout(self.share, self.texts)

    column = box = row

    def split(self, factor=0.5, **_k):
        outer = self

        class Split(TextLayout):
            first = [True]

            def _part(self):
                share = outer.share * (factor if self.first[0] else 1.0 - factor)
                self.first[0] = False
                return TextLayout(share, outer.texts)

            def prop(self, *a, **k):
                return self._part().prop(*a, **k)

            def label(self, **k):
                return self._part().label(**k)

            def row(self, *a, **k):
                return self._part()

            column = row
        return Split(self.share, self.texts)

    def label(self, *, text="", icon='NONE', **_k):
        self.texts.append((text, self.share, icon != 'NONE'))

    def operator(self, idname, *, text=None, icon='NONE', **_k):
        if text is None:
            mod, name = idname.split(".")
            text = getattr(getattr(bpy.ops, mod), name).get_rna_type().name
        self.texts.append((text, self.share, icon != 'NONE'))
        return type("Props", (), {})()

    def prop(self, data, name, *, text=None, **_k):
        if text is None:
            text = data.bl_rna.properties[name].name
        if text:
            self.texts.append((text, self.share * (0.4 if self.use_property_split else 1.0), False))

    def template_list(self, *_a, **_k):
        pass

    def separator(self, *a, **k):
        pass
