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
