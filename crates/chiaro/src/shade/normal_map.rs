//! Normal maps (three.js `normalmap_pars_fragment`, `normal_fragment_maps`):
//! decode `rgb * 2 - 1`, then carry the map's normal from tangent space (or
//! object space) to world space.
//!
//! Tangent frames: the mesh's interpolated tangent made orthonormal to the
//! shading normal, with B = w · N × T (the same frame `bake-normals` encodes
//! in, so a baked map round-trips), or without tangents the per-pixel
//! derivative ("cotangent") frame of Schüler, from the exact ∂p/∂x, ∂p/∂y,
//! ∂uv/∂x, ∂uv/∂y. Both follow mirrored uvs: the mesh frame through w, the
//! derivative frame through the sign of the uv Jacobian.

use glam::{Mat3, Vec2, Vec3, Vec4};

pub use crate::scene::NormalMapType;

/// The lecture's decode: each 8-bit channel c maps to c / 127.5 - 1, i.e. a
/// filtered texel value in [0, 1] to [-1, 1]. Not normalised: (128, 128, 255)
/// is (1/255, 1/255, 1), three.js's small decode bias.
#[inline]
pub fn decode(rgb: Vec3) -> Vec3 {
    rgb * 2.0 - 1.0
}

/// The inverse of [`decode`] for a unit vector, to 8-bit (what bakers write).
#[inline]
pub fn encode8(n: Vec3) -> [u8; 3] {
    let c = (n * 0.5 + 0.5).clamp(Vec3::ZERO, Vec3::ONE) * 255.0;
    [c.x.round() as u8, c.y.round() as u8, c.z.round() as u8]
}

/// The orthonormal tangent frame (T, B, N) from an interpolated normal and
/// tangent (w = handedness). `None` when the tangent is missing or parallel to N.
#[inline]
pub fn mesh_frame(normal: Vec3, tangent: Vec4) -> Option<Mat3> {
    if tangent.w == 0.0 {
        return None;
    }
    let n = normal.normalize_or_zero();
    let t = tangent.truncate();
    let t = (t - n * n.dot(t)).try_normalize()?;
    let b = n.cross(t) * tangent.w.signum();
    Some(Mat3::from_cols(t, b, n))
}

/// Schüler's cotangent frame ("Normal Mapping Without Precomputed Tangents",
/// three.js `getTangentFrame`) from exact screen derivatives of world position
/// and uv. T and B are scaled together so the larger is unit length, as in
/// three.js; multiplying by the sign of the Jacobian makes the result
/// independent of screen orientation (our pixel y runs down, GL's up).
#[inline]
pub fn derivative_frame(normal: Vec3, dp_dx: Vec3, dp_dy: Vec3, duv_dx: Vec2, duv_dy: Vec2) -> Option<Mat3> {
    let q1perp = dp_dy.cross(normal);
    let q0perp = normal.cross(dp_dx);
    let det = dp_dx.dot(q1perp);
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    let sign = det.signum();
    let t = (q1perp * duv_dx.x + q0perp * duv_dy.x) * sign;
    let b = (q1perp * duv_dx.y + q0perp * duv_dy.y) * sign;
    let m = t.length_squared().max(b.length_squared());
    if m == 0.0 || !m.is_finite() {
        return None;
    }
    let s = m.sqrt().recip();
    Some(Mat3::from_cols(t * s, b * s, normal))
}

/// A tangent-space map normal (already decoded) in world space: renormalised
/// after filtering (mip levels average normals, which shortens them), x and y
/// scaled by `normal_scale`, then through the frame.
#[inline]
pub fn apply_tangent(frame: Mat3, decoded: Vec3, normal_scale: Vec2) -> Vec3 {
    let mut m = decoded.normalize_or(Vec3::Z);
    m.x *= normal_scale.x;
    m.y *= normal_scale.y;
    (frame * m).normalize_or(frame.z_axis)
}

/// An object-space map normal (decoded) in world space; `normal_scale` does
/// not apply (as in three.js).
#[inline]
pub fn apply_object(normal_matrix: Mat3, decoded: Vec3, fallback: Vec3) -> Vec3 {
    (normal_matrix * decoded).normalize_or(fallback)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lecture_decode() {
        // (174, 66, 230) -> (0.36, -0.48, 0.80), the lecture's worked example.
        let n = decode(Vec3::new(174.0, 66.0, 230.0) / 255.0);
        assert!((n - Vec3::new(0.3647, -0.4824, 0.8039)).abs().max_element() < 1e-3, "{n}");
        assert_eq!((n * 100.0).round() / 100.0, Vec3::new(0.36, -0.48, 0.80));
        // (128, 128, 255) points straight out of the surface.
        let flat = decode(Vec3::new(128.0, 128.0, 255.0) / 255.0);
        assert!((flat - Vec3::Z).length() < 0.006, "{flat}");
        assert!(flat.normalize().angle_between(Vec3::Z).to_degrees() < 0.33);
        assert_eq!(encode8(Vec3::Z), [128, 128, 255]);
    }

    #[test]
    fn frames_agree_on_a_plane() {
        // Plane z = 0 facing +z seen with pixel y down: p_x = +x, p_y = -y;
        // u grows with x and v with y.
        let mesh = mesh_frame(Vec3::Z, Vec4::new(1.0, 0.0, 0.0, 1.0)).unwrap();
        let deriv =
            derivative_frame(Vec3::Z, Vec3::X * 0.01, -Vec3::Y * 0.01, Vec2::new(0.004, 0.0), Vec2::new(0.0, -0.004))
                .unwrap();
        assert!((mesh.x_axis - Vec3::X).length() < 1e-6 && (mesh.y_axis - Vec3::Y).length() < 1e-6);
        assert!((deriv.x_axis - Vec3::X).length() < 1e-6 && (deriv.y_axis - Vec3::Y).length() < 1e-6);
        let m = decode(Vec3::new(174.0, 66.0, 230.0) / 255.0);
        let a = apply_tangent(mesh, m, Vec2::ONE);
        let b = apply_tangent(deriv, m, Vec2::ONE);
        assert!((a - m.normalize()).length() < 1e-6 && (a - b).length() < 1e-6);
        // DirectX maps: normal_scale.y = -1 flips green.
        let dx = apply_tangent(mesh, m, Vec2::new(1.0, -1.0));
        assert!((dx - Vec3::new(m.x, -m.y, m.z).normalize()).length() < 1e-6);
    }

    #[test]
    fn mirrored_uvs_mirror_the_frame() {
        // u grows towards -x (mirrored): the tangent is -x with w = -1, B stays +y.
        let mesh = mesh_frame(Vec3::Z, Vec4::new(-1.0, 0.0, 0.0, -1.0)).unwrap();
        assert!((mesh.y_axis - Vec3::Y).length() < 1e-6);
        let deriv = derivative_frame(Vec3::Z, Vec3::X, -Vec3::Y, Vec2::new(-0.5, 0.0), Vec2::new(0.0, -0.5)).unwrap();
        assert!((deriv.x_axis + Vec3::X).length() < 1e-6 && (deriv.y_axis - Vec3::Y).length() < 1e-6);
    }
}
