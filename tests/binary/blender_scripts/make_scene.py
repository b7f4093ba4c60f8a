"""Build a test scene inside the real Blender and save it.

blender -b --factory-startup --python make_scene.py -- OUT.blend TRUTH.json [LAYOUT]

LAYOUT is e.g. "A:300,B:300,A:300": behaviours and their lengths in frames at 30 fps.
The armature "Rig" has Euler (XYZ, ZXY) and quaternion bones keyed on every frame with a
behaviour-specific periodic motion; the scene also holds a user's own timeline marker, action
pose marker and NLA track, which the extension must leave alone. TRUTH.json gets the frame
range, the true cut frames and bit-exact digests of every F-curve.
"""
import json
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import bpy
import bsseg_blender_io as io

argv = sys.argv[sys.argv.index("--") + 1:]
out_blend, out_truth = argv[0], argv[1]
layout = argv[2] if len(argv) > 2 else "A:300,B:300,A:300"
FPS = 30
FRAME_START = 1

# (bone, parent, head, tail, rotation_mode)
BONES = [
    ("hips", None, (0, 0, 1.0), (0, 0, 1.2), "XYZ"),
    ("thigh.L", "hips", (0.15, 0, 1.0), (0.15, 0, 0.55), "XYZ"),
    ("shin.L", "thigh.L", (0.15, 0, 0.55), (0.15, 0, 0.1), "QUATERNION"),
    ("thigh.R", "hips", (-0.15, 0, 1.0), (-0.15, 0, 0.55), "XYZ"),
    ("shin.R", "thigh.R", (-0.15, 0, 0.55), (-0.15, 0, 0.1), "QUATERNION"),
    ("arm.L", "hips", (0.25, 0, 1.5), (0.7, 0, 1.5), "ZXY"),
    ("arm.R", "hips", (-0.25, 0, 1.5), (-0.7, 0, 1.5), "ZXY"),
]


def quat_x(deg):
    a = math.radians(deg) / 2
    return (math.cos(a), math.sin(a), 0.0, 0.0)


def pose(behavior, t):
    """Per-bone rotation (Euler degrees, X,Y,Z, or a quaternion) at time t.

    Cycle lengths are not whole frames and a small deterministic tremor is added, as in a
    capture: no two frames are exactly the same pose.
    """
    s = math.sin
    w = 2 * math.pi
    tremor = 0.8 * s(w * 1.37 * t) * s(w * 0.211 * t + 0.3)
    p = _pose(behavior, t, s, w)
    return {k: (tuple(x + tremor for x in v) if len(v) == 3 else quat_x(2 * math.degrees(math.acos(v[0])) + tremor))
            for k, v in p.items()}


def _pose(behavior, t, s, w):
    if behavior == "A":      # walk-like: legs in antiphase, ~1 s cycle, arms swing
        t = t / 1.037
        return {
            "hips": (0, 0, 3 * s(w * t)),
            "thigh.L": (35 * s(w * t), 0, 0), "thigh.R": (-35 * s(w * t), 0, 0),
            "shin.L": quat_x(30 + 25 * s(w * t + 1.5)), "shin.R": quat_x(30 - 25 * s(w * t + 1.5)),
            "arm.L": (0, 0, -70 + 20 * s(w * t)), "arm.R": (0, 0, 70 + 20 * s(w * t)),
        }
    if behavior == "B":      # wave: legs (nearly) still, left arm raised and waving, ~0.6 s cycle
        t = t / 0.97
        return {
            "hips": (0, 0, 0),
            "thigh.L": (5, 0, 0), "thigh.R": (5, 0, 0),
            "shin.L": quat_x(10), "shin.R": quat_x(10),
            "arm.L": (0, 40 * s(w * t / 0.6), 60), "arm.R": (0, 0, 70),
        }
    if behavior == "C":      # squat: both legs bend together, 2 s cycle
        k = 0.5 - 0.5 * math.cos(w * t / 2)
        return {
            "hips": (0, 0, 0),
            "thigh.L": (-80 * k, 0, 0), "thigh.R": (-80 * k, 0, 0),
            "shin.L": quat_x(110 * k), "shin.R": quat_x(110 * k),
            "arm.L": (60 * k, 0, -20), "arm.R": (60 * k, 0, 20),
        }
    raise SystemExit(f"unknown behaviour {behavior!r}")


segments = []
for item in layout.split(","):
    b, n = item.split(":")
    segments.append((b, int(n)))
n_frames = sum(n for _, n in segments)
frames = list(range(FRAME_START, FRAME_START + n_frames))
per_frame_behavior = [b for b, n in segments for _ in range(n)]

