"""The README's Python figure: the marble preset on a torus, baked and rendered by libcpc.
Usage: python torus_marble.py OUT.png"""

import sys

import cpc

mesh = cpc.Mesh.torus(1.0, 0.4, 192, 96)
params, output = cpc.load_preset("marble")
field = cpc.synthesize(mesh, **params)
atlas = cpc.Atlas(mesh, resolution=1024)
image = cpc.bake(field, atlas)
image.write_preview(atlas, sys.argv[1], view_size=320, views=3, colormap=output["colormap"])
