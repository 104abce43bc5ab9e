//! Vision-style cameras: points land on the pixels K and the pose predict
//! (pixel centres at integer coordinates, as `cv2.projectPoints` has them),
//! in both pose conventions, and the depth pass is the camera's z.

mod common;

use chiaro::{Camera, Frame, Intrinsics, MaterialKind, PassSet, PoseConvention, Scene, Side, Transform};
use common::*;
use glam::{DMat3, DVec3, Mat4, Vec3};

const W: u32 = 160;
const H: u32 = 120;

/// World points of the markers: spread over the view, at several depths.
const MARKERS: [[f32; 3]; 5] =
    [[0.0, 0.0, 0.0], [1.1, 0.6, -0.5], [-1.2, -0.5, 0.4], [0.9, -0.7, 0.8], [-0.8, 0.8, -1.0]];

/// A camera-to-world pose in the OpenCV convention, looking at the origin
/// from (1.5, 1.2, 5) with a slight roll.
fn opencv_pose() -> Mat4 {
    let eye = DVec3::new(1.5, 1.2, 5.0);
    let z = (-eye).normalize();
    let roll = 0.2f64;
    let up_hint = DVec3::new(roll.sin(), -roll.cos(), 0.0);
    let x = up_hint.cross(z).normalize();
    let y = z.cross(x);
    let r = DMat3::from_cols(x, y, z).as_mat3();
    Mat4::from_cols(r.x_axis.extend(0.0), r.y_axis.extend(0.0), r.z_axis.extend(0.0), eye.as_vec3().extend(1.0))
}

/// OpenCV's projection, written out in f64: X_c = Rᵀ (X - t), (u, v) = K X_c / z.
fn project(k: Intrinsics, pose: Mat4, p: Vec3) -> (f64, f64, f64) {
    let pose = pose.as_dmat4();
    let r = DMat3::from_mat4(pose);
    let c = r.transpose() * (p.as_dvec3() - pose.w_axis.truncate());
    (k.fx as f64 * c.x / c.z + k.cx as f64, k.fy as f64 * c.y / c.z + k.cy as f64, c.z)
}

fn marker_scene(camera: Camera) -> Scene {
    let mut scene = empty_scene(W, H, camera);
    scene.renderer.samples = 16;
    let white = add_material(&mut scene, material(MaterialKind::Basic, Vec3::ONE, Side::Front));
    for m in MARKERS {
        let sphere = chiaro::primitives::SphereGeometry {
            radius: 0.07,
            width_segments: 24,
            height_segments: 16,
            ..Default::default()
        };
        add_object(&mut scene, sphere.mesh(), white, at(Vec3::from(m)));
    }
    scene
}

fn render(scene: &Scene, camera: &Camera, passes: PassSet) -> Frame {
    chiaro::Renderer::builder().threads(2).build().unwrap().render(scene, camera, passes).unwrap()
}

/// Coverage-weighted centroids of each marker (object id picks the marker;
/// the MSAA colour gives the coverage), in pixel coordinates whose pixel
/// centres are integers.
fn centroids(frame: &Frame) -> Vec<Option<(f64, f64)>> {
    let ids = frame.object_id.as_ref().unwrap();
    let mut sums = vec![(0.0f64, 0.0f64, 0.0f64); MARKERS.len()];
    // A pixel's id is one of its samples' objects; pixels around a marker
    // with partial coverage but the background's id still carry its weight,
    // so gather weight by the nearest marker id in a 5x5 window.
    for y in 0..H as i64 {
        for x in 0..W as i64 {
            let w = frame.color[(y * W as i64 + x) as usize].x as f64;
            if w <= 0.0 {
                continue;
            }
            let mut id = None;
            'find: for r in 0..3i64 {
                for dy in -r..=r {
                    for dx in -r..=r {
                        let (xx, yy) = (x + dx, y + dy);
                        if xx >= 0 && yy >= 0 && xx < W as i64 && yy < H as i64 {
                            let v = ids[(yy * W as i64 + xx) as usize];
                            if (v as usize) < MARKERS.len() {
                                id = Some(v as usize);
                                break 'find;
                            }
                        }
                    }
                }
            }
            if let Some(i) = id {
                sums[i].0 += w * x as f64;
                sums[i].1 += w * y as f64;
                sums[i].2 += w;
            }
        }
    }
    sums.iter().map(|&(sx, sy, s)| (s > 0.0).then(|| (sx / s, sy / s))).collect()
}

fn k() -> Intrinsics {
    Intrinsics { fx: 150.0, fy: 145.0, cx: 83.0, cy: 57.5 }
}

