//! Bump maps: Mikkelsen's surface-gradient perturbation ("Bump Mapping
//! Unparametrized Surfaces on the GPU", 2010; three.js `perturbNormalArb`),
//! with the height's screen derivatives taken exactly from the filtered
//! height field's analytic gradient (`texture::gradient`), not from
//! forward differences, so magnified bumps are smooth, not 2x2 blocky.
//!
//! With σx = ∂p/∂x, σy = ∂p/∂y, R1 = σy × N, R2 = N × σx, det = σx · R1,
//! the surface gradient of the height h is (h_x R1 + h_y R2) / det and the
//! bumped normal is normalize(N - ∇h). Unlike three.js, σ is not normalised:
//! `bump_scale` is then a height in world units per unit of map value, and the
//! result does not change with image resolution or distance (three.js's
//! depends on the pixel footprint; see its PR #26899 and issue #7386).

use glam::Vec3;

/// The normal `n` bumped by a height field with screen derivatives `dh_dx`,
/// `dh_dy` (world units per pixel) on a surface with `dp_dx`, `dp_dy`.
#[inline]
pub fn perturb(n: Vec3, dp_dx: Vec3, dp_dy: Vec3, dh_dx: f32, dh_dy: f32) -> Vec3 {
    let r1 = dp_dy.cross(n);
    let r2 = n.cross(dp_dx);
    let det = dp_dx.dot(r1);
    if det.abs() < 1e-30 || !det.is_finite() {
        return n;
    }
    let surface_gradient = (r1 * dh_dx + r2 * dh_dy) / det;
    (n - surface_gradient).normalize_or(n)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ramp_tilts_by_its_slope() {
        // Height rising 0.5 per world unit along +x on the plane z = 0 (pixel
        // y down, 0.01 world units per pixel): the normal leans towards -x by atan(0.5).
        let (dx, dy) = (Vec3::X * 0.01, -Vec3::Y * 0.01);
        let n = perturb(Vec3::Z, dx, dy, 0.5 * 0.01, 0.0);
        let expect = Vec3::new(-0.5, 0.0, 1.0).normalize();
        assert!((n - expect).length() < 1e-5, "{n}");
        // The same surface seen with the screen axes flipped gives the same normal.
        let n2 = perturb(Vec3::Z, -dx, dy, -0.5 * 0.01, 0.0);
        assert!((n2 - expect).length() < 1e-5, "{n2}");
    }
}
