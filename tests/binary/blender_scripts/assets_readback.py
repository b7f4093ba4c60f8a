"""Dump the Action assets of an asset-library .blend, as JSON, from inside the real Blender.

blender -b --factory-startup library_assets.blend --python assets_readback.py

Prints `BSSEG_ASSETS {json}`: per action its asset flag, catalogue id, tags, frame range and the
frames of its first and last keys; and how many objects the file holds.
"""
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import bpy
import bsseg_blender_io as io

actions = []
for a in bpy.data.actions:
    xs = [k.co[0] for fc in io.action_fcurves(a) for k in fc.keyframe_points]
    actions.append({"name": a.name, "asset": a.asset_data is not None,
                    "catalog": a.asset_data.catalog_id if a.asset_data else None,
                    "tags": sorted(t.name for t in a.asset_data.tags) if a.asset_data else [],
                    "range": [a.frame_range[0], a.frame_range[1]], "keys": [min(xs), max(xs)] if xs else None})
print("BSSEG_ASSETS " + json.dumps({"actions": actions, "objects": len(bpy.data.objects)}))