#[test]
fn markers_land_where_k_and_the_pose_project_them_in_both_conventions() {
    let pose_cv = opencv_pose();
    // The same camera written in OpenGL axes: y and z negated.
    let pose_gl = pose_cv * Mat4::from_scale(Vec3::new(1.0, -1.0, -1.0));
    let passes = PassSet { object_id: true, ..PassSet::default() };
    let cv = Camera::from_intrinsics(k(), pose_cv, PoseConvention::OpenCv, 0.1, 50.0);
    let gl = Camera::from_intrinsics(k(), pose_gl, PoseConvention::OpenGl, 0.1, 50.0);
    let scene = marker_scene(cv);
    let (a, b) = (render(&scene, &cv, passes), render(&scene, &gl, passes));
    assert_eq!(a.srgb8(), b.srgb8(), "the two conventions of one pose give one image");
    for (i, c) in centroids(&a).into_iter().enumerate() {
        let (u, v, _) = project(k(), pose_cv, Vec3::from(MARKERS[i]));
        let (x, y) = c.unwrap_or_else(|| panic!("marker {i} not drawn (expected at {u:.2}, {v:.2})"));
        let err = ((x - u).powi(2) + (y - v).powi(2)).sqrt();
        // The issue asks for 0.5 px; the coverage-weighted centroid measures
        // to about 0.06 px, tight enough to catch a half-pixel convention slip.
        assert!(err < 0.15, "marker {i}: drawn at ({x:.3}, {y:.3}), K predicts ({u:.3}, {v:.3}): {err:.3} px");
    }
    // The camera reports back the pose it was given.
    let back = cv.world_from_camera(PoseConvention::OpenCv);
    assert!(back.abs_diff_eq(pose_cv, 1e-5), "{back} vs {pose_cv}");
}

#[test]
fn moving_the_principal_point_shifts_the_image() {
    let pose = opencv_pose();
    let passes = PassSet { object_id: true, ..PassSet::default() };
    let base = Camera::from_intrinsics(k(), pose, PoseConvention::OpenCv, 0.1, 50.0);
    let shifted_k = Intrinsics { cx: k().cx + 7.0, cy: k().cy - 4.0, ..k() };
    let shifted = Camera::from_intrinsics(shifted_k, pose, PoseConvention::OpenCv, 0.1, 50.0);
    let scene = marker_scene(base);
    let (a, b) = (centroids(&render(&scene, &base, passes)), centroids(&render(&scene, &shifted, passes)));
    for (i, (p, q)) in a.iter().zip(&b).enumerate() {
        let ((x0, y0), (x1, y1)) = (p.unwrap(), q.unwrap());
        assert!(
            (x1 - x0 - 7.0).abs() < 0.05 && (y1 - y0 + 4.0).abs() < 0.05,
            "marker {i}: moved by ({}, {})",
            x1 - x0,
            y1 - y0
        );
    }
}

#[test]
fn a_perspective_cameras_intrinsics_predict_its_pixels() {
    let camera = perspective_camera(40.0, Vec3::new(1.5, 1.2, 5.0), Vec3::ZERO);
    let scene = marker_scene(camera);
    let frame = render(&scene, &camera, PassSet { object_id: true, ..PassSet::default() });
    let k = camera.intrinsics(W, H).unwrap();
    let pose = camera.world_from_camera(PoseConvention::OpenCv);
    for (i, c) in centroids(&frame).into_iter().enumerate() {
        let (u, v, _) = project(k, pose, Vec3::from(MARKERS[i]));
        let (x, y) = c.unwrap();
        assert!((x - u).abs() < 0.15 && (y - v).abs() < 0.15, "marker {i}: ({x:.3}, {y:.3}) vs ({u:.3}, {v:.3})");
    }
}

#[test]
fn depth_is_the_cameras_z_on_a_tilted_plane() {
    // A plane through (0, 0, 0) with normal n, seen by an intrinsics camera:
    // along the pixel ray r = ((u - cx)/fx, (v - cy)/fy, 1) in camera axes, the
    // plane is met at z = n_c·(p0_c) / n_c·r.
    let pose = opencv_pose();
    let camera = Camera::from_intrinsics(k(), pose, PoseConvention::OpenCv, 0.1, 50.0);
    let mut scene = empty_scene(W, H, camera);
    let m = add_material(&mut scene, material(MaterialKind::Basic, Vec3::ONE, Side::Double));
    let tilt = Transform { rotation: Vec3::new(-1.1, 0.3, 0.0), ..Transform::default() };
    add_object(&mut scene, plane_mesh(20.0, 20.0), m, tilt);
    let frame = render(&scene, &camera, PassSet { depth: true, ..PassSet::default() });
    let depth = frame.depth.unwrap();
    let world = tilt.matrix().as_dmat4();
    let n_world = world.transform_vector3(DVec3::Z).normalize();
    let pose = pose.as_dmat4();
    let r = DMat3::from_cols(pose.x_axis.truncate(), pose.y_axis.truncate(), pose.z_axis.truncate());
    let n_c = r.transpose() * n_world;
    let p0_c = r.transpose() * (DVec3::ZERO - pose.w_axis.truncate());
    let k = k();
    let mut checked = 0;
    for y in (0..H).step_by(7) {
        for x in (0..W).step_by(7) {
            let ray = DVec3::new((x as f64 - k.cx as f64) / k.fx as f64, (y as f64 - k.cy as f64) / k.fy as f64, 1.0);
            let z = n_c.dot(p0_c) / n_c.dot(ray);
            let got = depth[(y * W + x) as usize] as f64;
            // Only where the ray meets the 20 x 20 plane (its local x, y).
            let local = world.inverse().transform_point3(pose.transform_point3(ray * z));
            if z > 0.1 && z < 50.0 && local.x.abs() < 9.5 && local.y.abs() < 9.5 {
                assert!((got - z).abs() < 1e-3 * z, "pixel ({x}, {y}): depth {got}, plane z {z}");
                checked += 1;
            }
        }
    }
    assert!(checked > 200, "only {checked} pixels on the plane");
}
