//! three.js primitive geometries, built the way three.js (r16x) builds them.
//!
//! Vertex order, index order, uv layout and normals follow three.js's
//! `PlaneGeometry`, `BoxGeometry`, `SphereGeometry`, `CylinderGeometry`,
//! `TorusGeometry` and `TorusKnotGeometry`, so a scene authored against
//! three.js gets the same meshes (and the same texture mapping). The
//! arithmetic is done in `f64`, as JavaScript does, and stored as `f32`, as
//! three.js's `Float32BufferAttribute` does.
//!
//! Angles are in radians. Segment counts are already integers, so three.js's
//! `Math.floor` of them is a no-op here; its other clamps (the sphere's
//! minimum segment counts) are applied. [`Primitive::validate`] (or each
//! geometry's own `validate`) refuses parameters that would give NaNs, only
//! degenerate triangles, or more than [`MAX_TRIANGLES`] triangles; `mesh()`
//! assumes the parameters passed it.

use std::f64::consts::{PI, TAU};

use glam::{DVec3, Vec2};

use crate::mesh::Mesh;

/// The most triangles a primitive may produce (16 million). Larger segment
/// counts are refused by `validate` before anything is allocated.
pub const MAX_TRIANGLES: u64 = 16_000_000;

/// A primitive parameter that cannot be built: which geometry, which
/// parameter, and what is wrong with it.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{geometry}.{parameter}: {reason}")]
pub struct PrimitiveError {
    /// three.js class name, e.g. `"SphereGeometry"`.
    pub geometry: &'static str,
    /// Field name (or names, for a product of segment counts).
    pub parameter: &'static str,
    /// What is wrong, with the value given, e.g. "must be finite, got NaN".
    pub reason: String,
}

fn error(geometry: &'static str, parameter: &'static str, reason: String) -> PrimitiveError {
    PrimitiveError { geometry, parameter, reason }
}

/// A length: finite, not negative, and (unless `allow_zero`) not zero.
fn check_size(
    geometry: &'static str,
    parameter: &'static str,
    value: f32,
    allow_zero: bool,
) -> Result<(), PrimitiveError> {
    if !value.is_finite() {
        return Err(error(geometry, parameter, format!("must be finite, got {value}")));
    }
    if value < 0.0 {
        return Err(error(geometry, parameter, format!("must not be negative, got {value}")));
    }
    if !allow_zero && value == 0.0 {
        return Err(error(
            geometry,
            parameter,
            "must be greater than zero (zero makes every triangle degenerate)".to_string(),
        ));
    }
    Ok(())
}

fn check_angle(geometry: &'static str, parameter: &'static str, value: f32) -> Result<(), PrimitiveError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(error(geometry, parameter, format!("must be a finite angle in radians, got {value}")))
    }
}

fn check_segments(geometry: &'static str, parameter: &'static str, value: u32, min: u32) -> Result<(), PrimitiveError> {
    if value < min {
        let why =
            if value == 0 { "three.js would build nothing usable" } else { "fewer gives only degenerate triangles" };
        return Err(error(geometry, parameter, format!("must be at least {min} ({why}), got {value}")));
    }
    Ok(())
}

fn check_budget(geometry: &'static str, parameter: &'static str, triangles: u128) -> Result<(), PrimitiveError> {
    if triangles > MAX_TRIANGLES as u128 {
        return Err(error(
            geometry,
            parameter,
            format!(
                "segment counts would make {triangles} triangles, more than the limit of \
                 {MAX_TRIANGLES} (16 million); refused before allocating"
            ),
        ));
    }
    Ok(())
}

/// Accumulates a mesh from `f64` arithmetic, storing `f32` like three.js.
struct Builder {
    mesh: Mesh,
}

impl Builder {
    fn with_capacity(vertices: usize, triangles: usize) -> Self {
        // Never reserve more than the validated limit allows, even if `mesh()`
        // is called on parameters that did not pass `validate`.
        let cap = 2 * MAX_TRIANGLES as usize + 1024;
        let vertices = vertices.min(cap);
        let indices = triangles.min(cap).saturating_mul(3);
        Builder {
            mesh: Mesh {
                positions: Vec::with_capacity(vertices),
                normals: Vec::with_capacity(vertices),
                uvs: Vec::with_capacity(vertices),
                uvs1: Vec::new(),
                indices: Vec::with_capacity(indices),
                tangents: Vec::new(),
                colors: Vec::new(),
            },
        }
    }

    fn index(&self) -> u32 {
        self.mesh.positions.len() as u32
    }

    fn vertex(&mut self, position: DVec3, normal: DVec3, u: f64, v: f64) {
        self.mesh.positions.push(position.as_vec3());
        self.mesh.normals.push(normal.as_vec3());
        self.mesh.uvs.push(Vec2::new(u as f32, v as f32));
    }

    /// The analytic tangent of the vertex just added, from ∂p/∂u and ∂p/∂v.
    fn tangent(&mut self, dp_du: DVec3, dp_dv: DVec3) {
        let n = *self.mesh.normals.last().expect("tangent after vertex");
        let t = crate::tangent::analytic_tangent(n, dp_du.as_vec3(), dp_dv.as_vec3());
        self.mesh.tangents.push(t);
    }

    fn triangle(&mut self, a: u32, b: u32, c: u32) {
        self.mesh.indices.extend_from_slice(&[a, b, c]);
    }

    /// The index pattern three.js's `PlaneGeometry` and `BoxGeometry` share:
    /// a `(grid_x + 1) x (grid_y + 1)` row-major vertex grid starting at
    /// `base`, two triangles `(a, b, d)`, `(b, c, d)` per cell.
    fn grid(&mut self, base: u32, grid_x: u32, grid_y: u32) {
        let row = grid_x + 1;
        for iy in 0..grid_y {
            for ix in 0..grid_x {
                let a = base + ix + row * iy;
                let b = base + ix + row * (iy + 1);
                let c = base + (ix + 1) + row * (iy + 1);
                let d = base + (ix + 1) + row * iy;
                self.triangle(a, b, d);
                self.triangle(b, c, d);
            }
        }
    }
}

/// A flat rectangle in the xy plane facing +z; follows three.js's `PlaneGeometry`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlaneGeometry {
    /// Size along x in world units, > 0 (three.js default 1).
    pub width: f32,
    /// Size along y in world units, > 0 (default 1).
    pub height: f32,
    /// Cells along x, ≥ 1 (default 1).
    pub width_segments: u32,
    /// Cells along y, ≥ 1 (default 1).
    pub height_segments: u32,
}

impl Default for PlaneGeometry {
    fn default() -> Self {
        PlaneGeometry { width: 1.0, height: 1.0, width_segments: 1, height_segments: 1 }
    }
}

impl PlaneGeometry {
    const NAME: &'static str = "PlaneGeometry";

    /// Checks the fields against the ranges documented on them and the
    /// [`MAX_TRIANGLES`] budget, without allocating.
    pub fn validate(&self) -> Result<(), PrimitiveError> {
        check_size(Self::NAME, "width", self.width, false)?;
        check_size(Self::NAME, "height", self.height, false)?;
        check_segments(Self::NAME, "width_segments", self.width_segments, 1)?;
        check_segments(Self::NAME, "height_segments", self.height_segments, 1)?;
        check_budget(Self::NAME, "width_segments * height_segments", self.triangle_bound())
    }

    /// An upper bound on the triangle count, known before building.
    pub fn triangle_bound(&self) -> u128 {
        2 * self.width_segments as u128 * self.height_segments as u128
    }

    /// Builds the mesh: positions, normals, uvs and analytic tangents, in
    /// three.js's vertex and index order. Assumes `validate` passed.
    pub fn mesh(&self) -> Mesh {
        let (gx, gy) = (self.width_segments, self.height_segments);
        let (width, height) = (self.width as f64, self.height as f64);
        let (segment_width, segment_height) = (width / gx as f64, height / gy as f64);
        let mut b = Builder::with_capacity((gx as usize + 1) * (gy as usize + 1), 2 * gx as usize * gy as usize);
        for iy in 0..=gy {
            let y = iy as f64 * segment_height - height / 2.0;
            for ix in 0..=gx {
                let x = ix as f64 * segment_width - width / 2.0;
                b.vertex(DVec3::new(x, -y, 0.0), DVec3::Z, ix as f64 / gx as f64, 1.0 - iy as f64 / gy as f64);
                b.tangent(DVec3::X, DVec3::Y);
            }
        }
        b.grid(0, gx, gy);
        b.mesh
    }
}

/// An axis-aligned box centred on the origin; follows three.js's `BoxGeometry`.
///
/// Faces are built in three.js's order +x, -x, +y, -y, +z, -z, each a
/// subdivided plane with its own vertices (uv (0,0)..(1,1) per face). One
/// dimension may be zero (a two-sided card); the faces then keep their
/// outward normals (three.js flips a collapsed face's normal to the
/// negative axis, which only differs in that degenerate case).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoxGeometry {
    /// Size along x in world units, ≥ 0 (three.js default 1).
    pub width: f32,
    /// Size along y in world units, ≥ 0 (default 1).
    pub height: f32,
    /// Size along z in world units, ≥ 0 (default 1).
    pub depth: f32,
    /// Cells along x on the faces that span it, ≥ 1 (default 1).
    pub width_segments: u32,
    /// Cells along y, ≥ 1 (default 1).
    pub height_segments: u32,
    /// Cells along z, ≥ 1 (default 1).
    pub depth_segments: u32,
}

impl Default for BoxGeometry {
    fn default() -> Self {
        BoxGeometry { width: 1.0, height: 1.0, depth: 1.0, width_segments: 1, height_segments: 1, depth_segments: 1 }
    }
}

