"""Builds the zip Blender installs (Edit > Preferences > Add-ons > Install...): the add-on
cpc_blender with the cpc package (as installed in the Python running this, libcpc included)
inside it, so Blender needs no pip.  Blender's Python must have numpy and cffi (Debian's
blender uses the system Python 3, where python3-numpy and python3-cffi provide them).
Usage: python make_addon.py OUT.zip"""

import os
import sys
import zipfile

import cpc

HERE = os.path.dirname(os.path.abspath(__file__))


def add_tree(archive, folder, prefix):
    for root, dirs, files in os.walk(folder):
        dirs[:] = [d for d in dirs if d != "__pycache__"]
        for name in sorted(files):
            path = os.path.join(root, name)
            archive.write(path, os.path.join(prefix, os.path.relpath(path, folder)))


def main(out):
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as archive:
        add_tree(archive, os.path.join(HERE, "cpc_blender"), "cpc_blender")
        add_tree(archive, os.path.dirname(cpc.__file__), "cpc_blender/vendor/cpc")


if __name__ == "__main__":
    main(sys.argv[1])
