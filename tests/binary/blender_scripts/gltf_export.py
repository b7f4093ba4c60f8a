"""Split to Actions, Extract Cycle and Blender's own glTF export, inside the real Blender.

blender -b --factory-startup --addons EXT segmented.blend --python gltf_export.py -- OUT.glb

The armature of the segmented file is made active, Split to Actions and Extract Cycle run,
then `export_scene.gltf` in Animation mode Actions with every other option at its default.
Prints `BSSEG_GLTF {json}`: the clip actions (name, source frames), the cycle (name, length),
the source action's name, the other (the user's) actions, the scene's rate, the export's seconds and what it printed.
"""
import json
import sys
import time

import addon_utils
import bpy

out = sys.argv[sys.argv.index("--") + 1]
obj = next(o for o in bpy.data.objects if o.type == 'ARMATURE' and o.animation_data and o.animation_data.action
           and "bs_segment_summary" in o.animation_data.action)
bpy.context.view_layer.objects.active = obj
source = obj.animation_data.action.name
result = {"split": sorted(bpy.ops.bsseg.split_to_actions()), "extract": sorted(bpy.ops.bsseg.extract_cycle())}
tags = {a.name: json.loads(a["bs_segment_clip"]) for a in bpy.data.actions if "bs_segment_clip" in a}
if not addon_utils.check("io_scene_gltf2")[1]:
    addon_utils.enable("io_scene_gltf2", default_set=False)
t0 = time.perf_counter()
result["export"] = sorted(bpy.ops.export_scene.gltf(filepath=out, export_animation_mode='ACTIONS'))
result.update(seconds=time.perf_counter() - t0, source=source, fps=bpy.context.scene.render.fps,
              clips={n: [t["start"], t["end"]] for n, t in tags.items() if t["kind"] == "clip"},
              cycles={n: t["end"] - t["start"] for n, t in tags.items() if t["kind"] == "cycle"},
              users=sorted(a.name for a in bpy.data.actions if a.name not in tags and a.name != source))
print("BSSEG_GLTF " + json.dumps(result))
