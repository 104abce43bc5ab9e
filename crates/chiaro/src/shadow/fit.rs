//! `shadow.auto_fit`: a directional light's orthographic frustum fitted to what
//! matters, the receivers in the camera's view and every caster in front of them.

use glam::{Mat4, Vec3};

use crate::camera::{Camera, Projection};
use crate::scene::{Object, Scene};

/// World-space bounds of an object's transformed mesh.
fn object_bounds(object: &Object) -> (Vec3, Vec3) {
    let model = object.transform.matrix();
    object.mesh.positions.iter().fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(lo, hi), &p| {
        let w = model.transform_point3(p);
        (lo.min(w), hi.max(w))
    })
}

fn corners((lo, hi): (Vec3, Vec3)) -> [Vec3; 8] {
    std::array::from_fn(|i| {
        Vec3::new(
            if i & 1 == 0 { lo.x } else { hi.x },
            if i & 2 == 0 { lo.y } else { hi.y },
            if i & 4 == 0 { lo.z } else { hi.z },
        )
    })
}

/// The world-space bounds of the camera's view volume.
fn view_bounds(camera: &Camera, width: u32, height: u32) -> (Vec3, Vec3) {
    let aspect = width as f32 / height.max(1) as f32;
    let inverse = camera.view_matrix().inverse();
    let (n, f) = (camera.near, camera.far);
    let points: Vec<Vec3> = match camera.projection {
        Projection::Perspective { fov_y } => {
            let t = (fov_y * 0.5).tan();
            [n, f]
                .iter()
                .flat_map(|&d| corners((Vec3::new(-t * aspect * d, -t * d, -d), Vec3::new(t * aspect * d, t * d, -d))))
                .collect()
        }
        Projection::Orthographic { left, right, top, bottom } => {
            corners((Vec3::new(left, bottom, -f), Vec3::new(right, top, -n))).to_vec()
        }
        Projection::Intrinsics(k) => {
            // The image's outer pixel edges, u in [-0.5, W - 0.5], back-projected
            // to depth d (y flips: K's v runs down).
            let (x0, x1) = ((-0.5 - k.cx) / k.fx, (width as f32 - 0.5 - k.cx) / k.fx);
            let (y0, y1) = (-(height as f32 - 0.5 - k.cy) / k.fy, -(-0.5 - k.cy) / k.fy);
            [n, f]
                .iter()
                .flat_map(|&d| corners((Vec3::new(x0 * d, y0 * d, -d), Vec3::new(x1 * d, y1 * d, -d))))
                .collect()
        }
    };
    points.iter().fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(lo, hi), &p| {
        let w = inverse.transform_point3(p);
        (lo.min(w), hi.max(w))
    })
}

/// [left, right, top, bottom, near, far] for a light view `view` (world -> light
/// view), padded by two texels of a `map_size` map; `None` when nothing casts or receives.
pub fn fit_directional(scene: &Scene, camera: &Camera, view: Mat4, map_size: u32) -> Option<[f32; 6]> {
    let visible = || scene.objects.iter().filter(|o| o.visible && !o.mesh.positions.is_empty());
    let union = |it: &mut dyn Iterator<Item = (Vec3, Vec3)>| {
        it.fold(None, |acc: Option<(Vec3, Vec3)>, (lo, hi)| Some(acc.map_or((lo, hi), |(a, b)| (a.min(lo), b.max(hi)))))
    };
    let receivers = union(&mut visible().filter(|o| o.receive_shadow).map(object_bounds));
    let casters = union(&mut visible().filter(|o| o.cast_shadow).map(object_bounds));
    let (view_lo, view_hi) = view_bounds(camera, scene.renderer.width, scene.renderer.height);
    // What must be covered: receivers in view (else all casters).
    let region = match receivers {
        Some((lo, hi)) => {
            let (a, b) = (lo.max(view_lo), hi.min(view_hi));
            if a.cmple(b).all() { (a, b) } else { (lo, hi) }
        }
        None => casters?,
    };
    let (mut lo, mut hi) = (Vec3::INFINITY, Vec3::NEG_INFINITY);
    for c in corners(region) {
        let v = view.transform_point3(c);
        lo = lo.min(v);
        hi = hi.max(v);
    }
    // Depth: the region and every caster (a caster off to the side is harmless).
    let (mut z_lo, mut z_hi) = (lo.z, hi.z);
    if let Some(c) = casters {
        for p in corners(c) {
            let z = view.transform_point3(p).z;
            z_lo = z_lo.min(z);
            z_hi = z_hi.max(z);
        }
    }
    let pad = 2.0 * (hi.x - lo.x).max(hi.y - lo.y).max(1e-3) / map_size as f32;
    let margin = 0.01 * (z_hi - z_lo) + 0.01;
    // View space looks down -Z: near/far are distances, -z.
    Some([lo.x - pad, hi.x + pad, hi.y + pad, lo.y - pad, -z_hi - margin, -z_lo + margin])
}
