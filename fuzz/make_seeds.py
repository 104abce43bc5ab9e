#!/usr/bin/env python3
"""Writes the seed corpus fuzz/corpus/<target>/ from the repository's examples
and test models and /work/shared/assets (when present); small files only."""
import json, os, pathlib, struct, sys, tomllib

root = pathlib.Path(__file__).resolve().parent.parent
shared = pathlib.Path("/work/shared/assets/gltf-samples")
out = root / "fuzz" / "corpus"
LIMIT = 48 * 1024


def put(target, name, data):
    d = out / target
    d.mkdir(parents=True, exist_ok=True)
    (d / name).write_bytes(data)


def small(paths):
    return [p for p in paths if p.is_file() and p.stat().st_size <= LIMIT]


# Scene files: the examples as TOML, and the same structure as JSON.
for p in sorted((root / "examples").glob("*.toml")) + [root / "bench" / "race.toml"]:
    text = p.read_bytes()
    put("scene_toml", p.stem + ".toml", text)
    put("render", "toml-" + p.stem, b"\x02" + text)
    as_json = json.dumps(tomllib.loads(text.decode()), indent=1).encode()
    put("scene_json", p.stem + ".json", as_json)
    put("render", "json-" + p.stem, b"\x03" + as_json)

# glTF and GLB: self-contained files (embedded or binary buffers).
models = small(sorted((root / "crates/chiaro-io/tests/data/gltf").rglob("*.gl*")))
models += small([shared / "Box/glTF-Binary/Box.glb", shared / "BoxTextured/glTF-Binary/BoxTextured.glb",
                 shared / "SimpleTexture/glTF-Embedded/SimpleTexture.gltf", shared / "Cameras/glTF/Cameras.gltf"])
import base64


def embedded(p):
    """A .gltf with its external buffers and images as data URIs (the fuzz
    entry resolves no files); None when too big."""
    data = p.read_bytes()
    if p.suffix != ".gltf":
        return data
    doc = json.loads(data)
    for key, mime in (("buffers", "application/octet-stream"), ("images", None)):
        for item in doc.get(key, []):
            uri = item.get("uri")
            if uri and not uri.startswith("data:"):
                f = p.parent / uri
                m = mime or ("image/png" if uri.endswith(".png") else "image/jpeg")
                item["uri"] = "data:%s;base64,%s" % (m, base64.b64encode(f.read_bytes()).decode())
    out = json.dumps(doc).encode()
    return out if len(out) <= LIMIT * 2 else None


for p in models:
    data = embedded(p)
    if data is not None:
        put("gltf", p.name, data)
for p in models[:4]:
    put("render", "gltf-" + p.name, b"\x00" + (embedded(p) or p.read_bytes()))

# OBJ + NUL + MTL (the fuzz entry writes in.obj and in.mtl).
cube = b"""mtllib in.mtl
o cube
v -1 -1 -1
v 1 -1 -1
v 1 1 -1
v -1 1 -1
v -1 -1 1
v 1 -1 1
v 1 1 1
v -1 1 1
vt 0 0
vt 1 0
vt 1 1
vt 0 1
vn 0 0 1
vn 0 0 -1
usemtl red
f 5/1/1 6/2/1 7/3/1 8/4/1
f 1/1/2 4/4/2 3/3/2 2/2/2
g side
s 1
usemtl blue
f 1 2 6 5
f 2 3 7 6
f -1 -2 -3
"""
mtl = b"""newmtl red
Ka 0.1 0.1 0.1
Kd 0.8 0.1 0.1
Ks 0.5 0.5 0.5
Ns 32
d 1.0
illum 2
newmtl blue
Kd 0.1 0.1 0.8
map_Kd tex.png
map_Bump -bm 0.5 tex.png
norm tex.png
Tr 0.2
"""
put("obj_mtl", "cube", cube + b"\0" + mtl)
put("obj_mtl", "triangle", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
put("obj_mtl", "quad-uv", b"v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nf 1/1 2/2 3/3 4/4\n")
put("render", "obj-cube", b"\x01" + cube + b"\0" + mtl)

# Images: PNG and JPEG test images.
images = small(sorted((root / "crates/chiaro-io/tests/data").glob("*.jpg")))
images += small(sorted((root / "crates/chiaro-io/tests/data/gltf/TextureTransformTest").glob("*.png")))[:3]
images += small(sorted((root / "examples/textures").glob("*.png")))
for p in images:
    put("image", p.name, p.read_bytes())

# HDR: flat and run-length scanlines.
def hdr(w, h, rle):
    b = b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\nEXPOSURE=1.0\n\n-Y %d +X %d\n" % (h, w)
    for y in range(h):
        if rle:
            b += bytes([2, 2, w >> 8, w & 255])
            for c in range(4):
                b += bytes([128 + w, 128 if c == 3 else 64 + y]) if w < 128 else bytes([w]) + bytes(w)
        else:
            b += bytes([128, 64, 32, 129]) * w
    return b
put("hdr", "flat-4x2.hdr", hdr(4, 2, False))
put("hdr", "rle-16x4.hdr", hdr(16, 4, True))
put("hdr", "rgbe-8x8.hdr", hdr(8, 8, False).replace(b"#?RADIANCE", b"#?RGBE"))