/// One `buildPlane` call of three.js's `BoxGeometry`: which position axes
/// the face's u, v and w run along, their directions, and the face's sizes.
struct BoxFace {
    u: usize,
    v: usize,
    w: usize,
    u_dir: f64,
    v_dir: f64,
    width: f64,
    height: f64,
    /// Signed: the face lies at `w = depth / 2`.
    depth: f64,
    /// Sign of the face normal along `w` (three.js: `depth > 0 ? 1 : -1`).
    facing: f64,
    grid_x: u32,
    grid_y: u32,
}

impl BoxGeometry {
    const NAME: &'static str = "BoxGeometry";

    /// Checks the fields against the ranges documented on them and the
    /// [`MAX_TRIANGLES`] budget, without allocating.
    pub fn validate(&self) -> Result<(), PrimitiveError> {
        check_size(Self::NAME, "width", self.width, true)?;
        check_size(Self::NAME, "height", self.height, true)?;
        check_size(Self::NAME, "depth", self.depth, true)?;
        let zeros = [self.width, self.height, self.depth].iter().filter(|&&s| s == 0.0).count();
        if zeros >= 2 {
            let parameter = if self.depth == 0.0 { "depth" } else { "height" };
            return Err(error(
                Self::NAME,
                parameter,
                "at most one of width, height and depth may be zero (otherwise every \
                 triangle is degenerate)"
                    .to_string(),
            ));
        }
        check_segments(Self::NAME, "width_segments", self.width_segments, 1)?;
        check_segments(Self::NAME, "height_segments", self.height_segments, 1)?;
        check_segments(Self::NAME, "depth_segments", self.depth_segments, 1)?;
        check_budget(Self::NAME, "width_segments, height_segments, depth_segments", self.triangle_bound())
    }

    /// An upper bound on the triangle count, known before building.
    pub fn triangle_bound(&self) -> u128 {
        let (w, h, d) = (self.width_segments as u128, self.height_segments as u128, self.depth_segments as u128);
        4 * (d * h + w * d + w * h)
    }

    fn faces(&self) -> [BoxFace; 6] {
        let (w, h, d) = (self.width as f64, self.height as f64, self.depth as f64);
        let (ws, hs, ds) = (self.width_segments, self.height_segments, self.depth_segments);
        let face = |u, v, w_axis, u_dir, v_dir, width, height, depth, facing, gx, gy| BoxFace {
            u,
            v,
            w: w_axis,
            u_dir,
            v_dir,
            width,
            height,
            depth,
            facing,
            grid_x: gx,
            grid_y: gy,
        };
        // Axes: 0 = x, 1 = y, 2 = z.
        [
            face(2, 1, 0, -1.0, -1.0, d, h, w, 1.0, ds, hs),   // px
            face(2, 1, 0, 1.0, -1.0, d, h, -w, -1.0, ds, hs),  // nx
            face(0, 2, 1, 1.0, 1.0, w, d, h, 1.0, ws, ds),     // py
            face(0, 2, 1, 1.0, -1.0, w, d, -h, -1.0, ws, ds),  // ny
            face(0, 1, 2, 1.0, -1.0, w, h, d, 1.0, ws, hs),    // pz
            face(0, 1, 2, -1.0, -1.0, w, h, -d, -1.0, ws, hs), // nz
        ]
    }

    /// Builds the mesh: positions, normals, uvs and analytic tangents, in
    /// three.js's vertex and index order. Assumes `validate` passed.
    pub fn mesh(&self) -> Mesh {
        let faces = self.faces();
        let vertices: usize = faces.iter().map(|f| (f.grid_x as usize + 1) * (f.grid_y as usize + 1)).sum();
        let triangles: usize = faces.iter().map(|f| 2 * f.grid_x as usize * f.grid_y as usize).sum();
        let mut b = Builder::with_capacity(vertices, triangles);
        for f in &faces {
            let base = b.index();
            let segment_width = f.width / f.grid_x as f64;
            let segment_height = f.height / f.grid_y as f64;
            let mut normal = DVec3::ZERO;
            normal[f.w] = f.facing;
            for iy in 0..=f.grid_y {
                let y = iy as f64 * segment_height - f.height / 2.0;
                for ix in 0..=f.grid_x {
                    let x = ix as f64 * segment_width - f.width / 2.0;
                    let mut p = DVec3::ZERO;
                    p[f.u] = x * f.u_dir;
                    p[f.v] = y * f.v_dir;
                    p[f.w] = f.depth / 2.0;
                    b.vertex(p, normal, ix as f64 / f.grid_x as f64, 1.0 - iy as f64 / f.grid_y as f64);
                    // u runs along the face's u axis times u_dir; v against its v axis times v_dir.
                    let (mut dp_du, mut dp_dv) = (DVec3::ZERO, DVec3::ZERO);
                    dp_du[f.u] = f.u_dir;
                    dp_dv[f.v] = -f.v_dir;
                    b.tangent(dp_du, dp_dv);
                }
            }
            b.grid(base, f.grid_x, f.grid_y);
        }
        b.mesh
    }
}

/// A UV sphere (or a band / wedge of one); follows three.js's `SphereGeometry`.
///
/// `phi` runs around the y axis (u = 0 at `phi_start`, which for 0 is the
/// -x side), `theta` from the north pole (+y, v = 1) down. At a pole the
/// vertices' u is shifted by half a segment and the degenerate pole
/// triangles are left out, as in three.js.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SphereGeometry {
    /// Radius in world units, > 0 (three.js default 1).
    pub radius: f32,
    /// Segments around y; fewer than 3 count as 3 (default 32).
    pub width_segments: u32,
    /// Segments from pole to pole; fewer than 2 count as 2 (default 16).
    pub height_segments: u32,
    /// Where the sweep around y starts, radians (default 0).
    pub phi_start: f32,
    /// How far it sweeps around y, radians (default 2π).
    pub phi_length: f32,
    /// Where the sweep down from the north pole starts, radians (default 0).
    pub theta_start: f32,
    /// How far it sweeps down, radians (default π: to the south pole).
    pub theta_length: f32,
}

impl Default for SphereGeometry {
    fn default() -> Self {
        SphereGeometry {
            radius: 1.0,
            width_segments: 32,
            height_segments: 16,
            phi_start: 0.0,
            phi_length: std::f32::consts::TAU,
            theta_start: 0.0,
            theta_length: std::f32::consts::PI,
        }
    }
}

/// How close `theta_start + theta_length` must come to π to count as
/// reaching the south pole: f32 parameters cannot hold π exactly.
const POLE_EPSILON: f64 = 1e-6;

impl SphereGeometry {
    const NAME: &'static str = "SphereGeometry";

    /// Segment counts after three.js's clamps (at least 3 around, 2 down).
    pub fn segments(&self) -> (u32, u32) {
        (self.width_segments.max(3), self.height_segments.max(2))
    }

    /// Checks the fields against the ranges documented on them and the
    /// [`MAX_TRIANGLES`] budget, without allocating.
    pub fn validate(&self) -> Result<(), PrimitiveError> {
        check_size(Self::NAME, "radius", self.radius, false)?;
        check_angle(Self::NAME, "phi_start", self.phi_start)?;
        check_angle(Self::NAME, "phi_length", self.phi_length)?;
        check_angle(Self::NAME, "theta_start", self.theta_start)?;
        check_angle(Self::NAME, "theta_length", self.theta_length)?;
        check_budget(Self::NAME, "width_segments * height_segments", self.triangle_bound())
    }

    /// An upper bound on the triangle count, known before building.
    pub fn triangle_bound(&self) -> u128 {
        let (ws, hs) = self.segments();
        2 * ws as u128 * hs as u128
    }

    /// Builds the mesh: positions, normals, uvs and analytic tangents, in
    /// three.js's vertex and index order. Assumes `validate` passed.
    pub fn mesh(&self) -> Mesh {
        let (ws, hs) = self.segments();
        let radius = self.radius as f64;
        let (phi_start, phi_length) = (self.phi_start as f64, self.phi_length as f64);
        let (theta_start, theta_length) = (self.theta_start as f64, self.theta_length as f64);
        let theta_end = (theta_start + theta_length).min(PI);
        let south_pole = theta_end >= PI - POLE_EPSILON;
        let row = ws + 1;
        let mut b = Builder::with_capacity(row as usize * (hs as usize + 1), 2 * ws as usize * hs as usize);
        for iy in 0..=hs {
            let v = iy as f64 / hs as f64;
            let u_offset = if iy == 0 && theta_start == 0.0 {
                0.5 / ws as f64
            } else if iy == hs && south_pole {
                -0.5 / ws as f64
            } else {
                0.0
            };
            let theta = theta_start + v * theta_length;
            let (sin_theta, cos_theta) = theta.sin_cos();
            for ix in 0..=ws {
                let u = ix as f64 / ws as f64;
                let (sin_phi, cos_phi) = (phi_start + u * phi_length).sin_cos();
                let direction = DVec3::new(-cos_phi * sin_theta, cos_theta, sin_phi * sin_theta);
                b.vertex(radius * direction, direction, u + u_offset, 1.0 - v);
                // ∂p/∂φ without its sin θ factor (so it survives at the poles); v falls as θ grows.
                let dp_du = DVec3::new(sin_phi, 0.0, cos_phi) * phi_length.signum();
                let dp_dv = -DVec3::new(-cos_phi * cos_theta, -sin_theta, sin_phi * cos_theta) * theta_length.signum();
                b.tangent(dp_du, dp_dv);
            }
        }
        let at = |iy: u32, ix: u32| iy * row + ix;
        for iy in 0..hs {
            for ix in 0..ws {
                let a = at(iy, ix + 1);
                let bb = at(iy, ix);
                let c = at(iy + 1, ix);
                let d = at(iy + 1, ix + 1);
                if iy != 0 || theta_start > 0.0 {
                    b.triangle(a, bb, d);
                }
                if iy != hs - 1 || !south_pole {
                    b.triangle(bb, c, d);
                }
            }
        }
        b.mesh
    }
}

