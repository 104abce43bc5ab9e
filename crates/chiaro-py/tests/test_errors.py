"""Bad inputs raise exceptions whose messages name the cause."""

import numpy as np
import pytest

import chiaro
from conftest import ROOT

V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], dtype=np.float32)
F = np.array([[0, 1, 2]], dtype=np.int32)
K = np.array([[50.0, 0, 16], [0, 50, 12], [0, 0, 1]])


def test_chiaro_error_is_an_exception():
    assert issubclass(chiaro.ChiaroError, Exception)


def test_wrong_dtypes():
    with pytest.raises(TypeError, match="vertices: dtype <U1 is not a number type"):
        chiaro.Scene().add_mesh(np.array([["a", "b", "c"]]), F)
    with pytest.raises(TypeError, match="faces: dtype float32 is not an integer type"):
        chiaro.Scene().add_mesh(V, F.astype(np.float32))


def test_wrong_shapes():
    with pytest.raises(ValueError, match=r"vertices: shape \[3, 2\] is not \(N, 3\)"):
        chiaro.Scene().add_mesh(V[:, :2], F)
    with pytest.raises(ValueError, match=r"uvs: shape \[2, 2\] is not \(3, 2\), one per vertex"):
        chiaro.Scene().add_mesh(V, F, uvs=np.zeros((2, 2)))


def test_nan_vertices():
    v = V.copy()
    v[1, 2] = np.nan
    with pytest.raises(ValueError, match=r"vertices\[1\] is not finite \(NaN\)"):
        chiaro.Scene().add_mesh(v, F)


def test_out_of_range_indices():
    with pytest.raises(ValueError, match=r"faces\[0\] has index 3, out of range: there are 3 vertices"):
        chiaro.Scene().add_mesh(V, np.array([[0, 1, 3]]))
    with pytest.raises(ValueError, match=r"faces\[1\] has index -1, out of range"):
        chiaro.Scene().add_mesh(V, np.array([[0, 1, 2], [0, -1, 2]]))


def test_bad_k():
    with pytest.raises(ValueError, match=r"K: shape \[2, 2\] is not \(3, 3\)"):
        chiaro.Camera.from_intrinsics(np.eye(2), 32, 24)
    with pytest.raises(ValueError, match="focal lengths fx = -50, fy = 50 must be positive"):
        chiaro.Camera.from_intrinsics(K * [[-1, 1, 1], [1, 1, 1], [1, 1, 1]], 32, 24)
    with pytest.raises(ValueError, match=r"skew K\[0, 1\] = 2 is not supported"):
        chiaro.Camera.from_intrinsics(K + [[0, 2, 0], [0, 0, 0], [0, 0, 0]], 32, 24)
    with pytest.raises(ValueError, match=r"last row must be \[0, 0, 1\]"):
        chiaro.Camera.from_intrinsics(K + [[0, 0, 0], [0, 0, 0], [0, 0, 1]], 32, 24)
    with pytest.raises(ValueError, match="not finite"):
        chiaro.Camera.from_intrinsics(K + [[np.inf, 0, 0], [0, 0, 0], [0, 0, 0]], 32, 24)
    with pytest.raises(ValueError, match="convention 'colmap': use 'opencv' or 'opengl'"):
        chiaro.Camera.from_intrinsics(K, 32, 24, convention="colmap")


def test_bad_poses():
    with pytest.raises(ValueError, match="rotation part is not a rotation"):
        chiaro.Camera.from_intrinsics(K, 32, 24, pose=np.diag([2.0, 1, 1, 1]))
    with pytest.raises(ValueError, match=r"last row is \[1.0, 0.0, 0.0, 1.0\]"):
        chiaro.Camera.from_intrinsics(K, 32, 24, pose=np.eye(4) + np.eye(4, k=-3))
    with pytest.raises(ValueError, match=r"poses: shape \[4, 4\] is not \(N, 4, 4\)"):
        chiaro.Renderer().render(chiaro.Scene(), poses=np.eye(4))


def test_unknown_pass():
    with pytest.raises(ValueError, match="unknown pass 'colour'; known passes: color, "):
        chiaro.Renderer().render(chiaro.Scene(), passes=("colour",))
    with pytest.raises(TypeError, match="passes: expected a sequence of pass names"):
        chiaro.Renderer().render(chiaro.Scene(), passes=3)


def test_bad_settings_and_files():
    with pytest.raises(ValueError, match="samples = 3: must be 1, 4, 8 or 16"):
        chiaro.Renderer(samples=3)
    with pytest.raises(ValueError, match="shadow_map.type 'soft'"):
        chiaro.Renderer().shadow_map.type = "soft"
    with pytest.raises(chiaro.ChiaroError, match="image size 0x24"):
        chiaro.Renderer(width=0, height=24).render(chiaro.Scene())
    with pytest.raises(chiaro.ChiaroError, match="cannot read scene file"):
        chiaro.Scene.load(ROOT / "examples" / "missing.toml")
    with pytest.raises(chiaro.ChiaroError, match="unsupported scene extension '.txt'"):
        chiaro.Scene.load(ROOT / "README.txt")
    with pytest.raises(ValueError, match="Renderer.width = 64 but the intrinsics camera's image is 32"):
        chiaro.Renderer(width=64).render(chiaro.Scene(), chiaro.Camera.from_intrinsics(K, 32, 24))


def test_scene_file_errors_name_file_line_and_key(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text("[renderer]\nwidth = -3\n")
    with pytest.raises(chiaro.ChiaroError, match=r"bad.toml:2: .*width"):
        chiaro.Scene.load(path)


def test_wrong_object_types():
    with pytest.raises(TypeError, match="Scene.add: expected a chiaro.Mesh or a light, got int"):
        chiaro.Scene().add(3)
    with pytest.raises(TypeError, match="map: expected a chiaro.Texture"):
        chiaro.MeshPhongMaterial(map="a.png")
    with pytest.raises(TypeError, match="MeshBasicMaterial: unknown or unsupported argument 'shininess'"):
        chiaro.MeshBasicMaterial(shininess=3)
    with pytest.raises(ValueError, match="'#12' is not a colour"):
        chiaro.MeshBasicMaterial(color="#12")
