"""Cameras from OpenCV intrinsics: projection of known points, analytic depth,
OpenCV vs OpenGL poses, the principal point."""

import numpy as np
import pytest

import chiaro

W, H = 64, 48
K = np.array([[70.0, 0.0, 30.0], [0.0, 66.0, 25.0], [0.0, 0.0, 1.0]])
FLIP = np.diag([1.0, -1.0, -1.0, 1.0])


def look_at_cv(eye, target, up=(0.0, 1.0, 0.0)):
    """OpenCV camera-to-world pose (x right, y down, z forward) at `eye` looking at `target`."""
    eye, target, up = (np.asarray(v, float) for v in (eye, target, up))
    z = target - eye
    z /= np.linalg.norm(z)
    x = np.cross(z, -up)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    pose = np.eye(4)
    pose[:3, 0], pose[:3, 1], pose[:3, 2], pose[:3, 3] = x, y, z, eye
    return pose


def project(points, k, pose_cv):
    """cv2.projectPoints without distortion: pixel (0, 0) centred on u = v = 0."""
    cam = np.linalg.inv(pose_cv) @ np.c_[points, np.ones(len(points))].T
    uv = k @ cam[:3]
    return (uv[:2] / uv[2]).T


def marker_scene(points, pose_cv, size=0.2):
    """Small white squares facing the camera, on black."""
    scene = chiaro.Scene()
    white = chiaro.MeshBasicMaterial(color=0xFFFFFF)
    # Planes face +z; turn them to face the camera (its -z_cv axis) with the pose's rotation.
    r = pose_cv[:3, :3] @ np.diag([1.0, -1.0, -1.0])
    ex = euler_xyz(r)
    for i, p in enumerate(points):
        scene.add(chiaro.Mesh(chiaro.PlaneGeometry(size, size), white, name=f"m{i}", position=tuple(p), rotation=ex))
    return scene


def euler_xyz(r):
    """three.js Euler 'XYZ' angles of a rotation matrix (R = Rx Ry Rz)."""
    y = np.arcsin(np.clip(r[0, 2], -1, 1))
    x = np.arctan2(-r[1, 2], r[2, 2])
    z = np.arctan2(-r[0, 1], r[0, 0])
    return (float(x), float(y), float(z))


POINTS = np.array([[0.0, 0.0, 0.0], [0.4, 0.3, -0.2], [-0.5, 0.2, 0.3], [0.3, -0.4, 0.1], [-0.35, -0.3, -0.4]])


@pytest.mark.parametrize("convention", ["opencv", "opengl"])
def test_projected_points_hit_marker_pixels(convention):
    pose_cv = look_at_cv((0.6, 0.5, 3.0), (0.0, 0.0, 0.0))
    pose = pose_cv if convention == "opencv" else pose_cv @ FLIP
    cam = chiaro.Camera.from_intrinsics(K, W, H, pose=pose, convention=convention, near=0.1, far=20)
    out = chiaro.Renderer().render(marker_scene(POINTS, pose_cv), cam, passes=("object_id",))
    ids = out["object_id"]
    expected = project(POINTS, K, pose_cv)
    for i, (u, v) in enumerate(expected):
        ys, xs = np.nonzero(ids == i)
        assert len(xs) >= 4, f"marker {i} not drawn"
        # Pixel (x, y) is centred on u = x, v = y: no half-pixel shift.
        assert abs(xs.mean() - u) < 0.5 and abs(ys.mean() - v) < 0.5, (i, xs.mean(), ys.mean(), u, v)
    np.testing.assert_allclose(out["metadata"]["K"], K)
    np.testing.assert_allclose(out["metadata"]["world_from_camera_opencv"], pose_cv, atol=1e-5)
    np.testing.assert_allclose(out["metadata"]["world_from_camera_opengl"], pose_cv @ FLIP, atol=1e-5)


def test_opencv_and_opengl_poses_give_the_same_image():
    pose_cv = look_at_cv((1.0, 0.8, 2.5), (0.0, 0.1, 0.0))
    scene = chiaro.Scene()
    scene.add(chiaro.Mesh(chiaro.BoxGeometry(1, 1, 1), chiaro.MeshLambertMaterial(color=0xC08040)))
    scene.add(chiaro.DirectionalLight(intensity=2, position=(1, 2, 3)))
    scene.add(chiaro.AmbientLight(intensity=0.3))
    r = chiaro.Renderer()
    passes = ("color", "depth", "normal")
    a = r.render(scene, chiaro.Camera.from_intrinsics(K, W, H, pose=pose_cv, convention="opencv"), passes=passes)
    b = r.render(scene, chiaro.Camera.from_intrinsics(K, W, H, pose=pose_cv @ FLIP, convention="opengl"), passes=passes)
    for p in passes:
        assert np.array_equal(a[p], b[p], equal_nan=True), p
    assert (a["color"] > 0).any()