/// A cylinder, cone or frustum along y; follows three.js's `CylinderGeometry`.
///
/// Built as three.js does: the side (torso) first, then the top cap, then
/// the bottom cap; a cap is omitted when `open_ended` or its radius is zero,
/// and each cap has one centre vertex per segment. `theta` = 0 is the +z
/// side, increasing towards +x.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CylinderGeometry {
    /// Radius at y = +height/2 in world units, ≥ 0 (three.js default 1; 0 makes a cone).
    pub radius_top: f32,
    /// Radius at y = -height/2, ≥ 0, not both radii 0 (default 1).
    pub radius_bottom: f32,
    /// Length along y in world units, > 0 (default 1).
    pub height: f32,
    /// Segments around y, ≥ 1 (default 32).
    pub radial_segments: u32,
    /// Rows along y, ≥ 1 (default 1).
    pub height_segments: u32,
    /// Leave out both caps (default `false`).
    pub open_ended: bool,
    /// Where the sweep around y starts, radians from +z (default 0).
    pub theta_start: f32,
    /// How far it sweeps, radians (default 2π).
    pub theta_length: f32,
}

impl Default for CylinderGeometry {
    fn default() -> Self {
        CylinderGeometry {
            radius_top: 1.0,
            radius_bottom: 1.0,
            height: 1.0,
            radial_segments: 32,
            height_segments: 1,
            open_ended: false,
            theta_start: 0.0,
            theta_length: std::f32::consts::TAU,
        }
    }
}

impl CylinderGeometry {
    const NAME: &'static str = "CylinderGeometry";

    /// Checks the fields against the ranges documented on them and the
    /// [`MAX_TRIANGLES`] budget, without allocating.
    pub fn validate(&self) -> Result<(), PrimitiveError> {
        check_size(Self::NAME, "radius_top", self.radius_top, true)?;
        check_size(Self::NAME, "radius_bottom", self.radius_bottom, true)?;
        if self.radius_top == 0.0 && self.radius_bottom == 0.0 {
            return Err(error(
                Self::NAME,
                "radius_bottom",
                "radius_top and radius_bottom cannot both be zero (three.js would build \
                 no triangles)"
                    .to_string(),
            ));
        }
        // three.js divides by the height for the side normals' slope.
        check_size(Self::NAME, "height", self.height, false)?;
        check_angle(Self::NAME, "theta_start", self.theta_start)?;
        check_angle(Self::NAME, "theta_length", self.theta_length)?;
        check_segments(Self::NAME, "radial_segments", self.radial_segments, 1)?;
        check_segments(Self::NAME, "height_segments", self.height_segments, 1)?;
        check_budget(Self::NAME, "radial_segments * height_segments", self.triangle_bound())
    }

    /// An upper bound on the triangle count, known before building.
    pub fn triangle_bound(&self) -> u128 {
        let (rs, hs) = (self.radial_segments as u128, self.height_segments as u128);
        2 * rs * hs + 2 * rs
    }

    /// Builds the mesh: positions, normals, uvs and analytic tangents, in
    /// three.js's vertex and index order. Assumes `validate` passed.
    pub fn mesh(&self) -> Mesh {
        let (rs, hs) = (self.radial_segments, self.height_segments);
        let (radius_top, radius_bottom) = (self.radius_top as f64, self.radius_bottom as f64);
        let height = self.height as f64;
        let half_height = height / 2.0;
        let (theta_start, theta_length) = (self.theta_start as f64, self.theta_length as f64);
        let top_cap = !self.open_ended && radius_top > 0.0;
        let bottom_cap = !self.open_ended && radius_bottom > 0.0;
        let caps = top_cap as usize + bottom_cap as usize;
        let mut b = Builder::with_capacity(
            (rs as usize + 1) * (hs as usize + 1) + caps * (2 * rs as usize + 1),
            2 * rs as usize * hs as usize + caps * rs as usize,
        );

        // Torso.
        let slope = (radius_bottom - radius_top) / height;
        let row = rs + 1;
        for y in 0..=hs {
            let v = y as f64 / hs as f64;
            let radius = v * (radius_bottom - radius_top) + radius_top;
            for x in 0..=rs {
                let u = x as f64 / rs as f64;
                let (sin_theta, cos_theta) = (u * theta_length + theta_start).sin_cos();
                let position = DVec3::new(radius * sin_theta, -v * height + half_height, radius * cos_theta);
                let normal = DVec3::new(sin_theta, slope, cos_theta).normalize();
                b.vertex(position, normal, u, 1.0 - v);
                // ∂p/∂u follows θ round the axis; uv.y = 1 − v runs up the slant.
                let dp_du = DVec3::new(cos_theta, 0.0, -sin_theta) * theta_length;
                let dp_dv = DVec3::new(
                    -(radius_bottom - radius_top) * sin_theta,
                    height,
                    -(radius_bottom - radius_top) * cos_theta,
                );
                b.tangent(dp_du, dp_dv);
            }
        }
        for x in 0..rs {
            for y in 0..hs {
                let a = y * row + x;
                let bb = (y + 1) * row + x;
                let c = (y + 1) * row + x + 1;
                let d = y * row + x + 1;
                if radius_top > 0.0 || y != 0 {
                    b.triangle(a, bb, d);
                }
                if radius_bottom > 0.0 || y != hs - 1 {
                    b.triangle(bb, c, d);
                }
            }
        }

        // Caps.
        for (top, radius, enabled) in [(true, radius_top, top_cap), (false, radius_bottom, bottom_cap)] {
            if !enabled {
                continue;
            }
            let sign = if top { 1.0 } else { -1.0 };
            let normal = DVec3::new(0.0, sign, 0.0);
            let centre_start = b.index();
            // Cap uvs are (z/2r + 1/2, sign·x/2r + 1/2): ∂p/∂u = +z, ∂p/∂v = sign·x.
            let (dp_du, dp_dv) = (DVec3::Z, DVec3::new(sign, 0.0, 0.0));
            for _ in 0..rs {
                b.vertex(DVec3::new(0.0, half_height * sign, 0.0), normal, 0.5, 0.5);
                b.tangent(dp_du, dp_dv);
            }
            let ring_start = b.index();
            for x in 0..=rs {
                let u = x as f64 / rs as f64;
                let (sin_theta, cos_theta) = (u * theta_length + theta_start).sin_cos();
                b.vertex(
                    DVec3::new(radius * sin_theta, half_height * sign, radius * cos_theta),
                    normal,
                    cos_theta * 0.5 + 0.5,
                    sin_theta * 0.5 * sign + 0.5,
                );
                b.tangent(dp_du, dp_dv);
            }
            for x in 0..rs {
                let c = centre_start + x;
                let i = ring_start + x;
                if top {
                    b.triangle(i, i + 1, c);
                } else {
                    b.triangle(i + 1, i, c);
                }
            }
        }
        b.mesh
    }
}

/// A ring torus around the z axis (lying in the xy plane); follows three.js's
/// `TorusGeometry`. `arc` is how far round the ring it goes, from +x
/// towards +y.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TorusGeometry {
    /// Distance from the centre to the tube's centre line, world units, ≥ 0
    /// (three.js default 1).
    pub radius: f32,
    /// Radius of the tube, > 0 (default 0.4).
    pub tube: f32,
    /// Segments around the tube's cross-section, ≥ 2 (default 12).
    pub radial_segments: u32,
    /// Segments along the ring, ≥ 1 (default 48).
    pub tubular_segments: u32,
    /// Angle the ring covers, radians (default 2π).
    pub arc: f32,
}

impl Default for TorusGeometry {
    fn default() -> Self {
        TorusGeometry { radius: 1.0, tube: 0.4, radial_segments: 12, tubular_segments: 48, arc: std::f32::consts::TAU }
    }
}

impl TorusGeometry {
    const NAME: &'static str = "TorusGeometry";

    /// Checks the fields against the ranges documented on them and the
    /// [`MAX_TRIANGLES`] budget, without allocating.
    pub fn validate(&self) -> Result<(), PrimitiveError> {
        check_size(Self::NAME, "radius", self.radius, true)?;
        check_size(Self::NAME, "tube", self.tube, false)?;
        check_angle(Self::NAME, "arc", self.arc)?;
        // The tube's cross-section always spans a full turn: one segment
        // would join each ring vertex to itself.
        check_segments(Self::NAME, "radial_segments", self.radial_segments, 2)?;
        check_segments(Self::NAME, "tubular_segments", self.tubular_segments, 1)?;
        check_budget(Self::NAME, "radial_segments * tubular_segments", self.triangle_bound())
    }

    /// An upper bound on the triangle count, known before building.
    pub fn triangle_bound(&self) -> u128 {
        2 * self.radial_segments as u128 * self.tubular_segments as u128
    }

    /// Builds the mesh: positions, normals, uvs and analytic tangents, in
    /// three.js's vertex and index order. Assumes `validate` passed.
    pub fn mesh(&self) -> Mesh {
        let (rs, ts) = (self.radial_segments, self.tubular_segments);
        let (radius, tube, arc) = (self.radius as f64, self.tube as f64, self.arc as f64);
        let mut b = Builder::with_capacity((rs as usize + 1) * (ts as usize + 1), 2 * rs as usize * ts as usize);
        for j in 0..=rs {
            let v = j as f64 / rs as f64 * TAU;
            let (sin_v, cos_v) = v.sin_cos();
            for i in 0..=ts {
                let u = i as f64 / ts as f64 * arc;
                let (sin_u, cos_u) = u.sin_cos();
                let position =
                    DVec3::new((radius + tube * cos_v) * cos_u, (radius + tube * cos_v) * sin_u, tube * sin_v);
                let centre = DVec3::new(radius * cos_u, radius * sin_u, 0.0);
                b.vertex(position, (position - centre).normalize(), i as f64 / ts as f64, j as f64 / rs as f64);
                // u runs round the ring, v round the tube.
                let dp_du = DVec3::new(-sin_u, cos_u, 0.0) * arc;
                let dp_dv = DVec3::new(-sin_v * cos_u, -sin_v * sin_u, cos_v);
                b.tangent(dp_du, dp_dv);
            }
        }
        let row = ts + 1;
        for j in 1..=rs {
            for i in 1..=ts {
                let a = row * j + i - 1;
                let bb = row * (j - 1) + i - 1;
                let c = row * (j - 1) + i;
                let d = row * j + i;
                b.triangle(a, bb, d);
                b.triangle(bb, c, d);
            }
        }
        b.mesh
    }
}

