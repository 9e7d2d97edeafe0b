"""Reads a DXF with ezdxf (https://ezdxf.mozman.at, MIT), a CAD library no one here
wrote, and reports what a CAD user would see, as JSON on stdout:
- the repairs and errors of ezdxf's recover/audit (a clean file has none),
- $INSUNITS and the entity counts per layer,
- per layer: circle centres and radii, closed polylines and their bounding boxes,
- what ezdxf's own renderer (drawing add-on, SVG backend) draws: paths and opacities.
Usage: python3 dxf_check.py FILE.dxf
"""
import json
import re
import sys

import ezdxf
from ezdxf import bbox, recover
from ezdxf.addons.drawing import Frontend, RenderContext, layout, svg

path = sys.argv[1]
doc, auditor = recover.readfile(path)
msp = doc.modelspace()
layers = {}
for e in msp:
    info = layers.setdefault(e.dxf.layer, {"circles": [], "polylines": [], "texts": [], "lines": 0})
    kind = e.dxftype()
    if kind == "CIRCLE":
        c = e.dxf.center
        info["circles"].append([c.x, c.y, e.dxf.radius])
    elif kind == "LWPOLYLINE":
        box = bbox.extents([e])
        info["polylines"].append(
            {"closed": bool(e.closed), "min": [box.extmin.x, box.extmin.y], "max": [box.extmax.x, box.extmax.y]}
        )
    elif kind == "TEXT":
        info["texts"].append(e.dxf.text)
    elif kind == "LINE":
        info["lines"] += 1
backend = svg.SVGBackend()
Frontend(RenderContext(doc), backend).draw_layout(msp)
drawn = backend.get_string(layout.Page(0, 0, layout.Units.mm))
opacities = sorted(set(re.findall(r'(?:stroke|fill)-opacity[=:]\s*"?([0-9.]+)', drawn)))
json.dump(
    {
        "version": doc.dxfversion,
        "insunits": doc.header.get("$INSUNITS", 0),
        "fixes": [f.message for f in auditor.fixes],
        "errors": [f.message for f in auditor.errors],
        "layers": layers,
        "rendered_paths": drawn.count("<path"),
        "rendered_opacities": opacities,
    },
    sys.stdout,
)