# Factory scene: remove everything, build the rig.
for ob in list(bpy.data.objects):
    bpy.data.objects.remove(ob)
scene = bpy.context.scene
scene.render.fps = FPS
scene.render.fps_base = 1.0
scene.frame_start = FRAME_START
scene.frame_end = FRAME_START + n_frames - 1

arm_data = bpy.data.armatures.new("RigData")
rig = bpy.data.objects.new("Rig", arm_data)
scene.collection.objects.link(rig)
bpy.context.view_layer.objects.active = rig
rig.select_set(True)
bpy.ops.object.mode_set(mode="EDIT")
for name, parent, head, tail, _mode in BONES:
    eb = arm_data.edit_bones.new(name)
    eb.head, eb.tail = head, tail
    if parent:
        eb.parent = arm_data.edit_bones[parent]
bpy.ops.object.mode_set(mode="OBJECT")
for name, _p, _h, _t, mode in BONES:
    rig.pose.bones[name].rotation_mode = mode

action = bpy.data.actions.new("Capture")
rig.animation_data_create()
rig.animation_data.action = action

# Key every frame: rotation curves per bone, plus a root translation.
samples = {name: [] for name, *_ in BONES}
for f, b in zip(frames, per_frame_behavior):
    t = (f - FRAME_START) / FPS
    p = pose(b, t)
    for name, seq in samples.items():
        seq.append(p[name])
for name, _p, _h, _t, mode in BONES:
    pb = rig.pose.bones[name]
    if mode == "QUATERNION":
        path, comps = pb.path_from_id("rotation_quaternion"), 4
        values = samples[name]
    else:
        path, comps = pb.path_from_id("rotation_euler"), 3
        values = [tuple(math.radians(v) for v in e) for e in samples[name]]
    for i in range(comps):
        fc = io.new_fcurve(rig, action, path, i, name)
        fc.keyframe_points.add(len(frames))
        co = []
        for f, v in zip(frames, values):
            co += [float(f), float(v[i])]
        fc.keyframe_points.foreach_set("co", co)
        fc.keyframe_points.foreach_set("interpolation", [1] * len(frames))  # LINEAR
        fc.update()
hips = rig.pose.bones["hips"]
for i in range(3):
    fc = io.new_fcurve(rig, action, hips.path_from_id("location"), i, "hips")
    fc.keyframe_points.add(len(frames))
    co = []
    for f in frames:
        # the hips bone points up: its local z is across the floor, so the root glides forward
        co += [float(f), 0.01 * (f - FRAME_START) if i == 2 else 0.0]
    fc.keyframe_points.foreach_set("co", co)
    fc.update()

# A user's own things the extension must keep.
scene.timeline_markers.new("user mark", frame=FRAME_START + 5)
action.pose_markers.new("user pose").frame = FRAME_START + 7
user_action = bpy.data.actions.new("UserPose")
user_action.use_fake_user = True
track = rig.animation_data.nla_tracks.new()
track.name = "User Track"
track.mute = True
rig.animation_data.action = user_action      # 4.4+ makes F-curves for the assigned slot
fc = io.new_fcurve(rig, user_action, hips.path_from_id("location"), 2, "hips")
fc.keyframe_points.insert(FRAME_START, 0.0)
fc.keyframe_points.insert(FRAME_START + 10, 0.0)
rig.animation_data.action = action
strip = track.strips.new("User Strip", FRAME_START, user_action)
strip.name = "User Strip"
strip.mute = True
rig.animation_data.action = action   # strips.new must not steal the assignment; make sure

cuts = []
pos = FRAME_START
for b, n in segments[:-1]:
    pos += n
    cuts.append(pos)
truth = {
    "layout": [[b, n] for b, n in segments],
    "fps": FPS,
    "frame_start": FRAME_START,
    "frame_end": FRAME_START + n_frames - 1,
    "n_frames": n_frames,
    "cuts": cuts,
    "segments": [[b, s, s + n - 1] for (b, n), s in zip(segments, [FRAME_START] + cuts)],
    "armature": rig.name,
    "action": action.name,
    "digests": io.action_digests(action),
    "blender": bpy.app.version_string,
}
with open(out_truth, "w") as fh:
    json.dump(truth, fh, indent=1)
bpy.ops.wm.save_as_mainfile(filepath=out_blend)
print("BSSEG_SCENE " + json.dumps({"blend": out_blend, "cuts": cuts, "n_fcurves": len(truth["digests"])}))
