"""A Python render of each example scene equals the CLI's PNG byte for byte."""

import numpy as np
import pytest

import chiaro
from conftest import ROOT

EXAMPLES = sorted((ROOT / "examples").glob("*.toml"))


def test_there_are_examples():
    assert len(EXAMPLES) >= 4


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.stem)
def test_example_equals_cli_png(path, cli_render):
    expected = cli_render(path)
    color = chiaro.Renderer().render(chiaro.Scene.load(path))["color"]
    assert color.dtype == np.uint8
    assert color.shape == expected.shape
    assert np.array_equal(color, expected), f"{path.name}: {np.count_nonzero(color != expected)} bytes differ"


def test_overrides_equal_cli_flags(cli_render):
    path = ROOT / "examples" / "shadows.toml"
    expected = cli_render(path, "--width", "160", "--height", "90", "--samples", "1", "--shadow-type", "pcf-soft")
    r = chiaro.Renderer(width=160, height=90, samples=1)
    r.shadow_map.type = "pcf-soft"
    assert r.shadow_map.type == "pcf-soft"
    color = r.render(chiaro.Scene.load(path))["color"]
    assert np.array_equal(color, expected)


def test_shadows_off_equals_cli_flag(cli_render):
    path = ROOT / "examples" / "shadows.toml"
    expected = cli_render(path, "--width", "160", "--height", "90", "--no-shadows")
    r = chiaro.Renderer(width=160, height=90)
    r.shadow_map.enabled = False
    assert np.array_equal(r.render(chiaro.Scene.load(path))["color"], expected)


MODELS = [
    ROOT / "crates/chiaro-io/tests/data/gltf/BoxTextured/BoxTextured.glb",
    ROOT / "crates/chiaro-io/tests/data/gltf/Cameras/Cameras.gltf",
]


@pytest.mark.parametrize("path", MODELS, ids=lambda p: p.name)
def test_bare_model_equals_cli_png(path, cli_render):
    # Staged as `chiaro render model.glb` stages it (chiaro_io::stage), at a small size.
    expected = cli_render(path, "--width", "160", "--height", "120")
    color = chiaro.Renderer().render(chiaro.Scene.load(path, width=160, height=120))["color"]
    assert np.array_equal(color, expected)


def test_bare_model_with_ground_equals_cli_png(cli_render):
    path = MODELS[0]
    expected = cli_render(path, "--width", "96", "--height", "64", "--ground")
    scene = chiaro.Scene.load(path, width=96, height=64, ground=True)
    assert scene.object_names[-1] == "ground"
    assert np.array_equal(chiaro.Renderer().render(scene)["color"], expected)


def test_transmission_resolution_scale_equals_the_scene_key(tmp_path):
    # glass.toml with the key written into its [renderer] section, rendered
    # small, against the Python setting on the original scene.
    path = ROOT / "examples" / "glass.toml"
    text = path.read_text().replace("[renderer]\n", "[renderer]\ntransmission_resolution_scale = 0.25\n", 1)
    keyed = tmp_path / "glass.toml"
    keyed.write_text(text)
    (tmp_path / "textures").symlink_to(ROOT / "examples" / "textures")
    want = chiaro.Renderer(width=160, height=90).render(chiaro.Scene.load(keyed))["color"]
    r = chiaro.Renderer(width=160, height=90)
    assert r.transmission_resolution_scale is None
    r.transmission_resolution_scale = 0.25
    got = r.render(chiaro.Scene.load(path))["color"]
    assert np.array_equal(got, want)
    # A quarter-size target blurs what the glass shows: the image changes.
    full = chiaro.Renderer(width=160, height=90).render(chiaro.Scene.load(path))["color"]
    assert not np.array_equal(full, got)
