//! Setup stage: snaps clipped triangles to fixed-point screen coordinates, builds
//! their edge functions (top-left rule) and the plane equations the shade stage
//! interpolates with.

use glam::{DVec2, Vec3, Vec4};

use crate::geometry::ClipVertex;

/// Sub-pixel precision: 8 fractional bits (256 positions per pixel).
pub const SUBPIXEL_BITS: u32 = 8;
pub const SUBPIXEL_ONE: i64 = 1 << SUBPIXEL_BITS;

/// What the rasterizer needs of a triangle: integer edges and a depth plane.
#[derive(Clone, Copy, Debug)]
pub struct RasterTriangle {
    /// Vertices in 24.8 fixed-point pixel coordinates (y down), ordered so that
    /// every edge function is positive inside.
    pub x: [i64; 3],
    pub y: [i64; 3],
    /// Inclusive pixel bounding box, clamped to the viewport.
    pub min_x: i32,
    pub min_y: i32,
    pub max_x: i32,
    pub max_y: i32,
    /// Window depth z in [0,1] as a plane over pixel coordinates: z = a x + b y + c.
    pub depth_plane: [f64; 3],
}

impl RasterTriangle {
    /// Edge `k` runs from vertex k to vertex k+1. Returns (A, B, C) such that
    /// E(x, y) = A x + B y + C in fixed-point units (16 fractional bits), and the
    /// fill-rule bias (0 for top and left edges, -1 otherwise: a sample exactly on a
    /// shared edge belongs to exactly one of the two triangles).
    #[inline]
    pub fn edge(&self, k: usize) -> (i64, i64, i64, i64) {
        let (x0, y0) = (self.x[k], self.y[k]);
        let (x1, y1) = (self.x[(k + 1) % 3], self.y[(k + 1) % 3]);
        let (dx, dy) = (x1 - x0, y1 - y0);
        // E(p) = dx * (p.y - y0) - dy * (p.x - x0), positive on the interior side.
        let a = -dy;
        let b = dx;
        let c = dy * x0 - dx * y0;
        // With y down and this orientation, a top edge is horizontal going +x and a
        // left edge goes up (dy < 0).
        let top_left = (dy == 0 && dx > 0) || dy < 0;
        (a, b, c, if top_left { 0 } else { -1 })
    }
}

/// What the shade stage needs of a triangle: which object and vertices it came
/// from, and the plane equations that give its barycentric coordinates at a pixel.
#[derive(Clone, Copy, Debug)]
pub struct ShadeTriangle {
    pub object: u32,
    /// Indices of the original (unclipped) triangle's vertices in the vertex buffer.
    pub vertices: [u32; 3],
    /// e_i(x, y) = p[i][0] x + p[i][1] y + p[i][2]; the barycentric weight of
    /// original vertex i at pixel (x, y) is e_i / (e_0 + e_1 + e_2).
    pub planes: [[f64; 3]; 3],
    pub front_facing: bool,
}

/// Viewport mapping from NDC to pixels (y down, pixel centres at .5).
#[derive(Clone, Copy, Debug)]
pub struct Viewport {
    pub width: u32,
    pub height: u32,
}

impl Viewport {
    #[inline]
    pub fn to_pixels(&self, clip: Vec4) -> (f64, f64, f64) {
        let w = clip.w as f64;
        let x = (clip.x as f64 / w * 0.5 + 0.5) * self.width as f64;
        let y = (0.5 - clip.y as f64 / w * 0.5) * self.height as f64;
        let z = clip.z as f64 / w * 0.5 + 0.5;
        (x, y, z)
    }
}

/// The plane v = a x + b y + c through three points (x_i, y_i, v_i).
fn plane_through(p: [DVec2; 3], v: [f64; 3]) -> [f64; 3] {
    let e1 = p[1] - p[0];
    let e2 = p[2] - p[0];
    let det = e1.x * e2.y - e1.y * e2.x;
    let dv1 = v[1] - v[0];
    let dv2 = v[2] - v[0];
    let a = (dv1 * e2.y - dv2 * e1.y) / det;
    let b = (dv2 * e1.x - dv1 * e2.x) / det;
    [a, b, v[0] - a * p[0].x - b * p[0].y]
}

/// Perspective-correct barycentric planes of the ORIGINAL triangle, from its clip
/// coordinates: with A = [X Y W] per vertex, a pixel's homogeneous point is
/// A b, so b ∝ A⁻¹ (x, y, 1) (Olano & Greer, "Triangle scan conversion using 2D
/// homogeneous coordinates", 1997). Equivalent to the lecture's interpolation of
/// 1/z and u/z: e_i = λ_i / w_i, and Σ e_i = 1/w. Returns `None` when the
/// triangle's plane passes through the eye (it is edge-on and has no area).
pub fn perspective_planes(clip: [Vec4; 3], viewport: Viewport) -> Option<[[f64; 3]; 3]> {
    let col = |v: Vec4| glam::DVec3::new(v.x as f64, v.y as f64, v.w as f64);
    let m = glam::DMat3::from_cols(col(clip[0]), col(clip[1]), col(clip[2]));
    let det = m.determinant();
    if det.abs() < 1e-300 || !det.is_finite() {
        return None;
    }
    let inv = m.inverse();
    // Rows of inv act on NDC (x, y, 1); map pixels to NDC: x = 2 px / W - 1, y = 1 - 2 py / H.
    let (sw, sh) = (2.0 / viewport.width as f64, -2.0 / viewport.height as f64);
    let mut planes = [[0.0; 3]; 3];
    for (i, plane) in planes.iter_mut().enumerate() {
        let r = inv.row(i);
        *plane = [r.x * sw, r.y * sh, r.z - r.x + r.y];
    }
    Some(planes)
}