def test_depth_is_the_analytic_z_of_a_plane():
    # A tilted plane through (0, 0, 0) with normal n, seen from an OpenCV camera.
    pose_cv = look_at_cv((0.3, 0.4, 2.0), (0.0, 0.0, 0.0))
    scene = chiaro.Scene()
    tilt = (-0.4, 0.3, 0.0)
    scene.add(chiaro.Mesh(chiaro.PlaneGeometry(8, 8), chiaro.MeshBasicMaterial(side="double"), rotation=tilt))
    cam = chiaro.Camera.from_intrinsics(K, W, H, pose=pose_cv, near=0.05, far=50)
    out = chiaro.Renderer().render(scene, cam, passes=("depth", "range"))
    depth, rng = out["depth"], out["range"]
    assert depth.dtype == np.float32 and depth.shape == (H, W)
    # The plane's normal (three.js Euler XYZ of +z) and the camera-space plane n.X = d.
    rx, ry = tilt[0], tilt[1]
    rot_x = np.array([[1, 0, 0], [0, np.cos(rx), -np.sin(rx)], [0, np.sin(rx), np.cos(rx)]])
    rot_y = np.array([[np.cos(ry), 0, np.sin(ry)], [0, 1, 0], [-np.sin(ry), 0, np.cos(ry)]])
    n_world = rot_x @ rot_y @ np.array([0.0, 0.0, 1.0])
    r, t = pose_cv[:3, :3], pose_cv[:3, 3]
    n_cam = r.T @ n_world
    d = -n_world @ t  # n.(R X + t) = 0 -> (R^T n).X = -n.t
    v, u = np.mgrid[0:H, 0:W].astype(float)
    ray = np.stack([(u - K[0, 2]) / K[0, 0], (v - K[1, 2]) / K[1, 1], np.ones_like(u)], axis=-1)
    z = d / (ray @ n_cam)
    assert np.isfinite(depth).all()
    np.testing.assert_allclose(depth, z, rtol=2e-4)
    np.testing.assert_allclose(rng, z * np.linalg.norm(ray, axis=-1), rtol=2e-4)


def test_depth_is_inf_where_nothing_was_drawn():
    scene = chiaro.Scene()
    scene.add(chiaro.Mesh(chiaro.PlaneGeometry(0.5, 0.5)))
    cam = chiaro.Camera.from_intrinsics(K, W, H, pose=look_at_cv((0, 0, 3), (0, 0, 0)))
    out = chiaro.Renderer().render(scene, cam, passes=("depth", "object_id", "normal", "uv"))
    empty = out["object_id"] == np.iinfo(np.uint32).max
    assert empty.any() and (~empty).any()
    assert np.isinf(out["depth"][empty]).all() and np.isfinite(out["depth"][~empty]).all()
    assert np.isnan(out["normal"][empty]).all() and np.isnan(out["uv"][empty]).all()
    np.testing.assert_allclose(out["depth"][~empty], 3.0, rtol=1e-5)
    np.testing.assert_allclose(out["normal"][~empty], [[0, 0, 1]] * int((~empty).sum()), atol=1e-5)


def test_principal_point_off_centre_shifts_the_image():
    pose_cv = look_at_cv((0.0, 0.0, 3.0), (0.0, 0.0, 0.0))
    scene = marker_scene(POINTS, pose_cv, size=0.2)
    r = chiaro.Renderer()
    k2 = K.copy()
    k2[0, 2] += 7
    k2[1, 2] -= 4
    a = r.render(scene, chiaro.Camera.from_intrinsics(K, W, H, pose=pose_cv), passes=("object_id",))["object_id"]
    b = r.render(scene, chiaro.Camera.from_intrinsics(k2, W, H, pose=pose_cv), passes=("object_id",))["object_id"]
    for i in range(len(POINTS)):
        ya, xa = np.nonzero(a == i)
        yb, xb = np.nonzero(b == i)
        assert abs(xb.mean() - xa.mean() - 7) < 0.05 and abs(yb.mean() - ya.mean() + 4) < 0.05


def test_perspective_camera_metadata_k_projects_like_the_render():
    scene = chiaro.Scene()
    scene.width, scene.height = W, H
    cam = chiaro.PerspectiveCamera(40, W / H, 0.1, 100)
    cam.position = (0.5, 0.4, 3.0)
    cam.look_at((0, 0, 0))
    pose_gl = cam.pose()
    pose_cv = pose_gl @ FLIP
    np.testing.assert_allclose(cam.pose("opencv"), pose_cv)
    scene = marker_scene(POINTS, pose_cv)
    scene.width, scene.height = W, H
    out = chiaro.Renderer().render(scene, cam, passes=("object_id",))
    k = out["metadata"]["K"]
    assert abs(k[0, 2] - (W / 2 - 0.5)) < 1e-9 and abs(k[1, 2] - (H / 2 - 0.5)) < 1e-9
    for i, (u, v) in enumerate(project(POINTS, k, pose_cv)):
        ys, xs = np.nonzero(out["object_id"] == i)
        assert abs(xs.mean() - u) < 0.5 and abs(ys.mean() - v) < 0.5


def test_poses_render_views_with_a_leading_axis():
    pose_cv = [look_at_cv((np.sin(a) * 3, 0.5, np.cos(a) * 3), (0, 0, 0)) for a in np.linspace(0, 1, 3)]
    scene = chiaro.Scene()
    scene.add(chiaro.Mesh(chiaro.BoxGeometry(1, 1, 1), chiaro.MeshLambertMaterial()))
    scene.add(chiaro.AmbientLight())
    cam = chiaro.Camera.from_intrinsics(K, W, H)
    r = chiaro.Renderer()
    out = r.render(scene, cam, poses=np.stack(pose_cv), passes=("color", "depth", "object_id"))
    assert out["color"].shape == (3, H, W, 3) and out["depth"].shape == (3, H, W)
    assert out["metadata"]["world_from_camera_opencv"].shape == (3, 4, 4)
    for i, p in enumerate(pose_cv):
        one = r.render(scene, chiaro.Camera.from_intrinsics(K, W, H, pose=p), passes=("color", "depth"))
        assert np.array_equal(out["color"][i], one["color"])
        assert np.array_equal(out["depth"][i], one["depth"])
