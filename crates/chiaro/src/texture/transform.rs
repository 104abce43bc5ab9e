//! Per-map uv transform (offset, repeat, rotation, center), as three.js's
//! `Texture.updateMatrix` builds it with `Matrix3.setUvTransform`.

use glam::{Affine2, Mat2, Vec2};

/// A texture's uv transform. three.js applies it per vertex
/// (`vMapUv = (M * vec3(uv, 1)).xy`); it is affine, so applying it per pixel
/// to the interpolated uv gives the same result.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UvTransform {
    /// Translation added after scaling and rotation (three.js `offset`).
    pub offset: Vec2,
    /// Scale of uv; (2,2) tiles the image twice (three.js `repeat`).
    pub repeat: Vec2,
    /// Rotation in radians about `center` (three.js `rotation`).
    pub rotation: f32,
    /// Pivot of rotation and scaling (three.js `center`).
    pub center: Vec2,
    /// A general affine map used instead of the parameters above when set
    /// (e.g. glTF's KHR_texture_transform after its v flip, which is R·S, not S·R).
    pub affine: Option<Affine2>,
}

impl Default for UvTransform {
    /// three.js `Texture` defaults: no offset, repeat 1, no rotation, center 0.
    fn default() -> Self {
        UvTransform { offset: Vec2::ZERO, repeat: Vec2::ONE, rotation: 0.0, center: Vec2::ZERO, affine: None }
    }
}

impl UvTransform {
    /// True when the transform maps every uv to itself, so callers can skip it.
    /// `center` is irrelevant then (it only pivots scale and rotation).
    #[inline]
    pub fn is_identity(&self) -> bool {
        if let Some(a) = self.affine {
            return a == Affine2::IDENTITY;
        }
        self.offset == Vec2::ZERO && self.repeat == Vec2::ONE && self.rotation == 0.0
    }

    /// The 2x3 matrix of three.js `Matrix3.setUvTransform(tx, ty, sx, sy, θ, cx, cy)`:
    /// ```text
    /// [ sx*c,  sx*s, -sx*( c*cx + s*cy) + cx + tx ]
    /// [-sy*s,  sy*c, -sy*(-s*cx + c*cy) + cy + ty ]
    /// ```
    /// Build it once per map when transforming many points.
    #[inline]
    pub fn matrix(&self) -> Affine2 {
        if let Some(a) = self.affine {
            return a;
        }
        let (s, c) = if self.rotation == 0.0 { (0.0, 1.0) } else { self.rotation.sin_cos() };
        let Vec2 { x: sx, y: sy } = self.repeat;
        let Vec2 { x: cx, y: cy } = self.center;
        // glam matrices are column-major: columns are (m00, m10) and (m01, m11).
        let linear = Mat2::from_cols(Vec2::new(sx * c, -sy * s), Vec2::new(sx * s, sy * c));
        let translation =
            Vec2::new(-sx * (c * cx + s * cy) + cx + self.offset.x, -sy * (-s * cx + c * cy) + cy + self.offset.y);
        Affine2::from_mat2_translation(linear, translation)
    }

    /// Maps a uv point (mesh uv -> texture uv), including the translation.
    #[inline]
    pub fn apply_point(&self, uv: Vec2) -> Vec2 {
        self.matrix().transform_point2(uv)
    }

    /// Maps a uv difference, e.g. a screen derivative: only the linear part
    /// acts, since d(Mu + t) = M du.
    #[inline]
    pub fn apply_vector(&self, d: Vec2) -> Vec2 {
        self.matrix().transform_vector2(d)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: Vec2, b: Vec2) -> bool {
        (a - b).abs().max_element() < 1e-6
    }

    #[test]
    fn default_is_identity() {
        let t = UvTransform::default();
        assert!(t.is_identity());
        assert_eq!(t.apply_point(Vec2::new(0.3, 0.7)), Vec2::new(0.3, 0.7));
        let centred = UvTransform { center: Vec2::splat(0.5), ..Default::default() };
        assert!(centred.is_identity());
        assert!(close(centred.apply_point(Vec2::new(0.3, 0.7)), Vec2::new(0.3, 0.7)));
    }

    #[test]
    fn repeat_scales_about_origin() {
        let t = UvTransform { repeat: Vec2::splat(2.0), ..Default::default() };
        assert!(!t.is_identity());
        // u' = sx*u = 2 * 0.75.
        assert!(close(t.apply_point(Vec2::new(0.75, 0.25)), Vec2::new(1.5, 0.5)));
        assert!(close(t.apply_vector(Vec2::new(0.1, 0.2)), Vec2::new(0.2, 0.4)));
    }

    #[test]
    fn repeat_about_center_keeps_center_fixed() {
        let t = UvTransform { repeat: Vec2::splat(2.0), center: Vec2::splat(0.5), ..Default::default() };
        // u' = 2u - 2*0.5 + 0.5 = 2u - 0.5.
        assert!(close(t.apply_point(Vec2::splat(0.5)), Vec2::splat(0.5)));
        assert!(close(t.apply_point(Vec2::new(1.0, 0.0)), Vec2::new(1.5, -0.5)));
    }

    #[test]
    fn offset_translates_points_not_vectors() {
        let t = UvTransform { offset: Vec2::new(0.25, -0.5), ..Default::default() };
        assert!(close(t.apply_point(Vec2::new(0.1, 0.2)), Vec2::new(0.35, -0.3)));
        assert!(close(t.apply_vector(Vec2::new(0.1, 0.2)), Vec2::new(0.1, 0.2)));
    }

    #[test]
    fn rotation_follows_threejs_sign() {
        // θ = 90°: c = 0, s = 1, center (0.5, 0.5), so from the matrix
        // u' = v + (-(0*0.5 + 1*0.5) + 0.5) = v
        // v' = -u + (-(-1*0.5 + 0*0.5) + 0.5) = 1 - u.
        let t = UvTransform { rotation: std::f32::consts::FRAC_PI_2, center: Vec2::splat(0.5), ..Default::default() };
        assert!(close(t.apply_point(Vec2::new(1.0, 0.5)), Vec2::new(0.5, 0.0)));
        assert!(close(t.apply_point(Vec2::new(0.5, 1.0)), Vec2::new(1.0, 0.5)));
        assert!(close(t.apply_point(Vec2::splat(0.5)), Vec2::splat(0.5)));
        assert!(close(t.apply_vector(Vec2::new(1.0, 0.0)), Vec2::new(0.0, -1.0)));
    }

    #[test]
    fn all_parameters_together() {
        // tx,ty = (0.1, 0.2), sx,sy = (2, 3), θ = 90°, cx,cy = (0.5, 0.25):
        // m = [0, 2, -2*(0.25) + 0.5 + 0.1; -3, 0, -3*(-0.5) + 0.25 + 0.2]
        //   = [0, 2, 0.1; -3, 0, 1.95].
        let t = UvTransform {
            offset: Vec2::new(0.1, 0.2),
            repeat: Vec2::new(2.0, 3.0),
            rotation: std::f32::consts::FRAC_PI_2,
            center: Vec2::new(0.5, 0.25),
            affine: None,
        };
        let p = Vec2::new(0.3, 0.4);
        assert!(close(t.apply_point(p), Vec2::new(2.0 * 0.4 + 0.1, -3.0 * 0.3 + 1.95)));
    }
}
