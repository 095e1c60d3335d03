"""The presets of cpc-bake (JSON, tools/presets/) as keyword arguments of synthesize."""

import json
import os

_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "presets")
# Keys whose name differs from the cpc_params field.
_RENAMED = {"w1": "tp_w1", "w2": "tp_w2"}
# Keys about the output rather than the model.
_OUTPUT = ("colormap", "displace", "bake", "channels", "correlation", "orientation_curvature")


def preset_names():
    """The presets shipped with the package ("lichen", "marble", "terrain", ...)."""
    return sorted(f[:-5] for f in os.listdir(_DIR) if f.endswith(".json"))


def load_preset(name_or_path):
    """(params, output): keyword arguments of synthesize, and the preset's output settings
    (colormap, displace, bake, ...).  A name of preset_names() or a path to a JSON preset."""
    path = name_or_path if os.path.sep in str(name_or_path) or str(name_or_path).endswith(".json") \
        else os.path.join(_DIR, name_or_path + ".json")
    with open(path, encoding="utf-8") as f:
        data = json.load(f)
    if not isinstance(data, dict):
        raise ValueError("preset %s: not a JSON object" % path)
    params, output = {}, {}
    for key, value in data.items():
        if key in _OUTPUT:
            output[key] = value
        elif key == "l_edges":
            params["l"], params["l_unit"] = value, "mean_edge"
        elif key == "L_frac":
            params["L"], params["L_unit"] = value, "bbox_diagonal"
        elif key in ("l", "L"):
            params[key], params[key + "_unit"] = value, "absolute"
        else:
            params[_RENAMED.get(key, key)] = value
    return params, output
