"""Building scenes in code with three.js's names, from numpy arrays and trimesh-like objects."""

import types

import numpy as np
import pytest

import chiaro
from conftest import ROOT

TEX = ROOT / "examples" / "textures"


def lit_scene():
    scene = chiaro.Scene()
    scene.width, scene.height = 64, 48
    scene.background = "#202428"
    cam = chiaro.PerspectiveCamera(45, 64 / 48, 0.1, 100)
    cam.position = (2, 2, 4)
    cam.look_at((0, 0, 0))
    scene.camera = cam
    return scene


def test_three_js_names_build_a_renderable_scene():
    scene = lit_scene()
    tex = sorted(TEX.glob("*.png"))
    assert tex, "examples/textures has PNGs"
    material = chiaro.MeshPhongMaterial(
        color=0xFFFFFF,
        map=chiaro.Texture.load(tex[0]),
        normal_map=chiaro.Texture.load(tex[0]),
        bump_map=chiaro.Texture.load(tex[0]),
        bump_scale=0.5,
        shininess=60,
    )
    scene.add(chiaro.Mesh(chiaro.BoxGeometry(1, 1, 1), material, name="box", cast_shadow=True))
    scene.add(chiaro.Mesh(chiaro.SphereGeometry(0.5), chiaro.MeshStandardMaterial(roughness=0.4, metalness=0.1), name="ball", position=(1.2, 0, 0)))
    floor = chiaro.Mesh(chiaro.PlaneGeometry(10, 10), chiaro.MeshLambertMaterial(color="#808080"), name="floor", rotation=(-np.pi / 2, 0, 0), position=(0, -0.5, 0), receive_shadow=True)
    scene.add(floor)
    scene.add(chiaro.Mesh(chiaro.TorusGeometry(0.3, 0.1), chiaro.MeshBasicMaterial(color=(1.0, 0.0, 0.0)), position=(-1.2, 0, 0)))
    for light in (
        chiaro.AmbientLight(0x404040),
        chiaro.HemisphereLight(0x8080FF, 0x404020, 0.5),
        chiaro.DirectionalLight(0xFFFFFF, 2, position=(3, 5, 2), cast_shadow=True),
        chiaro.PointLight(0xFFCC88, 5, position=(-2, 2, 2)),
        chiaro.SpotLight(0xFFFFFF, 10, angle=0.5, penumbra=0.2, position=(0, 4, 0), cast_shadow=True),
    ):
        scene.add(light)
    assert scene.object_names == ["box", "ball", "floor", "mesh3"]
    r = chiaro.Renderer()
    r.shadow_map.enabled = True
    out = r.render(scene, passes=("color", "object_id", "shadow", "light_depth", "albedo"))
    ids = set(np.unique(out["object_id"]).tolist())
    assert {0, 1, 2, 3} <= ids
    assert out["shadow"].shape == (48, 64, 2)  # the directional and the spot light
    assert (out["shadow"] < 0.5).any(), "something is in shadow"
    assert len(out["light_depth"]) == 2 and out["light_depth"][0].ndim == 2
    assert out["metadata"]["object_names"] == scene.object_names
    r.shadow_map.enabled = False
    unshadowed = r.render(scene)["color"]
    assert not np.array_equal(unshadowed, out["color"])


def test_add_mesh_from_arrays_matches_the_primitive():
    # A quad as arrays renders as PlaneGeometry does.
    v = np.array([[-0.5, -0.5, 0], [0.5, -0.5, 0], [0.5, 0.5, 0], [-0.5, 0.5, 0]], dtype=np.float64)
    f = np.array([[0, 1, 2], [0, 2, 3]], dtype=np.int64)
    a, b = lit_scene(), lit_scene()
    assert a.add_mesh(v, f, uvs=v[:, :2] + 0.5, material=chiaro.MeshBasicMaterial(color=0x00FF00), name="quad") == 0
    b.add(chiaro.Mesh(chiaro.PlaneGeometry(1, 1), chiaro.MeshBasicMaterial(color=0x00FF00), name="quad"))
    ra, rb = chiaro.Renderer().render(a, passes=("object_id",)), chiaro.Renderer().render(b, passes=("object_id",))
    assert (ra["object_id"] == 0).sum() > 50
    assert np.array_equal(ra["object_id"], rb["object_id"])
    assert a.object_names == ["quad"]


def test_from_trimesh_is_duck_typed():
    mesh = types.SimpleNamespace(
        vertices=np.array([[-1, -1, 0], [1, -1, 0], [0, 1, 0]], dtype=np.float64),
        faces=np.array([[0, 1, 2]]),
        vertex_normals=np.array([[0, 0, 1]] * 3, dtype=np.float64),
        visual=types.SimpleNamespace(uv=np.array([[0, 0], [1, 0], [0.5, 1]])),
        metadata={"name": "tri"},
    )
    scene = chiaro.Scene.from_trimesh(mesh)
    assert scene.object_names == ["tri"]
    two = chiaro.Scene.from_trimesh(types.SimpleNamespace(dump=lambda: [mesh, mesh]))
    assert len(two) == 2
    with pytest.raises(TypeError, match="from_trimesh: expected a trimesh"):
        chiaro.Scene.from_trimesh(3)


def test_texture_from_array_and_settings():
    pixels = np.zeros((4, 8, 3), dtype=np.uint8)
    pixels[:, :4] = 255
    t = chiaro.Texture.from_array(pixels)
    assert (t.width, t.height) == (8, 4)
    t.wrap_s = t.wrap_t = "repeat"
    t.repeat = (4, 4)
    scene = lit_scene()
    scene.add(chiaro.Mesh(chiaro.PlaneGeometry(3, 3), chiaro.MeshBasicMaterial(map=t)))
    color = chiaro.Renderer().render(scene)["color"]
    assert color.max() == 255 and color.min() <= 0x28


def test_camera_pose_round_trip():
    cam = chiaro.PerspectiveCamera(50)
    cam.position = (1, 2, 3)
    cam.look_at((0, 0, 0))
    pose = cam.pose("opengl")
    np.testing.assert_allclose(pose[:3, 3], [1, 2, 3], atol=1e-6)
    np.testing.assert_allclose(pose[:3, 2], np.array([1, 2, 3]) / np.sqrt(14), atol=1e-6)
    cam.set_pose(pose, "opengl")
    np.testing.assert_allclose(cam.pose("opengl"), pose, atol=1e-6)
    assert abs(cam.fov - 50) < 1e-4
