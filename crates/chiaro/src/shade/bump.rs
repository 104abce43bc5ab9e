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

use crate::simd::vector::{F, V3};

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

/// [`perturb`] for N lanes (the packet kernel's bump maps): the same
/// expressions in the same order, and the same degenerate cases (a tiny or
/// non-finite determinant, a zero-length result) keep `n`.
#[inline(always)]
pub fn perturb_packet<const N: usize>(n: V3<N>, dp_dx: V3<N>, dp_dy: V3<N>, dh_dx: F<N>, dh_dy: F<N>) -> V3<N> {
    let r1 = dp_dy.cross(n);
    let r2 = n.cross(dp_dx);
    let det = dp_dx.dot(r1);
    let ok = det.abs().ge(F::splat(1e-30)) & det.is_finite();
    let surface_gradient = V3::new(
        (r1.x * dh_dx + r2.x * dh_dy) / det,
        (r1.y * dh_dx + r2.y * dh_dy) / det,
        (r1.z * dh_dx + r2.z * dh_dy) / det,
    );
    (n - surface_gradient).normalize_or(n).select(ok, n)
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

    /// The packet form gives the scalar form's bits, degenerate cases included.
    #[test]
    fn packet_perturb_matches_the_scalar_bits() {
        let mut state = 0x1234_5678u64;
        let mut r = move || crate::test_rng::unit(&mut state) * 2.0 - 1.0;
        let mut cases: Vec<(Vec3, Vec3, Vec3, f32, f32)> = (0..400)
            .map(|_| {
                let n = Vec3::new(r(), r(), r()).normalize_or(Vec3::Z);
                let s = 10f32.powf(r() * 3.0 - 2.0);
                (n, Vec3::new(r(), r(), r()) * s, Vec3::new(r(), r(), r()) * s, r() * s, r() * s)
            })
            .collect();
        // Degenerate: parallel derivatives (det 0), tiny, NaN and infinite ones, a cancelling gradient.
        cases.push((Vec3::Z, Vec3::X, Vec3::X, 0.3, 0.1));
        cases.push((Vec3::Z, Vec3::X * 1e-20, -Vec3::Y * 1e-20, 0.3, 0.1));
        cases.push((Vec3::Z, Vec3::new(f32::NAN, 0.0, 0.0), -Vec3::Y, 0.3, 0.1));
        cases.push((Vec3::Z, Vec3::new(f32::INFINITY, 0.0, 0.0), -Vec3::Y, 0.3, 0.1));
        cases.push((Vec3::Z, Vec3::X, -Vec3::Y, f32::NAN, 0.0));
        cases.push((Vec3::Z, Vec3::X, Vec3::Y, 0.0, 0.0));
        for chunk in cases.chunks(4) {
            let mut p = [V3::<4>::ZERO; 3];
            let (mut hx, mut hy) = (F::<4>::ZERO, F::<4>::ZERO);
            for (i, c) in chunk.iter().enumerate() {
                p[0].set_lane(i, c.0);
                p[1].set_lane(i, c.1);
                p[2].set_lane(i, c.2);
                hx.0[i] = c.3;
                hy.0[i] = c.4;
            }
            let got = perturb_packet(p[0], p[1], p[2], hx, hy);
            for (i, c) in chunk.iter().enumerate() {
                let want = perturb(c.0, c.1, c.2, c.3, c.4);
                assert_eq!(got.lane(i).to_array().map(f32::to_bits), want.to_array().map(f32::to_bits), "{c:?}");
            }
        }
    }
}
