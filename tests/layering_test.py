#!/usr/bin/env python3
"""The layering of lib/src (docs/architecture.md, "Layers: ..."): every #include of a library source
or public header goes to its own folder or to a folder of a lower layer. A public header
(lib/include/eocal/X.h) belongs to the folder of its source X.cc. Exits 1 naming each violation."""
import os
import re
import sys

root = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "..")
src = os.path.join(root, "lib", "src")
inc = os.path.join(root, "lib", "include", "eocal")

line = next((l for l in open(os.path.join(root, "docs", "architecture.md"), encoding="utf-8")
             if l.startswith("Layers: ")), None)
if line is None:
    sys.exit("docs/architecture.md has no 'Layers: ' line")
levels = [[f.strip() for f in layer.split("|")] for layer in line[len("Layers: "):].split("→")]
level = {f: i for i, layer in enumerate(levels) for f in layer}

folders = sorted(d for d in os.listdir(src) if os.path.isdir(os.path.join(src, d)))
errors = []
if sorted(level) != folders:
    errors.append("the folders of lib/src %s are not those of the layering line %s"
                  % (folders, sorted(level)))
loose = [f for f in os.listdir(src) if os.path.isfile(os.path.join(src, f))]
if loose:
    errors.append("files outside a concept folder: " + ", ".join(loose))

# The folder of each source stem (a public header eocal/X.h belongs to X.cc's folder).
folder_of_stem = {}
for d in folders:
    for f in os.listdir(os.path.join(src, d)):
        folder_of_stem.setdefault(os.path.splitext(f)[0], d)
# Public headers without a source of their own.
folder_of_stem.update({"version": "base", "eocal": None})


def folder_of_include(name):
    if name.startswith("eocal/"):
        return folder_of_stem.get(os.path.splitext(name[len("eocal/"):])[0], "?")
    first = name.split("/")[0]
    return first if first in level else "?"


files = [(os.path.join(src, d, f), d) for d in folders for f in os.listdir(os.path.join(src, d))]
files += [(os.path.join(inc, h), folder_of_stem.get(h.split(".")[0], "?"))
          for h in os.listdir(inc) if h.endswith((".h", ".h.in"))]
for path, folder in files:
    if folder is None:
        continue
    rel = os.path.relpath(path, root)
    if folder == "?":
        errors.append(rel + ": a public header without a source in a concept folder")
        continue
    for n, text in enumerate(open(path, encoding="utf-8"), 1):
        m = re.match(r'\s*#\s*include\s+"([^"]+)"', text)
        if not m:
            continue
        target = folder_of_include(m.group(1))
        if target == "?" or target is None:
            errors.append("%s:%d: includes \"%s\", which is in no concept folder"
                          % (rel, n, m.group(1)))
        elif target != folder and level[target] >= level[folder]:
            errors.append("%s:%d: %s includes \"%s\" of %s, a folder %s"
                          % (rel, n, folder, m.group(1), target,
                             "of the same layer" if level[target] == level[folder] else "above it"))
for e in errors:
    print(e)
sys.exit(1 if errors else 0)
