#!/usr/bin/env python3
"""Speed benchmark (not a test): 100 views of a textured glTF model (PBR maps,
10k+ triangles) through chiaro's Python package and through pyrender on Mesa
(EGL llvmpipe, or OSMesa), in the same run; prints ms per view as JSON.

Setup: bash bench/pyrender/setup.sh (a venv with pyrender, and the built chiaro wheel)
Usage: bench/pyrender/.venv/bin/python bench/pyrender/race.py [--views 100] [--size 640x480] [--threads N]
The model is made here (a UV sphere of 128x96 segments, 24k triangles, with
base-colour, normal and metallic-roughness maps) and written as .glb, so both
renderers load the same file.
"""

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np


def make_model(folder):
    """A textured PBR sphere as .glb (trimesh writes the glTF)."""
    import trimesh
    from PIL import Image

    mesh = trimesh.creation.uv_sphere(radius=1.0, count=[128, 96])
    v = mesh.vertices / np.linalg.norm(mesh.vertices, axis=1, keepdims=True)
    uv = np.c_[0.5 + np.arctan2(v[:, 0], v[:, 2]) / (2 * np.pi), 0.5 + np.arcsin(np.clip(v[:, 1], -1, 1)) / np.pi]
    y, x = np.mgrid[0:512, 0:512]
    checker = (((x // 32) + (y // 32)) % 2).astype(np.uint8)
    base = np.stack([checker * 200 + 40, 90 + checker * 60, 160 - checker * 100], -1).astype(np.uint8)
    bumps = np.sin(x / 512 * 40 * np.pi) * np.sin(y / 512 * 20 * np.pi)
    normal = np.stack([128 + 60 * bumps, 128 + 60 * np.roll(bumps, 8, 0), np.full_like(bumps, 230)], -1).astype(np.uint8)
    mr = np.stack([np.zeros_like(checker), 80 + checker * 120, checker * 200], -1).astype(np.uint8)
    material = trimesh.visual.material.PBRMaterial(
        baseColorTexture=Image.fromarray(base),
        normalTexture=Image.fromarray(normal),
        metallicRoughnessTexture=Image.fromarray(mr),
        metallicFactor=1.0,
        roughnessFactor=1.0,
    )
    mesh.visual = trimesh.visual.TextureVisuals(uv=uv, material=material)
    path = Path(folder) / "sphere.glb"
    mesh.export(path)
    return path, len(mesh.faces)


def look_at_gl(eye, target=(0.0, 0.0, 0.0)):
    """OpenGL camera-to-world pose (the camera looks along -z)."""
    eye = np.asarray(eye, float)
    z = eye - np.asarray(target, float)
    z /= np.linalg.norm(z)
    x = np.cross([0.0, 1.0, 0.0], z)
    x /= np.linalg.norm(x)
    pose = np.eye(4)
    pose[:3, 0], pose[:3, 1], pose[:3, 2], pose[:3, 3] = x, np.cross(z, x), z, eye
    return pose


def poses(n):
    return np.stack(
        [look_at_gl((3 * np.sin(a), 1.0 + 0.5 * np.sin(3 * a), 3 * np.cos(a))) for a in np.linspace(0, 2 * np.pi, n, endpoint=False)]
    )


def run_chiaro(model, views, w, h, k, threads):
    import chiaro

    folder = model.parent
    (folder / "scene.toml").write_text(
        f'[renderer]\nwidth = {w}\nheight = {h}\n[[objects]]\ngeometry = {{ type = "mesh", path = "{model.name}" }}\n'
        '[[lights]]\ntype = "directional"\nposition = [2, 3, 2]\nintensity = 3\n'
        '[[lights]]\ntype = "ambient"\nintensity = 0.3\n'
    )
    t0 = time.perf_counter()
    scene = chiaro.Scene.load(folder / "scene.toml")
    load = time.perf_counter() - t0
    cam = chiaro.Camera.from_intrinsics(k, w, h, convention="opengl", near=0.1, far=100)
    r = chiaro.Renderer(threads=threads)
    r.render(scene, cam, poses=views[:2], passes=("color", "depth"))  # warm-up: threads, buffers
    t0 = time.perf_counter()
    out = r.render(scene, cam, poses=views, passes=("color", "depth"))
    dt = time.perf_counter() - t0
    return {"ms_per_view": 1e3 * dt / len(views), "load_ms": 1e3 * load, "mean_color": float(out["color"].mean())}


def run_pyrender(model, views, w, h, k):
    os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
    import pyrender
    import trimesh

    t0 = time.perf_counter()
    tm = trimesh.load(model, force="mesh")
    scene = pyrender.Scene(ambient_light=[0.3, 0.3, 0.3])
    scene.add(pyrender.Mesh.from_trimesh(tm))
    scene.add(pyrender.DirectionalLight(intensity=3.0), pose=look_at_gl((2, 3, 2)))
    cam = pyrender.IntrinsicsCamera(fx=k[0, 0], fy=k[1, 1], cx=k[0, 2], cy=k[1, 2], znear=0.1, zfar=100)
    node = scene.add(cam, pose=views[0])
    renderer = pyrender.OffscreenRenderer(w, h)
    load = time.perf_counter() - t0
    for p in views[:2]:  # warm-up: context, shader compile, uploads
        scene.set_pose(node, p)
        renderer.render(scene)
    t0 = time.perf_counter()
    for p in views:
        scene.set_pose(node, p)
        color, depth = renderer.render(scene)
    dt = time.perf_counter() - t0
    renderer.delete()
    return {
        "ms_per_view": 1e3 * dt / len(views),
        "load_ms": 1e3 * load,
        "mean_color": float(color.mean()),
        "platform": os.environ["PYOPENGL_PLATFORM"],
    }


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--views", type=int, default=100)
    ap.add_argument("--size", default="640x480")
    ap.add_argument("--threads", type=int, default=0)
    ap.add_argument("--skip-pyrender", action="store_true")
    a = ap.parse_args()
    w, h = map(int, a.size.split("x"))
    k = np.array([[0.9 * w, 0, w / 2 - 0.5], [0, 0.9 * w, h / 2 - 0.5], [0, 0, 1]])
    with tempfile.TemporaryDirectory() as tmp:
        model, triangles = make_model(tmp)
        views = poses(a.views)
        result = {"views": a.views, "size": [w, h], "triangles": triangles, "cpus": os.cpu_count()}
        result["chiaro"] = run_chiaro(model, views, w, h, k, a.threads)
        if not a.skip_pyrender:
            try:
                result["pyrender"] = run_pyrender(model, views, w, h, k)
            except Exception as e:  # pyrender's GL setup fails in known ways headless; report it
                result["pyrender"] = {"error": f"{type(e).__name__}: {e}"}
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