/// A tube around a (p, q) torus knot; follows three.js's `TorusKnotGeometry`.
///
/// The curve winds `p` times round the z axis and `q` times through the
/// torus hole; the tube's frame comes, as in three.js, from the difference
/// `T = P2 - P1` of two nearby curve points and their sum `P2 + P1`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TorusKnotGeometry {
    /// Overall radius of the knot in world units, > 0 (three.js default 1).
    pub radius: f32,
    /// Radius of the tube, > 0 (default 0.4).
    pub tube: f32,
    /// Segments along the curve, ≥ 2 (default 64).
    pub tubular_segments: u32,
    /// Segments around the tube's cross-section, ≥ 2 (default 8).
    pub radial_segments: u32,
    /// Turns around the z axis, ≥ 1 (default 2).
    pub p: u32,
    /// Turns through the hole (default 3).
    pub q: u32,
}

impl Default for TorusKnotGeometry {
    fn default() -> Self {
        TorusKnotGeometry { radius: 1.0, tube: 0.4, tubular_segments: 64, radial_segments: 8, p: 2, q: 3 }
    }
}

/// three.js's `calculatePositionOnCurve`.
fn torus_knot_curve(u: f64, p: f64, q: f64, radius: f64) -> DVec3 {
    let (su, cu) = u.sin_cos();
    let qu_over_p = q / p * u;
    let cs = qu_over_p.cos();
    DVec3::new(radius * (2.0 + cs) * 0.5 * cu, radius * (2.0 + cs) * su * 0.5, radius * qu_over_p.sin() * 0.5)
}

impl TorusKnotGeometry {
    const NAME: &'static str = "TorusKnotGeometry";

    /// Checks the fields against the ranges documented on them and the
    /// [`MAX_TRIANGLES`] budget, without allocating.
    pub fn validate(&self) -> Result<(), PrimitiveError> {
        check_size(Self::NAME, "radius", self.radius, false)?;
        check_size(Self::NAME, "tube", self.tube, false)?;
        // Both the curve and the cross-section close on themselves: one
        // segment would join each vertex to itself.
        check_segments(Self::NAME, "tubular_segments", self.tubular_segments, 2)?;
        check_segments(Self::NAME, "radial_segments", self.radial_segments, 2)?;
        if self.p == 0 {
            return Err(error(Self::NAME, "p", "must be at least 1 (three.js divides by p)".to_string()));
        }
        check_budget(Self::NAME, "tubular_segments * radial_segments", self.triangle_bound())
    }

    /// An upper bound on the triangle count, known before building.
    pub fn triangle_bound(&self) -> u128 {
        2 * self.tubular_segments as u128 * self.radial_segments as u128
    }

    /// Builds the mesh: positions, normals and uvs (no tangents;
    /// [`Primitive::mesh`] adds MikkTSpace ones), in three.js's vertex and
    /// index order. Assumes `validate` passed.
    pub fn mesh(&self) -> Mesh {
        let (ts, rs) = (self.tubular_segments, self.radial_segments);
        let (radius, tube) = (self.radius as f64, self.tube as f64);
        let (p, q) = (self.p as f64, self.q as f64);
        let mut b = Builder::with_capacity((rs as usize + 1) * (ts as usize + 1), 2 * rs as usize * ts as usize);
        for i in 0..=ts {
            let u = i as f64 / ts as f64 * p * TAU;
            let p1 = torus_knot_curve(u, p, q, radius);
            let p2 = torus_knot_curve(u + 0.01, p, q, radius);
            let t = p2 - p1;
            let n = p2 + p1;
            let bitangent = t.cross(n);
            let n = bitangent.cross(t).normalize();
            let bitangent = bitangent.normalize();
            for j in 0..=rs {
                let v = j as f64 / rs as f64 * TAU;
                let cx = -tube * v.cos();
                let cy = tube * v.sin();
                let offset = cx * n + cy * bitangent;
                b.vertex(p1 + offset, offset.normalize(), i as f64 / ts as f64, j as f64 / rs as f64);
            }
        }
        // The tube's frame turns along the curve, so ∂p/∂u is not the curve's
        // tangent alone: take ∂p/∂u and ∂p/∂v as central differences on the
        // vertex grid (both directions close on themselves).
        let row = (rs + 1) as usize;
        let at = |i: usize, j: usize| b.mesh.positions[i * row + j];
        let tangents: Vec<glam::Vec4> = (0..=ts as usize)
            .flat_map(|i| (0..row).map(move |j| (i, j)))
            .map(|(i, j)| {
                let (ip, im) = (if i == ts as usize { 1 } else { i + 1 }, if i == 0 { ts as usize - 1 } else { i - 1 });
                let (jp, jm) = (if j == rs as usize { 1 } else { j + 1 }, if j == 0 { rs as usize - 1 } else { j - 1 });
                let n = b.mesh.normals[i * row + j];
                crate::tangent::analytic_tangent(n, at(ip, j) - at(im, j), at(i, jp) - at(i, jm))
            })
            .collect();
        b.mesh.tangents = tangents;
        let row = rs + 1;
        for j in 1..=ts {
            for i in 1..=rs {
                let a = row * (j - 1) + (i - 1);
                let bb = row * j + (i - 1);
                let c = row * j + i;
                let d = row * (j - 1) + i;
                b.triangle(a, bb, d);
                b.triangle(bb, c, d);
            }
        }
        b.mesh
    }
}

/// Any of the three.js primitive geometries.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Primitive {
    /// A [`PlaneGeometry`].
    Plane(PlaneGeometry),
    /// A [`BoxGeometry`].
    Box(BoxGeometry),
    /// A [`SphereGeometry`].
    Sphere(SphereGeometry),
    /// A [`CylinderGeometry`].
    Cylinder(CylinderGeometry),
    /// A [`TorusGeometry`].
    Torus(TorusGeometry),
    /// A [`TorusKnotGeometry`].
    TorusKnot(TorusKnotGeometry),
}

impl Primitive {
    /// Builds the mesh with analytic tangents (∂p/∂u made perpendicular to the
    /// normal, handedness from ∂p/∂v), MikkTSpace if a geometry gave none.
    /// Assumes [`Primitive::validate`] passed.
    pub fn mesh(&self) -> Mesh {
        let mesh = self.mesh_without_tangents();
        if mesh.has_tangents() {
            return mesh;
        }
        crate::tangent::with_mikktspace(&mesh).unwrap_or(mesh)
    }

    fn mesh_without_tangents(&self) -> Mesh {
        match self {
            Primitive::Plane(g) => g.mesh(),
            Primitive::Box(g) => g.mesh(),
            Primitive::Sphere(g) => g.mesh(),
            Primitive::Cylinder(g) => g.mesh(),
            Primitive::Torus(g) => g.mesh(),
            Primitive::TorusKnot(g) => g.mesh(),
        }
    }

    /// Refuses non-finite or negative sizes, segment counts that would build
    /// nothing usable, and meshes over [`MAX_TRIANGLES`], without allocating.
    pub fn validate(&self) -> Result<(), PrimitiveError> {
        match self {
            Primitive::Plane(g) => g.validate(),
            Primitive::Box(g) => g.validate(),
            Primitive::Sphere(g) => g.validate(),
            Primitive::Cylinder(g) => g.validate(),
            Primitive::Torus(g) => g.validate(),
            Primitive::TorusKnot(g) => g.validate(),
        }
    }

    /// An upper bound on the triangle count, known before building.
    pub fn triangle_bound(&self) -> u128 {
        match self {
            Primitive::Plane(g) => g.triangle_bound(),
            Primitive::Box(g) => g.triangle_bound(),
            Primitive::Sphere(g) => g.triangle_bound(),
            Primitive::Cylinder(g) => g.triangle_bound(),
            Primitive::Torus(g) => g.triangle_bound(),
            Primitive::TorusKnot(g) => g.triangle_bound(),
        }
    }

    /// three.js's class name, e.g. `"BoxGeometry"`.
    pub fn type_name(&self) -> &'static str {
        match self {
            Primitive::Plane(_) => PlaneGeometry::NAME,
            Primitive::Box(_) => BoxGeometry::NAME,
            Primitive::Sphere(_) => SphereGeometry::NAME,
            Primitive::Cylinder(_) => CylinderGeometry::NAME,
            Primitive::Torus(_) => TorusGeometry::NAME,
            Primitive::TorusKnot(_) => TorusKnotGeometry::NAME,
        }
    }
}

impl From<PlaneGeometry> for Primitive {
    fn from(g: PlaneGeometry) -> Self {
        Primitive::Plane(g)
    }
}

impl From<BoxGeometry> for Primitive {
    fn from(g: BoxGeometry) -> Self {
        Primitive::Box(g)
    }
}

impl From<SphereGeometry> for Primitive {
    fn from(g: SphereGeometry) -> Self {
        Primitive::Sphere(g)
    }
}

impl From<CylinderGeometry> for Primitive {
    fn from(g: CylinderGeometry) -> Self {
        Primitive::Cylinder(g)
    }
}

impl From<TorusGeometry> for Primitive {
    fn from(g: TorusGeometry) -> Self {
        Primitive::Torus(g)
    }
}

impl From<TorusKnotGeometry> for Primitive {
    fn from(g: TorusKnotGeometry) -> Self {
        Primitive::TorusKnot(g)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;
    use std::f32::consts::{FRAC_PI_2, PI as PI32, TAU as TAU32};

    // ---- helpers -------------------------------------------------------

    fn p64(v: Vec3) -> DVec3 {
        v.as_dvec3()
    }

    fn triangles(m: &Mesh) -> impl Iterator<Item = [usize; 3]> + '_ {
        m.indices.chunks_exact(3).map(|t| [t[0] as usize, t[1] as usize, t[2] as usize])
    }

