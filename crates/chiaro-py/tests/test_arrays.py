"""Zero-copy outputs, flat memory over many renders, renders from several threads."""

import threading

import numpy as np

import chiaro
from conftest import ROOT

PASSES = ("color", "color_linear", "rgba", "depth", "range", "normal", "object_id", "uv", "albedo")


def small_scene(w=32, h=24):
    scene = chiaro.Scene()
    scene.width, scene.height = w, h
    scene.add(chiaro.Mesh(chiaro.SphereGeometry(1, 16, 8), chiaro.MeshPhongMaterial(color=0x3366CC), name="ball"))
    scene.add(chiaro.DirectionalLight(intensity=2, position=(1, 2, 3), cast_shadow=True))
    cam = chiaro.PerspectiveCamera(50, w / h, 0.1, 100)
    cam.position = (0, 0, 4)
    scene.camera = cam
    return scene


def test_arrays_own_rusts_buffers():
    out = chiaro.Renderer().render(small_scene(), passes=PASSES)
    dtypes = {"color": np.uint8, "rgba": np.uint8, "object_id": np.uint32}
    for name in PASSES:
        a = out[name]
        assert a.dtype == dtypes.get(name, np.float32), name
        # The array wraps the Vec Rust rendered into: no numpy-owned copy.
        assert not a.flags.owndata, name
        assert type(a.base).__name__ == "PySliceContainer", (name, type(a.base))
        assert a.flags.c_contiguous and a.flags.writeable, name
    assert out["color"].shape == (24, 32, 3) and out["normal"].shape == (24, 32, 3) and out["uv"].shape == (24, 32, 2)
    assert not np.shares_memory(out["depth"], out["range"])


def rss_bytes():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * 4096


def test_memory_stays_flat_over_1000_renders():
    scene, r = small_scene(), chiaro.Renderer(threads=2)
    for _ in range(100):
        r.render(scene, passes=("color", "depth", "object_id"))
    before = rss_bytes()
    for _ in range(1000):
        out = r.render(scene, passes=("color", "depth", "object_id"))
        del out
    grown = rss_bytes() - before
    assert grown < 8 << 20, f"resident memory grew by {grown / 2**20:.1f} MiB over 1000 renders"


def test_memory_stays_flat_over_repeated_100_view_renders_of_a_gltf_model(tmp_path):
    model = ROOT / "crates/chiaro-io/tests/data/gltf/BoxTextured/BoxTextured.glb"
    (tmp_path / "s.toml").write_text(
        f'[renderer]\nwidth = 32\nheight = 24\n[[objects]]\ngeometry = {{ type = "mesh", path = "{model}" }}\n'
        '[[lights]]\ntype = "ambient"\n'
    )
    scene = chiaro.Scene.load(tmp_path / "s.toml", allow_outside_paths=True)
    angles = np.linspace(0, 2 * np.pi, 100, endpoint=False)
    poses = np.stack([orbit(a) for a in angles])
    cam, r = chiaro.PerspectiveCamera(40), chiaro.Renderer()
    r.render(scene, cam, poses=poses)
    before = rss_bytes()
    for _ in range(10):
        out = r.render(scene, cam, poses=poses, passes=("color", "depth"))
        assert out["color"].shape == (100, 24, 32, 3)
        del out
    grown = rss_bytes() - before
    assert grown < 8 << 20, f"resident memory grew by {grown / 2**20:.1f} MiB"


def orbit(a, radius=3.0):
    """OpenGL camera-to-world pose on a circle, looking at the origin."""
    eye = np.array([np.sin(a) * radius, 1.0, np.cos(a) * radius])
    z = eye / np.linalg.norm(eye)
    x = np.cross([0.0, 1.0, 0.0], z)
    x /= np.linalg.norm(x)
    pose = np.eye(4)
    pose[:3, 0], pose[:3, 1], pose[:3, 2], pose[:3, 3] = x, np.cross(z, x), z, eye
    return pose


def test_four_python_threads_render_what_serial_renders_do():
    scene, r = small_scene(48, 32), chiaro.Renderer(threads=2)
    cam = chiaro.PerspectiveCamera(45)
    poses = [orbit(a) for a in np.linspace(0, 3, 8)]
    serial = [r.render(scene, cam, poses=p[None], passes=("color", "depth")) for p in poses]
    results = [None] * len(poses)
    start = threading.Barrier(4)

    def work(k):
        start.wait()
        for i in range(k, len(poses), 4):
            for _ in range(3):
                results[i] = r.render(scene, cam, poses=poses[i][None], passes=("color", "depth"))

    threads = [threading.Thread(target=work, args=(k,)) for k in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for a, b in zip(serial, results):
        assert np.array_equal(a["color"], b["color"]) and np.array_equal(a["depth"], b["depth"])