/// Screen-linear (affine) planes for a clipped sub-triangle: barycentrics of the
/// original triangle interpolated linearly in screen space — the artifact the
/// lecture shows when perspective correction is off.
fn affine_planes(screen: [DVec2; 3], bary: [Vec3; 3]) -> [[f64; 3]; 3] {
    let mut planes = [[0.0; 3]; 3];
    for (i, plane) in planes.iter_mut().enumerate() {
        let v = [bary[0][i] as f64, bary[1][i] as f64, bary[2][i] as f64];
        *plane = plane_through(screen, v);
    }
    planes
}

/// Sets up one sub-triangle of a clipped polygon. Returns `None` for triangles
/// with no area after snapping or culled by `keep(front_facing)`.
#[allow(clippy::too_many_arguments)]
pub fn setup_triangle(
    sub: [ClipVertex; 3],
    original_planes: Option<&[[f64; 3]; 3]>,
    object: u32,
    vertices: [u32; 3],
    viewport: Viewport,
    keep: impl Fn(bool) -> bool,
) -> Option<(RasterTriangle, ShadeTriangle)> {
    Snapped::new(sub, viewport, keep).map(|s| s.finish(original_planes, object, vertices))
}

/// The first half of [`setup_triangle`]: a sub-triangle snapped, oriented and
/// kept (it has area, passes `keep` and touches the viewport), before any
/// plane is computed, so callers can skip the original triangle's planes for
/// triangles that are rejected anyway.
#[derive(Clone, Copy, Debug)]
pub struct Snapped {
    x: [i64; 3],
    y: [i64; 3],
    bbox: [i32; 4],
    screen: [DVec2; 3],
    depth: [f64; 3],
    bary: [Vec3; 3],
    front_facing: bool,
}

impl Snapped {
    /// `None` where [`setup_triangle`] returns `None`.
    #[inline]
    pub fn new(sub: [ClipVertex; 3], viewport: Viewport, keep: impl Fn(bool) -> bool) -> Option<Snapped> {
        let mut sx = [0i64; 3];
        let mut sy = [0i64; 3];
        let mut screen = [DVec2::ZERO; 3];
        let mut depth = [0f64; 3];
        for k in 0..3 {
            let (x, y, z) = viewport.to_pixels(sub[k].clip);
            sx[k] = (x * SUBPIXEL_ONE as f64).round() as i64;
            sy[k] = (y * SUBPIXEL_ONE as f64).round() as i64;
            screen[k] = DVec2::new(sx[k] as f64, sy[k] as f64) / SUBPIXEL_ONE as f64;
            depth[k] = z;
        }
        // Twice the signed area in pixel space (y down); negative = counter-clockwise
        // on screen with y up, i.e. front-facing in OpenGL terms.
        let area = (sx[1] - sx[0]) * (sy[2] - sy[0]) - (sy[1] - sy[0]) * (sx[2] - sx[0]);
        if area == 0 {
            return None;
        }
        let front_facing = area < 0;
        if !keep(front_facing) {
            return None;
        }
        let mut order = [0usize, 1, 2];
        if area < 0 {
            order = [0, 2, 1];
        }
        let x = order.map(|k| sx[k]);
        let y = order.map(|k| sy[k]);
        let min_x = (*x.iter().min().unwrap()).div_euclid(SUBPIXEL_ONE) as i32;
        let min_y = (*y.iter().min().unwrap()).div_euclid(SUBPIXEL_ONE) as i32;
        let max_x = (*x.iter().max().unwrap()).div_euclid(SUBPIXEL_ONE) as i32;
        let max_y = (*y.iter().max().unwrap()).div_euclid(SUBPIXEL_ONE) as i32;
        let min_x = min_x.max(0);
        let min_y = min_y.max(0);
        let max_x = max_x.min(viewport.width as i32 - 1);
        let max_y = max_y.min(viewport.height as i32 - 1);
        if min_x > max_x || min_y > max_y {
            return None;
        }
        Some(Snapped {
            x,
            y,
            bbox: [min_x, min_y, max_x, max_y],
            screen,
            depth,
            bary: [sub[0].bary, sub[1].bary, sub[2].bary],
            front_facing,
        })
    }

    /// The second half of [`setup_triangle`]: depth plane and shading planes
    /// (`original_planes`, or screen-linear ones when `None`).
    #[inline]
    pub fn finish(
        self,
        original_planes: Option<&[[f64; 3]; 3]>,
        object: u32,
        vertices: [u32; 3],
    ) -> (RasterTriangle, ShadeTriangle) {
        let Snapped { x, y, bbox: [min_x, min_y, max_x, max_y], screen, depth, bary, front_facing } = self;
        let dp = plane_through(screen, depth);
        let planes = match original_planes {
            Some(p) => *p,
            None => affine_planes(screen, bary),
        };
        (
            RasterTriangle { x, y, min_x, min_y, max_x, max_y, depth_plane: dp },
            ShadeTriangle { object, vertices, planes, front_facing },
        )
    }
}