    /// Buffers line up, indices are in range, everything is finite and
    /// every normal is unit length.
    fn check_well_formed(m: &Mesh) {
        let n = m.positions.len();
        assert!(n > 0);
        assert_eq!(m.normals.len(), n);
        assert_eq!(m.uvs.len(), n);
        assert_eq!(m.indices.len() % 3, 0);
        assert!(m.indices.iter().all(|&i| (i as usize) < n));
        for (k, (p, nrm)) in m.positions.iter().zip(&m.normals).enumerate() {
            assert!(p.is_finite(), "position {k} = {p}");
            assert!((nrm.length() - 1.0).abs() < 1e-5, "normal {k} = {nrm} has length {}", nrm.length());
        }
        assert!(m.uvs.iter().all(|uv| uv.is_finite()));
    }

    /// Every non-degenerate triangle's counter-clockwise geometric normal
    /// points the same way as its three vertex normals. Returns how many
    /// triangles were checked.
    fn check_winding(m: &Mesh) -> usize {
        let mut checked = 0;
        for [a, b, c] in triangles(m) {
            let (pa, pb, pc) = (p64(m.positions[a]), p64(m.positions[b]), p64(m.positions[c]));
            let (e1, e2) = (pb - pa, pc - pa);
            let n = e1.cross(e2);
            if n.length_squared() <= 1e-12 * e1.length_squared() * e2.length_squared() {
                continue;
            }
            let n = n.normalize();
            for i in [a, b, c] {
                let d = n.dot(p64(m.normals[i]));
                assert!(d > 0.0, "triangle {a},{b},{c}: vertex {i} normal disagrees ({d})");
            }
            checked += 1;
        }
        checked
    }

    /// Signed volume enclosed by the mesh (divergence theorem); positive
    /// for a closed mesh wound outward.
    fn signed_volume(m: &Mesh) -> f64 {
        triangles(m)
            .map(|[a, b, c]| p64(m.positions[a]).dot(p64(m.positions[b]).cross(p64(m.positions[c]))) / 6.0)
            .sum()
    }

    fn assert_close(actual: f64, expected: f64, rel: f64, what: &str) {
        let err = (actual - expected).abs() / expected.abs().max(1e-12);
        assert!(err <= rel, "{what}: got {actual}, expected {expected} (relative error {err})");
    }

    fn uvs_in_unit_square(uvs: &[Vec2]) {
        for (k, uv) in uvs.iter().enumerate() {
            assert!((0.0..=1.0).contains(&uv.x) && (0.0..=1.0).contains(&uv.y), "uv {k} = {uv} outside [0,1]");
        }
    }

    fn err_of(p: impl Into<Primitive>) -> PrimitiveError {
        let p = p.into();
        p.validate().expect_err(&format!("{p:?} should have been refused"))
    }

    /// The refusal names the parameter, both in the field and the message.
    fn refused(p: impl Into<Primitive>, parameter: &str) -> String {
        let e = err_of(p);
        let message = e.to_string();
        assert!(
            e.parameter.contains(parameter) && message.contains(parameter),
            "expected a refusal naming {parameter}, got {message:?}"
        );
        message
    }

    // ---- defaults ------------------------------------------------------

    #[test]
    fn defaults_match_three_js() {
        assert_eq!(
            PlaneGeometry::default(),
            PlaneGeometry { width: 1.0, height: 1.0, width_segments: 1, height_segments: 1 }
        );
        let b = BoxGeometry::default();
        assert_eq!((b.width, b.height, b.depth), (1.0, 1.0, 1.0));
        assert_eq!((b.width_segments, b.height_segments, b.depth_segments), (1, 1, 1));
        let s = SphereGeometry::default();
        assert_eq!((s.radius, s.width_segments, s.height_segments), (1.0, 32, 16));
        assert_eq!((s.phi_start, s.phi_length, s.theta_start, s.theta_length), (0.0, TAU32, 0.0, PI32));
        let c = CylinderGeometry::default();
        assert_eq!((c.radius_top, c.radius_bottom, c.height), (1.0, 1.0, 1.0));
        assert_eq!((c.radial_segments, c.height_segments), (32, 1));
        assert_eq!((c.open_ended, c.theta_start, c.theta_length), (false, 0.0, TAU32));
        let t = TorusGeometry::default();
        assert_eq!((t.radius, t.tube, t.radial_segments, t.tubular_segments, t.arc), (1.0, 0.4, 12, 48, TAU32));
        let k = TorusKnotGeometry::default();
        assert_eq!((k.radius, k.tube, k.tubular_segments, k.radial_segments, k.p, k.q), (1.0, 0.4, 64, 8, 2, 3));
    }

    /// Vertex / index counts of three.js's default geometries, as reported
    /// by three.js itself (`geometry.attributes.position.count`,
    /// `geometry.index.count`).
    #[test]
    fn default_counts_match_three_js() {
        let cases: [(Primitive, usize, usize); 6] = [
            (PlaneGeometry::default().into(), 4, 6),
            (BoxGeometry::default().into(), 24, 36),
            (SphereGeometry::default().into(), 561, 2880),
            (CylinderGeometry::default().into(), 196, 384),
            (TorusGeometry::default().into(), 637, 3456),
            (TorusKnotGeometry::default().into(), 585, 3072),
        ];
        for (p, vertices, indices) in cases {
            p.validate().unwrap();
            let m = p.mesh();
            assert_eq!(m.vertex_count(), vertices, "{}", p.type_name());
            assert_eq!(m.indices.len(), indices, "{}", p.type_name());
        }
    }

    // ---- plane ---------------------------------------------------------

    #[test]
    fn plane_counts_uvs_and_winding() {
        for (w, h, gx, gy) in [(1.0, 1.0, 1, 1), (4.0, 2.0, 3, 5), (0.5, 7.0, 10, 1)] {
            let g = PlaneGeometry { width: w, height: h, width_segments: gx, height_segments: gy };
            g.validate().unwrap();
            let m = g.mesh();
            check_well_formed(&m);
            assert_eq!(m.vertex_count() as u32, (gx + 1) * (gy + 1));
            assert_eq!(m.triangle_count() as u32, 2 * gx * gy);
            // First vertex: top-left, uv (0,1); last: bottom-right, uv (1,0).
            assert_eq!(m.positions[0], Vec3::new(-w / 2.0, h / 2.0, 0.0));
            assert_eq!(m.uvs[0], Vec2::new(0.0, 1.0));
            let last = m.vertex_count() - 1;
            assert!((m.positions[last] - Vec3::new(w / 2.0, -h / 2.0, 0.0)).length() < 1e-6);
            assert_eq!(m.uvs[last], Vec2::new(1.0, 0.0));
            for (p, (n, uv)) in m.positions.iter().zip(m.normals.iter().zip(&m.uvs)) {
                assert_eq!(*n, Vec3::Z);
                assert_eq!(p.z, 0.0);
                assert!(p.x.abs() <= w / 2.0 + 1e-6 && p.y.abs() <= h / 2.0 + 1e-6);
                // uv is the position mapped linearly onto the unit square.
                assert!((uv.x - (p.x / w + 0.5)).abs() < 1e-5);
                assert!((uv.y - (p.y / h + 0.5)).abs() < 1e-5);
            }
            uvs_in_unit_square(&m.uvs);
            assert_eq!(check_winding(&m), m.triangle_count());
            // The triangles tile the rectangle exactly once.
            let area: f64 = triangles(&m)
                .map(|[a, b, c]| {
                    let (pa, pb, pc) = (p64(m.positions[a]), p64(m.positions[b]), p64(m.positions[c]));
                    (pb - pa).cross(pc - pa).z / 2.0
                })
                .sum();
            assert_close(area, (w * h) as f64, 1e-5, "plane area");
        }
    }

    // ---- box -----------------------------------------------------------

    #[test]
    fn box_counts_faces_volume_and_winding() {
        for (w, h, d, ws, hs, ds) in [(1.0, 1.0, 1.0, 1, 1, 1), (2.0, 3.0, 4.0, 2, 3, 4), (0.5, 1.5, 2.5, 5, 1, 3)] {
            let g = BoxGeometry {
                width: w,
                height: h,
                depth: d,
                width_segments: ws,
                height_segments: hs,
                depth_segments: ds,
            };
            g.validate().unwrap();
            let m = g.mesh();
            check_well_formed(&m);
            let vertices = 2 * ((ds + 1) * (hs + 1) + (ws + 1) * (ds + 1) + (ws + 1) * (hs + 1));
            assert_eq!(m.vertex_count() as u32, vertices);
            assert_eq!(m.triangle_count() as u32, 4 * (ds * hs + ws * ds + ws * hs));
            let half = Vec3::new(w, h, d) / 2.0;
            for (p, n) in m.positions.iter().zip(&m.normals) {
                // On the face the normal points out of, inside the box's bounds.
                let axis = n.abs().max_position();
                assert_eq!(n.abs()[axis], 1.0);
                assert!((p[axis] - n[axis] * half[axis]).abs() < 1e-6, "{p} not on face {n}");
                assert!((0..3).all(|k| p[k].abs() <= half[k] + 1e-6));
            }
            // Face order: +x, -x, +y, -y, +z, -z.
            let face_sizes = [
                (ds + 1) * (hs + 1),
                (ds + 1) * (hs + 1),
                (ws + 1) * (ds + 1),
                (ws + 1) * (ds + 1),
                (ws + 1) * (hs + 1),
                (ws + 1) * (hs + 1),
            ];
            let expected = [Vec3::X, -Vec3::X, Vec3::Y, -Vec3::Y, Vec3::Z, -Vec3::Z];
            let mut start = 0;
            for (size, normal) in face_sizes.iter().zip(expected) {
                let end = start + *size as usize;
                assert!(m.normals[start..end].iter().all(|n| *n == normal));
                start = end;
            }
            uvs_in_unit_square(&m.uvs);
            assert_eq!(check_winding(&m), m.triangle_count());
            assert_close(signed_volume(&m), (w * h * d) as f64, 1e-5, "box volume");
        }
    }

    #[test]
    fn box_positive_x_face_uvs() {
        // Seen from +x, u runs from +z (left) to -z (right), v from -y to +y.
        let m = BoxGeometry { width: 2.0, height: 4.0, depth: 6.0, ..Default::default() }.mesh();
        let corners = [
            (Vec3::new(1.0, 2.0, 3.0), Vec2::new(0.0, 1.0)),
            (Vec3::new(1.0, 2.0, -3.0), Vec2::new(1.0, 1.0)),
            (Vec3::new(1.0, -2.0, 3.0), Vec2::new(0.0, 0.0)),
            (Vec3::new(1.0, -2.0, -3.0), Vec2::new(1.0, 0.0)),
        ];
        for (k, (p, uv)) in corners.iter().enumerate() {
            assert_eq!(m.positions[k], *p, "vertex {k}");
            assert_eq!(m.uvs[k], *uv, "vertex {k}");
            assert_eq!(m.normals[k], Vec3::X);
        }
        // The first triangle is (a, b, d) = (0, 2, 1).
        assert_eq!(&m.indices[..6], &[0, 2, 1, 2, 3, 1]);
    }

    #[test]
    fn flat_box_is_a_two_sided_card() {
        let g = BoxGeometry { depth: 0.0, ..Default::default() };
        g.validate().unwrap();
        let m = g.mesh();
        check_well_formed(&m);
        // Only the +z and -z faces have area; they face away from each other.
        assert_eq!(check_winding(&m), 4);
        assert!(signed_volume(&m).abs() < 1e-9);
    }

    // ---- sphere --------------------------------------------------------

    /// three.js's sphere triangle count: two per cell, less one per cell in
    /// a row that touches a pole.
    fn sphere_triangles(ws: u32, hs: u32, north: bool, south: bool) -> u32 {
        2 * ws * hs - ws * north as u32 - ws * south as u32
    }

    #[test]
    fn sphere_counts_surface_and_winding() {
        let cases = [
            // (radius, ws, hs, phi_start, phi_length, theta_start, theta_length, north, south)
            (1.0, 32, 16, 0.0, TAU32, 0.0, PI32, true, true),
            (2.5, 7, 5, 0.3, TAU32, 0.0, PI32, true, true),
            (1.0, 12, 6, 0.0, PI32, 0.0, FRAC_PI_2, true, false), // quarter wedge
            (3.0, 10, 4, 0.0, TAU32, 0.5, 2.0, false, false),     // band
            (1.0, 9, 8, 1.0, 4.0, FRAC_PI_2, FRAC_PI_2, false, true),
        ];
        for (r, ws, hs, ps, pl, ts, tl, north, south) in cases {
            let g = SphereGeometry {
                radius: r,
                width_segments: ws,
                height_segments: hs,
                phi_start: ps,
                phi_length: pl,
                theta_start: ts,
                theta_length: tl,
            };
            g.validate().unwrap();
            let m = g.mesh();
            check_well_formed(&m);
            assert_eq!(m.vertex_count() as u32, (ws + 1) * (hs + 1));
            assert_eq!(m.triangle_count() as u32, sphere_triangles(ws, hs, north, south), "{g:?}");
            for (p, n) in m.positions.iter().zip(&m.normals) {
                assert!((p.length() - r).abs() < 1e-5 * r, "{p} not on the sphere");
                assert!((*n - *p / r).length() < 1e-5, "normal {n} not radial at {p}");
                // Inside the theta range.
                let theta = (p.y / r).clamp(-1.0, 1.0).acos();
                assert!(theta >= ts - 1e-3 && theta <= ts + tl + 1e-3);
            }
            let checked = check_winding(&m);
            assert_eq!(checked, m.triangle_count(), "no degenerate triangles left");
        }
    }

    #[test]
    fn sphere_clamps_segments_like_three_js() {
        let g = SphereGeometry { width_segments: 0, height_segments: 1, ..Default::default() };
        g.validate().unwrap();
        let m = g.mesh();
        assert_eq!(m.vertex_count(), 4 * 3);
        assert_eq!(m.triangle_count() as u32, sphere_triangles(3, 2, true, true));
    }

    #[test]
    fn sphere_volume() {
        let g = SphereGeometry { radius: 2.0, width_segments: 256, height_segments: 128, ..Default::default() };
        let v = signed_volume(&g.mesh());
        assert_close(v, 4.0 / 3.0 * std::f64::consts::PI * 8.0, 2e-3, "sphere volume");
    }

    #[test]
    fn sphere_uvs() {
        let (ws, hs) = (8u32, 4u32);
        let r = 2.0;
        let m = SphereGeometry { radius: r, width_segments: ws, height_segments: hs, ..Default::default() }.mesh();
        let row = (ws + 1) as usize;
        // North pole row: v = 1, every vertex at (0, r, 0), u shifted half a segment.
        for ix in 0..row {
            assert!((m.positions[ix] - Vec3::new(0.0, r, 0.0)).length() < 1e-6);
            assert_eq!(m.uvs[ix].y, 1.0);
            assert!((m.uvs[ix].x - (ix as f32 + 0.5) / ws as f32).abs() < 1e-6);
        }
        // South pole row: v = 0, u shifted back half a segment.
        let south = hs as usize * row;
        for ix in 0..row {
            assert!((m.positions[south + ix] - Vec3::new(0.0, -r, 0.0)).length() < 1e-6);
            assert_eq!(m.uvs[south + ix].y, 0.0);
            assert!((m.uvs[south + ix].x - (ix as f32 - 0.5) / ws as f32).abs() < 1e-6);
        }
        // Equator (row hs/2): u = 0 on the -x side, 0.25 on +z, 0.5 on +x,
        // 0.75 on -z, 1 back on -x; v = 0.5.
        let equator = (hs / 2) as usize * row;
        let expected = [(0, -Vec3::X), (2, Vec3::Z), (4, Vec3::X), (6, -Vec3::Z), (8, -Vec3::X)];
        for (ix, dir) in expected {
            let k = equator + ix;
            assert!((m.positions[k] - r * dir).length() < 1e-5, "{}", m.positions[k]);
            assert!((m.uvs[k].x - ix as f32 / ws as f32).abs() < 1e-6);
            assert!((m.uvs[k].y - 0.5).abs() < 1e-6);
        }
        // Off the pole rows, uvs stay in the unit square.
        uvs_in_unit_square(&m.uvs[row..south]);
        // The pole rows stray half a segment beyond it, as in three.js.
        let half = 0.5 / ws as f32;
        assert!(m.uvs.iter().all(|uv| uv.x >= -half - 1e-6 && uv.x <= 1.0 + half + 1e-6));

        // u = 0 follows phi_start.
        let m =
            SphereGeometry { phi_start: FRAC_PI_2, width_segments: 8, height_segments: 4, ..Default::default() }.mesh();
        assert!((m.positions[equator] - Vec3::Z).length() < 1e-5);
        assert_eq!(m.uvs[equator].x, 0.0);
    }

    #[test]
    fn sphere_band_has_no_pole_offsets() {
        let ws = 6u32;
        let m = SphereGeometry {
            width_segments: ws,
            height_segments: 3,
            theta_start: 0.4,
            theta_length: 2.0,
            ..Default::default()
        }
        .mesh();
        uvs_in_unit_square(&m.uvs);
        assert_eq!(m.uvs[0], Vec2::new(0.0, 1.0));
        assert_eq!(*m.uvs.last().unwrap(), Vec2::new(1.0, 0.0));
    }

    // ---- cylinder ------------------------------------------------------

    fn cylinder_counts(g: &CylinderGeometry) -> (u32, u32) {
        let (rs, hs) = (g.radial_segments, g.height_segments);
        let mut vertices = (rs + 1) * (hs + 1);
        let mut tris = 2 * rs * hs;
        if g.radius_top == 0.0 {
            tris -= rs;
        }
        if g.radius_bottom == 0.0 {
            tris -= rs;
        }
        for r in [g.radius_top, g.radius_bottom] {
            if !g.open_ended && r > 0.0 {
                vertices += 2 * rs + 1;
                tris += rs;
            }
        }
        (vertices, tris)
    }

    fn cylinder_cases() -> Vec<CylinderGeometry> {
        let base = CylinderGeometry::default();
        vec![
            base,
            CylinderGeometry {
                radius_top: 0.5,
                radius_bottom: 1.5,
                height: 3.0,
                radial_segments: 7,
                height_segments: 4,
                ..base
            },
            CylinderGeometry {
                radius_top: 0.0, // cone
                radius_bottom: 2.0,
                height: 2.0,
                radial_segments: 16,
                height_segments: 3,
                ..base
            },
            CylinderGeometry {
                radius_top: 1.0,
                radius_bottom: 0.0, // upside-down cone
                height: 1.0,
                radial_segments: 5,
                height_segments: 1,
                ..base
            },
            CylinderGeometry { open_ended: true, radial_segments: 9, height_segments: 2, ..base },
            CylinderGeometry { theta_start: 1.0, theta_length: PI32, radial_segments: 6, ..base },
        ]
    }

    #[test]
    fn cylinder_counts_surface_and_winding() {
        for g in cylinder_cases() {
            g.validate().unwrap();
            let m = g.mesh();
            check_well_formed(&m);
            let (vertices, tris) = cylinder_counts(&g);
            assert_eq!(m.vertex_count() as u32, vertices, "{g:?}");
            assert_eq!(m.triangle_count() as u32, tris, "{g:?}");
            let half = g.height / 2.0;
            let torso = ((g.radial_segments + 1) * (g.height_segments + 1)) as usize;
            for (k, (p, n)) in m.positions.iter().zip(&m.normals).enumerate() {
                let rho = (p.x * p.x + p.z * p.z).sqrt();
                assert!(p.y.abs() <= half + 1e-6);
                if k < torso {
                    // Radius varies linearly from bottom to top.
                    let t = (p.y + half) / g.height;
                    let expected = g.radius_bottom + (g.radius_top - g.radius_bottom) * t;
                    assert!((rho - expected).abs() < 1e-5, "{p}: radius {rho} vs {expected}");
                    // The normal is perpendicular to the slanted side line.
                    let horizontal = (n.x * n.x + n.z * n.z).sqrt();
                    assert!(horizontal > 0.0);
                    let outward = Vec3::new(n.x, 0.0, n.z) / horizontal;
                    let side = (g.radius_top - g.radius_bottom) * outward + g.height * Vec3::Y;
                    assert!(n.dot(side).abs() < 1e-5, "normal {n} at {p}");
                    // The normal's horizontal part points along the radius.
                    if rho > 1e-6 {
                        let radial = Vec3::new(p.x, 0.0, p.z) / rho;
                        assert!((radial - outward).length() < 1e-5, "normal {n} at {p}");
                    }
                } else {
                    // Caps: flat at y = +-h/2, facing up or down, inside the rim.
                    assert!((p.y.abs() - half).abs() < 1e-6);
                    assert_eq!(*n, Vec3::new(0.0, p.y.signum(), 0.0));
                    let rim = if p.y > 0.0 { g.radius_top } else { g.radius_bottom };
                    assert!(rho <= rim + 1e-5);
                }
            }
            uvs_in_unit_square(&m.uvs);
            assert_eq!(check_winding(&m), m.triangle_count(), "{g:?}");
        }
    }

    #[test]
    fn cylinder_volume() {
        use std::f64::consts::PI;
        let base = CylinderGeometry { radial_segments: 512, ..Default::default() };
        let cylinder = CylinderGeometry { radius_top: 2.0, radius_bottom: 2.0, height: 3.0, ..base };
        assert_close(signed_volume(&cylinder.mesh()), PI * 4.0 * 3.0, 1e-4, "cylinder");
        let frustum = CylinderGeometry { radius_top: 0.5, radius_bottom: 1.5, height: 2.0, height_segments: 3, ..base };
        let (r1, r2, h) = (0.5, 1.5, 2.0);
        assert_close(signed_volume(&frustum.mesh()), PI * h / 3.0 * (r1 * r1 + r1 * r2 + r2 * r2), 1e-4, "frustum");
        let cone = CylinderGeometry { radius_top: 0.0, radius_bottom: 1.0, height: 2.0, height_segments: 4, ..base };
        assert_close(signed_volume(&cone.mesh()), PI * 2.0 / 3.0, 1e-4, "cone");
    }

    #[test]
    fn cylinder_uv_and_layout_spot_checks() {
        let g = CylinderGeometry {
            radius_top: 0.5,
            radius_bottom: 1.0,
            height: 2.0,
            radial_segments: 4,
            height_segments: 1,
            ..Default::default()
        };
        let m = g.mesh();
        // Torso starts at the top, theta = 0 on +z, u = 0, v = 1.
        assert_eq!(m.positions[0], Vec3::new(0.0, 1.0, 0.5));
        assert_eq!(m.uvs[0], Vec2::new(0.0, 1.0));
        // A quarter turn later it is on +x.
        assert!((m.positions[1] - Vec3::new(0.5, 1.0, 0.0)).length() < 1e-6);
        // Bottom row, v = 0.
        assert_eq!(m.positions[5], Vec3::new(0.0, -1.0, 1.0));
        assert_eq!(m.uvs[5], Vec2::new(0.0, 0.0));
        // Then the top cap: radial_segments centre vertices, uv (0.5, 0.5).
        for k in 10..14 {
            assert_eq!(m.positions[k], Vec3::new(0.0, 1.0, 0.0));
            assert_eq!(m.uvs[k], Vec2::new(0.5, 0.5));
        }
        // Top cap rim, first vertex on +z: uv (cos 0 / 2 + 1/2, 1/2) = (1, 0.5).
        assert_eq!(m.positions[14], Vec3::new(0.0, 1.0, 0.5));
        assert_eq!(m.uvs[14], Vec2::new(1.0, 0.5));
        // Then the bottom cap.
        assert_eq!(m.positions[19], Vec3::new(0.0, -1.0, 0.0));
        assert_eq!(m.normals[19], -Vec3::Y);
        assert_eq!(m.vertex_count(), 10 + 9 + 9);
    }

    // ---- torus ---------------------------------------------------------

    #[test]
    fn torus_counts_surface_and_winding() {
        for (r, t, rs, ts, arc) in [
            (1.0, 0.4, 12, 48, TAU32),
            (3.0, 1.0, 5, 7, TAU32),
            (2.0, 0.25, 8, 10, PI32), // half ring
            (0.6, 0.5, 6, 20, TAU32), // fat torus, small hole
        ] {
            let g = TorusGeometry { radius: r, tube: t, radial_segments: rs, tubular_segments: ts, arc };
            g.validate().unwrap();
            let m = g.mesh();
            check_well_formed(&m);
            assert_eq!(m.vertex_count() as u32, (rs + 1) * (ts + 1));
            assert_eq!(m.triangle_count() as u32, 2 * rs * ts);
            for (p, n) in m.positions.iter().zip(&m.normals) {
                let rho = (p.x * p.x + p.y * p.y).sqrt();
                // Distance from the core ring is the tube radius...
                let d = ((rho - r).powi(2) + p.z * p.z).sqrt();
                assert!((d - t).abs() < 1e-5, "{p}: {d} from the ring");
                // ...and the normal points from the ring to the vertex
                // (where the ring's nearest point is defined).
                if rho > 1e-3 {
                    let core = Vec3::new(p.x, p.y, 0.0) * (r / rho);
                    assert!((*n - (*p - core) / t).length() < 1e-4, "normal {n} at {p}");
                }
                // Within the arc.
                let angle = p.y.atan2(p.x).rem_euclid(TAU32);
                assert!(angle <= arc + 1e-4 || angle > TAU32 - 1e-4);
            }
            uvs_in_unit_square(&m.uvs);
            assert_eq!(check_winding(&m), m.triangle_count(), "{g:?}");
        }
    }

    #[test]
    fn torus_volume_and_uvs() {
        let (r, t) = (2.0, 0.5);
        let m = TorusGeometry { radius: r, tube: t, radial_segments: 96, tubular_segments: 384, ..Default::default() }
            .mesh();
        let expected = 2.0 * std::f64::consts::PI.powi(2) * r as f64 * (t as f64).powi(2);
        assert_close(signed_volume(&m), expected, 1e-3, "torus volume");
        // The first vertex is the outermost point on +x with uv (0, 0); the
        // last ring's last vertex closes it with uv (1, 1).
        assert_eq!(m.positions[0], Vec3::new(r + t, 0.0, 0.0));
        assert_eq!(m.uvs[0], Vec2::ZERO);
        assert_eq!(*m.uvs.last().unwrap(), Vec2::ONE);
        // Row j = a quarter of the way round the tube is on top (+z).
        let row = 385;
        assert!((m.positions[96 / 4 * row] - Vec3::new(r, 0.0, t)).length() < 1e-5);
    }

    // ---- torus knot ----------------------------------------------------

    /// The (p, q) torus knot three.js builds, written from its definition:
    /// a point going p times round the z axis on a circle of radius
    /// `r (2 + cos φ) / 2` at height `r sin φ / 2`, with φ = q u / p.
    fn knot_point(u: f64, p: f64, q: f64, r: f64) -> DVec3 {
        let phi = q * u / p;
        let rho = r * (2.0 + phi.cos()) / 2.0;
        DVec3::new(rho * u.cos(), rho * u.sin(), r * phi.sin() / 2.0)
    }

    fn knot_tangent(u: f64, p: f64, q: f64, r: f64) -> DVec3 {
        let h = 1e-6;
        (knot_point(u + h, p, q, r) - knot_point(u - h, p, q, r)).normalize()
    }

    #[test]
    fn torus_knot_counts_surface_and_winding() {
        for (r, t, ts, rs, p, q) in
            [(1.0, 0.4, 64, 8, 2, 3), (2.0, 0.3, 100, 6, 3, 2), (1.5, 0.2, 40, 5, 1, 0), (1.0, 0.1, 128, 12, 3, 7)]
        {
            let g = TorusKnotGeometry { radius: r, tube: t, tubular_segments: ts, radial_segments: rs, p, q };
            g.validate().unwrap();
            let m = g.mesh();
            check_well_formed(&m);
            assert_eq!(m.vertex_count() as u32, (ts + 1) * (rs + 1));
            assert_eq!(m.triangle_count() as u32, 2 * ts * rs);
            let (pf, qf, rf) = (p as f64, q as f64, r as f64);
            for i in 0..=ts {
                let u = i as f64 / ts as f64 * pf * std::f64::consts::TAU;
                let centre = knot_point(u, pf, qf, rf);
                let tangent = knot_tangent(u, pf, qf, rf);
                for j in 0..=rs {
                    let k = (i * (rs + 1) + j) as usize;
                    let offset = p64(m.positions[k]) - centre;
                    // On a circle of radius `tube` round the curve point...
                    assert_close(offset.length(), t as f64, 1e-4, "tube radius");
                    // ...roughly perpendicular to the curve (three.js's frame
                    // uses a finite-difference tangent)...
                    assert!(offset.normalize().dot(tangent).abs() < 0.02);
                    // ...with the normal pointing away from the curve.
                    assert!((offset.normalize() - p64(m.normals[k])).length() < 1e-4);
                    assert!((m.uvs[k].x - i as f32 / ts as f32).abs() < 1e-6);
                    assert!((m.uvs[k].y - j as f32 / rs as f32).abs() < 1e-6);
                }
            }
            uvs_in_unit_square(&m.uvs);
            assert_eq!(check_winding(&m), m.triangle_count(), "{g:?}");
        }
    }

    #[test]
    fn torus_knot_volume_is_tube_area_times_length() {
        let (r, t, p, q) = (2.0f32, 0.15f32, 2u32, 3u32);
        let m = TorusKnotGeometry { radius: r, tube: t, tubular_segments: 1024, radial_segments: 48, p, q }.mesh();
        // Curve length by fine sampling.
        let (pf, qf, rf) = (p as f64, q as f64, r as f64);
        let steps = 200_000;
        let end = pf * std::f64::consts::TAU;
        let length: f64 = (0..steps)
            .map(|s| {
                let a = knot_point(end * s as f64 / steps as f64, pf, qf, rf);
                let b = knot_point(end * (s + 1) as f64 / steps as f64, pf, qf, rf);
                (b - a).length()
            })
            .sum();
        let expected = std::f64::consts::PI * (t as f64).powi(2) * length;
        assert_close(signed_volume(&m), expected, 5e-3, "knot volume");
    }

    // ---- validation ----------------------------------------------------

    #[test]
    fn validate_refuses_bad_sizes() {
        for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
            let m = refused(PlaneGeometry { width: bad, ..Default::default() }, "width");
            assert!(m.contains("finite"), "{m}");
            refused(BoxGeometry { depth: bad, ..Default::default() }, "depth");
            refused(SphereGeometry { radius: bad, ..Default::default() }, "radius");
            refused(SphereGeometry { theta_length: bad, ..Default::default() }, "theta_length");
            refused(CylinderGeometry { theta_start: bad, ..Default::default() }, "theta_start");
            refused(TorusGeometry { arc: bad, ..Default::default() }, "arc");
            refused(TorusKnotGeometry { tube: bad, ..Default::default() }, "tube");
        }
        let m = refused(PlaneGeometry { height: -1.0, ..Default::default() }, "height");
        assert!(m.contains("negative"), "{m}");
        refused(BoxGeometry { width: -0.5, ..Default::default() }, "width");
        refused(SphereGeometry { radius: -1.0, ..Default::default() }, "radius");
        refused(SphereGeometry { radius: 0.0, ..Default::default() }, "radius");
        refused(CylinderGeometry { radius_top: -1.0, ..Default::default() }, "radius_top");
        refused(CylinderGeometry { radius_bottom: -1.0, ..Default::default() }, "radius_bottom");
        refused(CylinderGeometry { height: 0.0, ..Default::default() }, "height");
        refused(CylinderGeometry { radius_top: 0.0, radius_bottom: 0.0, ..Default::default() }, "radius_bottom");
        refused(TorusGeometry { tube: 0.0, ..Default::default() }, "tube");
        refused(TorusGeometry { radius: -2.0, ..Default::default() }, "radius");
        refused(TorusKnotGeometry { radius: 0.0, ..Default::default() }, "radius");
        refused(BoxGeometry { width: 0.0, depth: 0.0, ..Default::default() }, "depth");
    }

    #[test]
    fn validate_accepts_what_three_js_allows() {
        let ok: [Primitive; 6] = [
            CylinderGeometry { radius_top: 0.0, ..Default::default() }.into(),
            CylinderGeometry { radius_bottom: 0.0, open_ended: true, ..Default::default() }.into(),
            TorusGeometry { radius: 0.0, ..Default::default() }.into(),
            BoxGeometry { height: 0.0, ..Default::default() }.into(),
            SphereGeometry { width_segments: 0, height_segments: 0, ..Default::default() }.into(),
            TorusKnotGeometry { q: 0, ..Default::default() }.into(),
        ];
        for p in ok {
            p.validate().unwrap();
            check_well_formed(&p.mesh());
        }
    }

    #[test]
    fn validate_refuses_zero_segments() {
        refused(PlaneGeometry { width_segments: 0, ..Default::default() }, "width_segments");
        refused(PlaneGeometry { height_segments: 0, ..Default::default() }, "height_segments");
        for (b, name) in [
            (BoxGeometry { width_segments: 0, ..Default::default() }, "width_segments"),
            (BoxGeometry { height_segments: 0, ..Default::default() }, "height_segments"),
            (BoxGeometry { depth_segments: 0, ..Default::default() }, "depth_segments"),
        ] {
            refused(b, name);
        }
        refused(CylinderGeometry { radial_segments: 0, ..Default::default() }, "radial_segments");
        refused(CylinderGeometry { height_segments: 0, ..Default::default() }, "height_segments");
        refused(TorusGeometry { radial_segments: 1, ..Default::default() }, "radial_segments");
        refused(TorusGeometry { tubular_segments: 0, ..Default::default() }, "tubular_segments");
        refused(TorusKnotGeometry { tubular_segments: 1, ..Default::default() }, "tubular_segments");
        refused(TorusKnotGeometry { radial_segments: 0, ..Default::default() }, "radial_segments");
        refused(TorusKnotGeometry { p: 0, ..Default::default() }, "p");
    }

    #[test]
    fn validate_refuses_huge_meshes_before_allocating() {
        let huge: [(Primitive, &str); 6] = [
            (
                PlaneGeometry { width_segments: u32::MAX, height_segments: u32::MAX, ..Default::default() }.into(),
                "width_segments",
            ),
            (
                BoxGeometry {
                    width_segments: u32::MAX,
                    height_segments: u32::MAX,
                    depth_segments: u32::MAX,
                    ..Default::default()
                }
                .into(),
                "depth_segments",
            ),
            (
                SphereGeometry { width_segments: 4000, height_segments: 2001, ..Default::default() }.into(),
                "height_segments",
            ),
            (CylinderGeometry { radial_segments: 8_000_000, ..Default::default() }.into(), "radial_segments"),
            (TorusGeometry { tubular_segments: u32::MAX, ..Default::default() }.into(), "tubular_segments"),
            (
                TorusKnotGeometry { tubular_segments: 1_000_001, radial_segments: 8, ..Default::default() }.into(),
                "tubular_segments",
            ),
        ];
        for (p, parameter) in huge {
            let message = refused(p, parameter);
            assert!(message.contains("16 million"), "{message}");
        }
        // Just under the limit is accepted (but not built here).
        PlaneGeometry { width_segments: 4000, height_segments: 2000, ..Default::default() }.validate().unwrap();
        TorusKnotGeometry { tubular_segments: 1_000_000, radial_segments: 8, ..Default::default() }.validate().unwrap();
    }

    #[test]
    fn primitive_dispatch() {
        let all: [(Primitive, &str); 6] = [
            (PlaneGeometry::default().into(), "PlaneGeometry"),
            (BoxGeometry::default().into(), "BoxGeometry"),
            (SphereGeometry::default().into(), "SphereGeometry"),
            (CylinderGeometry::default().into(), "CylinderGeometry"),
            (TorusGeometry::default().into(), "TorusGeometry"),
            (TorusKnotGeometry::default().into(), "TorusKnotGeometry"),
        ];
        for (p, name) in all {
            assert_eq!(p.type_name(), name);
            assert!(p.validate().is_ok());
            let m = p.mesh();
            check_well_formed(&m);
            assert_eq!(check_winding(&m), m.triangle_count(), "{name}");
        }
        assert_eq!(Primitive::Sphere(SphereGeometry::default()).mesh(), SphereGeometry::default().mesh());
        let e = err_of(SphereGeometry { radius: -1.0, ..Default::default() });
        assert!(e.to_string().starts_with("SphereGeometry.radius:"), "{e}");
    }
}

#[cfg(test)]
mod tangent_tests {
    use super::*;
    use std::collections::HashMap;

    /// Analytic tangents must agree with MikkTSpace (what glTF and the baker use)
    /// up to tessellation: the angle between them is small and handedness equal.
    fn agrees_with_mikktspace(p: Primitive, max_deg: f32) {
        let analytic = p.mesh();
        assert!(analytic.has_tangents(), "{}", p.type_name());
        let bare = Mesh { tangents: Vec::new(), ..analytic.clone() };
        let mikk = crate::tangent::with_mikktspace(&bare).expect("mikktspace");
        let key = |m: &Mesh, i: usize| {
            let (p, uv) = (m.positions[i], m.uvs[i]);
            [p.x, p.y, p.z, uv.x, uv.y].map(f32::to_bits)
        };
        let lookup: HashMap<_, _> = (0..analytic.positions.len()).map(|i| (key(&analytic, i), i)).collect();
        let (mut worst, mut compared) = (0f32, 0);
        for j in 0..mikk.positions.len() {
            let Some(&i) = lookup.get(&key(&mikk, j)) else { continue };
            let (a, m) = (analytic.tangents[i], mikk.tangents[j]);
            if m.truncate().length() < 0.5 || a.truncate().length() < 0.5 {
                continue; // degenerate corners (poles, cone tips)
            }
            assert_eq!(a.w.signum(), m.w.signum(), "{} vertex {i}: handedness", p.type_name());
            worst =
                worst.max(a.truncate().normalize().dot(m.truncate().normalize()).clamp(-1.0, 1.0).acos().to_degrees());
            compared += 1;
        }
        assert!(compared > analytic.positions.len() / 2, "{}: only {compared} vertices matched", p.type_name());
        assert!(worst < max_deg, "{}: worst angle {worst}°", p.type_name());
    }

    #[test]
    fn cylinder_torus_and_knot_tangents_match_mikktspace() {
        agrees_with_mikktspace(CylinderGeometry::default().into(), 5.0);
        agrees_with_mikktspace(CylinderGeometry { radius_top: 0.0, ..Default::default() }.into(), 5.0);
        agrees_with_mikktspace(
            TorusGeometry { radial_segments: 24, tubular_segments: 64, ..Default::default() }.into(),
            5.0,
        );
        agrees_with_mikktspace(
            TorusKnotGeometry { tubular_segments: 256, radial_segments: 16, ..Default::default() }.into(),
            5.0,
        );
    }
}
