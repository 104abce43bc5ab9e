//! Shadow mapping against analytic answers: footprints of a floating box under
//! directional, spot and point lights (all six cube faces), acne at grazing
//! incidence, contact, the on/off switches, filters, light depth, determinism.

mod common;

use std::sync::Arc;

use chiaro::primitives::BoxGeometry;
use chiaro::{Camera, Frame, LightKind, MaterialKind, Mesh, PassSet, Projection, Scene, ShadowType, Side, Transform};
use common::*;
use glam::{DVec2, DVec3, Vec2, Vec3};

const SIZE: u32 = 256;

/// A square of side 2·half centred at `c`, facing `normal`, with in-plane axes u, v (u × v = normal).
fn quad(c: Vec3, u: Vec3, v: Vec3, half: f32) -> Mesh {
    let n = u.cross(v).normalize();
    let (u, v) = (u * half, v * half);
    Mesh {
        positions: vec![c - u - v, c + u - v, c + u + v, c - u + v],
        normals: vec![n; 4],
        uvs: vec![Vec2::ZERO, Vec2::X, Vec2::ONE, Vec2::Y],
        indices: vec![0, 1, 2, 0, 2, 3],
        ..Default::default()
    }
}

fn unit_box() -> Mesh {
    BoxGeometry { width: 1.0, height: 1.0, depth: 1.0, ..Default::default() }.mesh()
}

fn ortho(position: Vec3, look_at: Vec3, up: Vec3, half: f32) -> Camera {
    Camera {
        projection: Projection::Orthographic { left: -half, right: half, top: half, bottom: -half },
        near: 0.1,
        far: 100.0,
        position,
        look_at,
        up,
    }
}

/// The receiving plane of a test: centre, unit normal, in-plane axes.
#[derive(Clone, Copy)]
struct Receiver {
    c: Vec3,
    u: Vec3,
    v: Vec3,
}

impl Receiver {
    fn normal(&self) -> Vec3 {
        self.u.cross(self.v)
    }
    fn coords(&self, p: DVec3) -> DVec2 {
        let d = p - self.c.as_dvec3();
        DVec2::new(d.dot(self.u.as_dvec3()), d.dot(self.v.as_dvec3()))
    }
}

/// A scene: a receiving plane (object 0) and unit boxes at `boxes` (casting), one light.
fn scene(receiver: Receiver, boxes: &[Vec3], light: chiaro::Light, camera: Camera) -> Scene {
    let mut s = empty_scene(SIZE, SIZE, camera);
    s.renderer.shadow_map.enabled = true;
    s.renderer.shadow_map.kind = ShadowType::Basic;
    let m = add_material(&mut s, material(MaterialKind::Lambert, Vec3::ONE, Side::Front));
    let plane = add_object(&mut s, quad(receiver.c, receiver.u, receiver.v, 6.0), m, Transform::default());
    s.objects[plane].receive_shadow = true;
    for &b in boxes {
        let o = add_object(&mut s, unit_box(), m, at(b));
        s.objects[o].cast_shadow = true;
    }
    let mut light = light;
    light.cast_shadow = true;
    s.lights.push(light);
    s
}

fn render(s: &Scene, threads: usize) -> Frame {
    let passes = PassSet { shadow: true, object_id: true, light_depth: true, ..Default::default() };
    chiaro::Renderer::builder().threads(threads).build().and_then(|r| r.render(s, &s.camera, passes)).unwrap()
}

fn box_corners(centre: Vec3) -> Vec<DVec3> {
    (0..8)
        .map(|i| {
            let s = |bit: i32| if i & bit == 0 { -0.5 } else { 0.5 };
            centre.as_dvec3() + DVec3::new(s(1), s(2), s(4))
        })
        .collect()
}

/// Andrew's monotone chain, counter-clockwise.
fn hull(mut p: Vec<DVec2>) -> Vec<DVec2> {
    p.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    let cross = |o: DVec2, a: DVec2, b: DVec2| (a - o).perp_dot(b - o);
    let mut h: Vec<DVec2> = Vec::new();
    for pass in 0..2 {
        let start = h.len();
        let iter: Box<dyn Iterator<Item = &DVec2>> =
            if pass == 0 { Box::new(p.iter()) } else { Box::new(p.iter().rev()) };
        for &q in iter {
            while h.len() >= start + 2 && cross(h[h.len() - 2], h[h.len() - 1], q) <= 0.0 {
                h.pop();
            }
            h.push(q);
        }
        h.pop();
    }
    h
}

/// Signed distance from a point to a convex CCW polygon's boundary (negative inside).
fn hull_distance(h: &[DVec2], q: DVec2) -> f64 {
    let mut inside = true;
    let mut best = f64::INFINITY;
    for i in 0..h.len() {
        let (a, b) = (h[i], h[(i + 1) % h.len()]);
        if (b - a).perp_dot(q - a) < 0.0 {
            inside = false;
        }
        let t = ((q - a).dot(b - a) / (b - a).length_squared()).clamp(0.0, 1.0);
        best = best.min((a + (b - a) * t - q).length());
    }
    if inside { -best } else { best }
}

/// The world point on the receiver seen at pixel (x, y) by the orthographic camera.
fn pixel_point(camera: &Camera, r: &Receiver, x: u32, y: u32) -> DVec3 {
    let Projection::Orthographic { left, right, top, bottom } = camera.projection else { unreachable!() };
    let (cr, cu, cf) = camera_frame(camera);
    let sx = left as f64 + (x as f64 + 0.5) / SIZE as f64 * (right - left) as f64;
    let sy = top as f64 - (y as f64 + 0.5) / SIZE as f64 * (top - bottom) as f64;
    let o = camera.position.as_dvec3() + cr * sx + cu * sy;
    let t = ray_plane(o - cf * 1e3, cf, r.c.as_dvec3(), r.normal().as_dvec3()).unwrap();
    o - cf * 1e3 + cf * t
}

/// IoU of (shadow < 0.5) against the analytic footprint, over plane pixels.
fn footprint_iou(s: &Scene, r: &Receiver, footprint: &[DVec2]) -> f64 {
    let frame = render(s, 2);
    let shadow = frame.shadow.as_ref().unwrap();
    let ids = frame.object_id.as_ref().unwrap();
    let (mut inter, mut union) = (0usize, 0usize);
    for y in 0..SIZE {
        for x in 0..SIZE {
            let i = (y * SIZE + x) as usize;
            if ids[i] != 0 {
                continue;
            }
            let q = r.coords(pixel_point(&s.camera, r, x, y));
            let analytic = hull_distance(footprint, q) < 0.0;
            let rendered = shadow[i] < 0.5;
            inter += (analytic && rendered) as usize;
            union += (analytic || rendered) as usize;
        }
    }
    assert!(union > 500, "footprint too small: {union} pixels");
    inter as f64 / union as f64
}

fn ground() -> Receiver {
    Receiver { c: Vec3::ZERO, u: Vec3::X, v: Vec3::NEG_Z }
}

fn top_camera() -> Camera {
    ortho(Vec3::new(0.0, 10.0, 0.0), Vec3::ZERO, Vec3::NEG_Z, 4.0)
}

#[test]
fn directional_footprint_matches_the_parallel_projection() {
    let r = ground();
    let to_light = Vec3::new(0.35, 1.0, 0.2).normalize();
    let b = Vec3::new(0.2, 1.5, -0.3);
    let light = light(LightKind::Directional { target: Vec3::ZERO }, 1.0, to_light * 20.0);
    let s = scene(r, &[b], light, top_camera());
    let l = to_light.as_dvec3();
    let fp = hull(box_corners(b).iter().map(|&c| r.coords(c - l * (c.y / l.y))).collect());
    let iou = footprint_iou(&s, &r, &fp);
    eprintln!("directional footprint IoU {iou:.4}");
    assert!(iou >= 0.98, "IoU {iou}");
}

#[test]
fn spot_footprint_matches_the_central_projection() {
    let r = ground();
    let pos = Vec3::new(1.0, 6.0, 0.5);
    let b = Vec3::new(0.3, 1.5, 0.0);
    let light = light(
        LightKind::Spot { target: Vec3::ZERO, angle: 40f32.to_radians(), penumbra: 0.0, distance: 0.0, decay: 0.0 },
        1.0,
        pos,
    );
    let s = scene(r, &[b], light, top_camera());
    let p = pos.as_dvec3();
    let fp = hull(box_corners(b).iter().map(|&c| r.coords(p + (c - p) * (p.y / (p.y - c.y)))).collect());
    let iou = footprint_iou(&s, &r, &fp);
    eprintln!("spot footprint IoU {iou:.4}");
    assert!(iou >= 0.98, "IoU {iou}");
}

#[test]
fn point_footprint_matches_in_each_cube_face() {
    let pos = Vec3::new(0.1, 0.2, -0.1);
    for d in [Vec3::X, Vec3::NEG_X, Vec3::Y, Vec3::NEG_Y, Vec3::Z, Vec3::NEG_Z] {
        // In-plane axes perpendicular to d, with u × v = -d (facing the light).
        let u = if d.x.abs() > 0.5 { Vec3::Z } else { Vec3::X };
        let v = (-d).cross(u);
        let r = Receiver { c: pos + d * 4.0, u, v };
        let b = pos + d * 2.0 + u * 0.4 + v * 0.3;
        let light = light(LightKind::Point { distance: 0.0, decay: 0.0 }, 1.0, pos);
        let camera = ortho(pos - d * 2.0, pos + d * 4.0, v, 4.0);
        let s = scene(r, &[b], light, camera);
        let p = pos.as_dvec3();
        let fp = hull(
            box_corners(b)
                .iter()
                .map(|&c| {
                    let t = ray_plane(p, c - p, r.c.as_dvec3(), r.normal().as_dvec3()).unwrap();
                    r.coords(p + (c - p) * t)
                })
                .collect(),
        );
        let iou = footprint_iou(&s, &r, &fp);
        eprintln!("point footprint, face {d}: IoU {iou:.4}");
        assert!(iou >= 0.98, "face {d}: IoU {iou}");
    }
}

/// Fraction of plane pixels with shadow >= 0.99, for a plane that casts and receives.
fn lit_fraction(s: &Scene) -> f64 {
    let frame = render(s, 2);
    let shadow = frame.shadow.as_ref().unwrap();
    let ids = frame.object_id.as_ref().unwrap();
    let plane: Vec<usize> = (0..ids.len()).filter(|&i| ids[i] == 0).collect();
    assert!(plane.len() > 1000);
    plane.iter().filter(|&&i| shadow[i] >= 0.99).count() as f64 / plane.len() as f64
}

#[test]
fn no_acne_on_a_self_shadowing_plane_at_grazing_incidence() {
    for kind in ShadowType::ALL {
        for deg in [0.0f32, 45.0, 70.0, 85.0] {
            let t = deg.to_radians();
            let to_light = Vec3::new(t.sin(), t.cos(), 0.3 * t.sin()).normalize();
            let light = light(LightKind::Directional { target: Vec3::ZERO }, 1.0, to_light * 10.0);
            let mut s = scene(ground(), &[], light, top_camera());
            s.objects[0].cast_shadow = true;
            s.renderer.shadow_map.kind = kind;
            let f = lit_fraction(&s);
            eprintln!("{} at {deg}°: {:.5} lit", kind.name(), f);
            assert!(f >= 0.999, "{} at {deg}°: only {f} lit", kind.name());
        }
    }
    // And for spot and point lights at a grazing angle.
    let spot = light(
        LightKind::Spot { target: Vec3::ZERO, angle: 80f32.to_radians(), penumbra: 0.0, distance: 0.0, decay: 0.0 },
        1.0,
        Vec3::new(6.0, 0.8, 0.0),
    );
    let point = light(LightKind::Point { distance: 0.0, decay: 0.0 }, 1.0, Vec3::new(0.5, 0.6, 0.2));
    for l in [spot, point] {
        let mut s = scene(ground(), &[], l, top_camera());
        s.objects[0].cast_shadow = true;
        s.renderer.shadow_map.kind = ShadowType::Pcf;
        let f = lit_fraction(&s);
        assert!(f >= 0.999, "{:?}: only {f} lit", l.kind);
    }
}

#[test]
fn no_acne_on_a_coarse_sphere_lit_at_a_low_angle() {
    // A convex body cannot shadow a facet that faces the light. On a 16x8
    // sphere a facet's normal is within 17° of the smooth normals over it, so
    // wherever the shading normal has n·l > sin 17° + margin (0.35) the facet
    // faces the light and must be lit, under every filter, also near the
    // terminator of a light 8° above the horizon.
    let sphere = chiaro::primitives::SphereGeometry {
        radius: 1.0,
        width_segments: 16,
        height_segments: 8,
        ..Default::default()
    };
    let t = 8f32.to_radians();
    let to_light = Vec3::new(t.cos() * 0.8, t.sin(), t.cos() * 0.6).normalize();
    for kind in ShadowType::ALL {
        let mut s = empty_scene(160, 160, ortho(Vec3::new(0.0, 0.6, 5.0), Vec3::ZERO, Vec3::Y, 1.3));
        s.renderer.shadow_map.enabled = true;
        s.renderer.shadow_map.kind = kind;
        let m = add_material(&mut s, material(MaterialKind::Lambert, Vec3::ONE, Side::Front));
        let o = add_object(&mut s, sphere.mesh(), m, Transform::default());
        s.objects[o].cast_shadow = true;
        s.objects[o].receive_shadow = true;
        let mut l = light(LightKind::Directional { target: Vec3::ZERO }, 1.0, to_light * 10.0);
        l.cast_shadow = true;
        l.shadow.camera =
            chiaro::ShadowFrustum { left: -2.0, right: 2.0, top: 2.0, bottom: -2.0, near: 0.5, far: 20.0 };
        l.shadow.map_size = 512;
        s.lights.push(l);
        let passes = PassSet { shadow: true, normal: true, ..Default::default() };
        let frame =
            chiaro::Renderer::builder().threads(2).build().and_then(|r| r.render(&s, &s.camera, passes)).unwrap();
        let (shadow, normal) = (frame.shadow.as_ref().unwrap(), frame.normal.as_ref().unwrap());
        let facing: Vec<usize> = (0..normal.len()).filter(|&i| normal[i].dot(to_light) > 0.35).collect();
        let acne = facing.iter().filter(|&&i| shadow[i] < 0.99).count();
        assert!(facing.len() > 3000, "{}", facing.len());
        assert_eq!(acne, 0, "{}: {acne} of {} light-facing pixels shadowed", kind.name(), facing.len());
    }
}

#[test]
fn a_box_resting_on_the_plane_has_no_lit_gap_at_its_base() {
    let r = ground();
    let to_light = Vec3::new(1.0, 1.0, 0.4).normalize();
    let b = Vec3::new(0.0, 0.5, 0.0);
    let light = light(LightKind::Directional { target: Vec3::ZERO }, 1.0, to_light * 20.0);
    for kind in [ShadowType::Basic, ShadowType::Pcf] {
        let mut s = scene(r, &[b], light, top_camera());
        s.objects[0].cast_shadow = true;
        s.renderer.shadow_map.kind = kind;
        let frame = render(&s, 2);
        let (shadow, ids) = (frame.shadow.as_ref().unwrap(), frame.object_id.as_ref().unwrap());
        let l = to_light.as_dvec3();
        let fp = hull(box_corners(b).iter().map(|&c| r.coords(c - l * (c.y / l.y))).collect());
        let texel = 10.0 / 512.0;
        let pixel = 8.0 / SIZE as f64 * std::f64::consts::SQRT_2;
        let mut checked = 0;
        for y in 0..SIZE {
            for x in 0..SIZE {
                let i = (y * SIZE + x) as usize;
                let q = r.coords(pixel_point(&s.camera, &r, x, y));
                // Plane pixels inside the footprint, beyond one texel (and the filter) from its edge.
                let margin = texel * if kind == ShadowType::Basic { 1.0 } else { 3.0 } + pixel;
                if ids[i] == 0 && hull_distance(&fp, q) < -margin {
                    checked += 1;
                    assert!(shadow[i] < 0.5, "{}: lit at {q} (shadow {})", kind.name(), shadow[i]);
                }
            }
        }
        assert!(checked > 300, "{checked}");
    }
}

/// Mean shadow of the plane pixels in the analytic footprint of the directional test scene.
fn footprint_shadow(s: &Scene) -> (f64, Vec<f32>) {
    let frame = render(s, 2);
    let color = frame.color.iter().map(|c| c.x).collect();
    let c = frame.shadow_channels;
    let shadow = if c == 0 { vec![1.0; (SIZE * SIZE) as usize] } else { frame.shadow.unwrap() };
    let c = c.max(1);
    let ids = frame.object_id.unwrap();
    let mut dark = Vec::new();
    // Pixels near the footprint's centre (see `flags` below).
    for y in 0..SIZE {
        for x in 0..SIZE {
            let i = (y * SIZE + x) as usize;
            let q = ground().coords(pixel_point(&s.camera, &ground(), x, y));
            if ids[i] == 0 && (q - DVec2::new(-0.5, 0.5)).length() < 0.2 {
                dark.push(shadow[i * c] as f64);
            }
        }
    }
    (dark.iter().sum::<f64>() / dark.len() as f64, color)
}

#[test]
fn each_switch_turns_the_shadow_off() {
    let to_light = Vec3::new(0.0, 1.0, 0.0);
    let light = light(LightKind::Directional { target: Vec3::ZERO }, 1.0, to_light * 20.0);
    // A box over (-0.5, 0, -0.5): its footprint is below it, visible around a smaller box? Use a thin
    // caster above eye level instead: the camera sees the plane through nothing but the caster itself,
    // so the caster is made invisible to the camera by being a one-sided quad facing up-away.
    let mut base = scene(ground(), &[], light, top_camera());
    // The caster: a downward-facing quad at y = 2 (culled for the camera above, drawn in the shadow pass).
    let m = base.objects[0].material;
    let q = add_object(&mut base, quad(Vec3::new(-0.5, 2.0, -0.5), Vec3::X, Vec3::Z, 0.5), m, Transform::default());
    base.objects[q].cast_shadow = true;
    let (on, lit_color_on) = footprint_shadow(&base);
    assert!(on < 0.01, "shadow expected, got {on}");
    let mut reference = base.clone();
    reference.objects.pop();
    let (_, unshadowed) = footprint_shadow(&reference);
    assert_ne!(lit_color_on, unshadowed);

    let mut off = base.clone();
    off.renderer.shadow_map.enabled = false;
    let (v, c) = footprint_shadow(&off);
    assert_eq!((v, &c), (1.0, &unshadowed), "renderer switch");

    let mut off = base.clone();
    off.lights[0].cast_shadow = false;
    let (v, c) = footprint_shadow(&off);
    assert_eq!((v, &c), (1.0, &unshadowed), "light switch");

    let mut off = base.clone();
    off.objects[q].cast_shadow = false;
    let (v, c) = footprint_shadow(&off);
    assert_eq!((v, &c), (1.0, &unshadowed), "non-casting object is lit through");

    let mut off = base.clone();
    off.objects[0].receive_shadow = false;
    let (v, c) = footprint_shadow(&off);
    assert_eq!((v, &c), (1.0, &unshadowed), "non-receiving object shows no shadow");
}

/// Row-averaged shadow profile across a straight shadow edge (the edge runs along
/// image columns): plane pixels only, x from left to right.
fn edge_profile(kind: ShadowType, caster_height: f32) -> Vec<f64> {
    columns(&edge_shadow(kind, caster_height, 1.0, 8))
}

/// The column means of a SIZE x SIZE image.
fn columns(shadow: &[f32]) -> Vec<f64> {
    (0..SIZE).map(|x| (0..SIZE).map(|y| shadow[(y * SIZE + x) as usize] as f64).sum::<f64>() / SIZE as f64).collect()
}

/// The shadow pass of the straight-edge scene: a caster quad at `caster_height`
/// covering x < 0 under a light straight above, seen from above (±1 unit
/// across SIZE pixels: 128 pixels per unit, a map texel is 10/512 units = 2.5
/// pixels), with the light's `radius` and `blur_samples`.
fn edge_shadow(kind: ShadowType, caster_height: f32, radius: f32, blur_samples: u32) -> Vec<f32> {
    edge_shadow_turned(kind, caster_height, radius, blur_samples, 0.0)
}

/// [`edge_shadow`] with the caster and the camera turned `degrees` about the
/// vertical: the edge still runs along image columns, but across the light
/// map's texel grid at that angle.
fn edge_shadow_turned(kind: ShadowType, caster_height: f32, radius: f32, blur_samples: u32, degrees: f32) -> Vec<f32> {
    let r = ground();
    let turn = |v: Vec3| if degrees == 0.0 { v } else { glam::Quat::from_rotation_y(degrees.to_radians()) * v };
    // A large caster quad facing down with its edge along world z at x = 0.
    let light = light(LightKind::Directional { target: Vec3::ZERO }, 1.0, Vec3::new(0.0, 20.0, 0.0));
    let mut s = scene(r, &[], light, ortho(Vec3::new(0.0, 10.0, 0.0), Vec3::ZERO, turn(Vec3::NEG_Z), 1.0));
    let m = s.objects[0].material;
    let caster = quad(turn(Vec3::new(-3.0, caster_height, 0.0)), turn(Vec3::X), turn(Vec3::Z), 3.0);
    let q = add_object(&mut s, caster, m, Transform::default());
    s.objects[q].cast_shadow = true;
    s.renderer.shadow_map.kind = kind;
    s.lights[0].shadow.size = 0.1;
    s.lights[0].shadow.radius = radius;
    s.lights[0].shadow.blur_samples = blur_samples;
    render(&s, 2).shadow.unwrap()
}

/// Map texels per image pixel in the straight-edge scene.
const EDGE_TEXELS_PER_PIXEL: f64 = (2.0 / SIZE as f64) / (10.0 / 512.0);

/// The 10%–90% width of a rising profile in map texels, the crossings
/// interpolated between pixels.
fn rise_texels(p: &[f64]) -> f64 {
    let crossing = |level: f64| {
        let i = p.iter().position(|&v| v > level).unwrap();
        (i - 1) as f64 + (level - p[i - 1]) / (p[i] - p[i - 1])
    };
    (crossing(0.9) - crossing(0.1)) * EDGE_TEXELS_PER_PIXEL
}

/// Width (in pixels) of the rising part of a profile: from 0.1 to 0.9.
fn penumbra_width(p: &[f64]) -> usize {
    let a = p.iter().position(|&v| v > 0.1).unwrap();
    let b = p.iter().position(|&v| v > 0.9).unwrap();
    b - a
}

#[test]
fn filters_give_hard_or_monotonic_soft_edges() {
    // Basic: only 0 and 1.
    let frame = {
        let light = light(LightKind::Directional { target: Vec3::ZERO }, 1.0, Vec3::new(3.0, 10.0, 1.0));
        render(&scene(ground(), &[Vec3::new(0.0, 1.5, 0.0)], light, top_camera()), 2)
    };
    assert!(frame.shadow.unwrap().iter().all(|&v| v == 0.0 || v == 1.0));
    for kind in [ShadowType::Pcf, ShadowType::PcfSoft, ShadowType::Vsm, ShadowType::Pcss] {
        let p = edge_profile(kind, 0.5);
        assert!(p[0] < 0.02 && p[p.len() - 1] > 0.98, "{}: {} .. {}", kind.name(), p[0], p[p.len() - 1]);
        for w in p.windows(2) {
            assert!(w[1] >= w[0] - 1e-3, "{}: profile not monotonic: {:?}", kind.name(), w);
        }
        let soft = p.iter().filter(|&&v| v > 0.02 && v < 0.98).count();
        eprintln!("{}: {} penumbra pixels", kind.name(), soft);
        assert!(soft >= 2, "{}: no penumbra", kind.name());
    }
}

#[test]
fn pcss_penumbra_widens_with_distance_from_the_caster() {
    let near = penumbra_width(&edge_profile(ShadowType::Pcss, 0.3));
    let far = penumbra_width(&edge_profile(ShadowType::Pcss, 2.0));
    eprintln!("pcss penumbra: {near} px at 0.3, {far} px at 2.0");
    assert!(far > near * 2, "{near} vs {far}");
    // PCF does not: same width at both heights.
    let a = penumbra_width(&edge_profile(ShadowType::Pcf, 0.3));
    let b = penumbra_width(&edge_profile(ShadowType::Pcf, 2.0));
    assert!(a.abs_diff(b) <= 1, "{a} vs {b}");
}

#[test]
fn light_depth_of_a_directional_light_over_a_plane_is_analytic() {
    let to_light = Vec3::new(0.3, 1.0, -0.2).normalize();
    let pos = to_light * 12.0;
    let light = light(LightKind::Directional { target: Vec3::ZERO }, 1.0, pos);
    let mut s = scene(ground(), &[], light, top_camera());
    s.objects[0].cast_shadow = true;
    let frame = render(&s, 2);
    let (w, h, depth) = frame.light_depth[0].clone().unwrap();
    assert_eq!((w, h), (512, 512));
    // Light camera frame, as three.js lookAt: forward = -to_light.
    let cam = ortho(pos, Vec3::ZERO, Vec3::Y, 5.0);
    let (cr, cu, cf) = camera_frame(&cam);
    let (near, far) = (0.5, 500.0);
    let mut worst = 0.0f64;
    for y in 0..h {
        for x in 0..w {
            let sx = -5.0 + (x as f64 + 0.5) / 512.0 * 10.0;
            let sy = 5.0 - (y as f64 + 0.5) / 512.0 * 10.0;
            let o = pos.as_dvec3() + cr * sx + cu * sy;
            let t = ray_plane(o, cf, DVec3::ZERO, DVec3::Y).unwrap();
            let q = o + cf * t;
            let expected = if q.x.abs() <= 6.0 && q.z.abs() <= 6.0 { (t - near) / (far - near) } else { 1.0 };
            let got = depth[(y * w + x) as usize] as f64;
            // Texels straddling the plane's edge may go either way.
            if (q.x.abs() - 6.0).abs() < 0.05 || (q.z.abs() - 6.0).abs() < 0.05 {
                continue;
            }
            worst = worst.max((got - expected).abs());
        }
    }
    eprintln!("light depth: worst error {worst:e} (normalised), {:e} world", worst * (far - near));
    assert!(worst * (far - near) < 1e-3, "{worst}");
}

#[test]
fn every_filter_is_deterministic_across_thread_counts() {
    for kind in ShadowType::ALL {
        let mut s = scene(
            ground(),
            &[Vec3::new(0.2, 1.0, 0.1), Vec3::new(-1.5, 0.5, 1.0)],
            light(LightKind::Directional { target: Vec3::ZERO }, 1.0, Vec3::new(3.0, 8.0, 2.0)),
            top_camera(),
        );
        s.objects[0].cast_shadow = true;
        let mut spot = light(
            LightKind::Spot { target: Vec3::ZERO, angle: 0.7, penumbra: 0.2, distance: 0.0, decay: 0.0 },
            1.0,
            Vec3::new(-2.0, 6.0, 1.0),
        );
        spot.cast_shadow = true;
        let mut point = light(LightKind::Point { distance: 0.0, decay: 0.0 }, 1.0, Vec3::new(1.0, 3.0, -1.0));
        point.cast_shadow = true;
        s.lights.extend([spot, point]);
        s.renderer.shadow_map.kind = kind;
        let a = render(&s, 1);
        let b = render(&s, 2);
        assert_eq!(a.shadow_channels, 3);
        assert!(a.color == b.color && a.shadow == b.shadow, "{}", kind.name());
        assert!(a.shadow.as_ref().unwrap().iter().any(|&v| v < 0.5), "{}: no shadow at all", kind.name());
        let _ = Arc::new(0);
    }
}

#[test]
fn auto_fit_covers_receivers_outside_the_default_frustum() {
    // Everything sits 12 units from the light's target, outside three.js's
    // default ±5 shadow frustum: without auto_fit nothing is shadowed (points
    // outside the frustum are lit); with it, the footprint is exact again.
    let r = Receiver { c: Vec3::new(12.0, 0.0, 0.0), u: Vec3::X, v: Vec3::NEG_Z };
    let to_light = Vec3::new(0.35, 1.0, 0.2).normalize();
    let b = Vec3::new(12.2, 1.5, -0.3);
    let light = light(LightKind::Directional { target: Vec3::ZERO }, 1.0, to_light * 20.0);
    let camera = ortho(Vec3::new(12.0, 10.0, 0.0), Vec3::new(12.0, 0.0, 0.0), Vec3::NEG_Z, 4.0);
    let mut s = scene(r, &[b], light, camera);
    let l = to_light.as_dvec3();
    let fp = hull(box_corners(b).iter().map(|&c| r.coords(c - l * (c.y / l.y))).collect());
    let without = footprint_iou(&s, &r, &fp);
    assert!(without < 0.05, "default frustum already covers it (IoU {without})");
    s.lights[0].shadow.auto_fit = true;
    let with = footprint_iou(&s, &r, &fp);
    eprintln!("auto_fit footprint IoU {with:.4} (without: {without:.4})");
    assert!(with >= 0.98, "IoU {with}");
}

#[test]
fn spot_bias_is_in_perspective_window_depth_units() {
    // A self-shadowing plane 5 units under a spot light (near 0.5, far 500): a
    // window-depth bias b moves the receiver by b·d²(f−n)/(f·n) ≈ 50·b there
    // (three.js's perspective depth), not b·(f−n) ≈ 500·b. The slope tolerance
    // is half a texel (≈ 0.012 at the centre; the 50° cone covers the view), so
    // b = 5e-5 (0.0025 deep) stays lit and b = 1e-3 (0.05 deep) self-shadows;
    // with linear units (0.025 and 0.5 deep) both would.
    let lit_with_bias = |bias: f32| {
        let spot =
            LightKind::Spot { target: Vec3::ZERO, angle: 50f32.to_radians(), penumbra: 0.0, distance: 0.0, decay: 0.0 };
        let mut s = scene(ground(), &[], light(spot, 1.0, Vec3::new(0.0, 5.0, 0.0)), top_camera());
        s.objects[0].cast_shadow = true;
        s.lights[0].shadow.bias = bias; // positive: the receiver moves away from the light
        lit_fraction(&s)
    };
    let small = lit_with_bias(5e-5);
    let large = lit_with_bias(1e-3);
    eprintln!("lit fraction: bias 5e-5 -> {small:.4}, 1e-3 -> {large:.4}");
    assert!(small >= 0.99, "bias 5e-5 already self-shadows: lit {small}");
    assert!(large <= 0.05, "bias 1e-3 does not self-shadow: lit {large}");
}

#[test]
fn alpha_tested_casters_cast_cut_out_shadows() {
    // A 2x2 quad at height 1 whose map is transparent on its left half (u < 0.5)
    // and opaque on its right, alpha-tested (glTF MASK / three.js alphaTest).
    // The light leans 1.5 units in x per unit of height, so the two halves'
    // shadows land beside the quad: x in [-2.5, -1.5] (left half: must be lit)
    // and [-1.5, -0.5] (right half: shadowed; partly hidden under the quad).
    use chiaro::texture::{ColorSpace, MagFilter, MinFilter, Sampler, Texture, TextureMap};
    let to_light = Vec3::new(1.5, 1.0, 0.0).normalize();
    let sun = light(LightKind::Directional { target: Vec3::ZERO }, 1.0, to_light * 20.0);
    let mut s = scene(ground(), &[], sun, top_camera());
    let rgba = [255, 255, 255, 0, 255, 255, 255, 255];
    let texture = Arc::new(Texture::from_rgba8(2, 1, &rgba, ColorSpace::Srgb).unwrap());
    let sampler = Sampler { mag_filter: MagFilter::Nearest, min_filter: MinFilter::Nearest, ..Sampler::default() };
    let map = TextureMap { texture, sampler, transform: Default::default(), channel: 0 };
    let cutout = chiaro::Material {
        alpha_mode: chiaro::scene::AlphaMode::Mask { cutoff: 0.5 },
        map: Some(map),
        ..material(MaterialKind::Basic, Vec3::ONE, Side::Double)
    };
    let m = add_material(&mut s, cutout);
    let q = add_object(&mut s, quad(Vec3::new(0.0, 1.0, 0.0), Vec3::X, Vec3::NEG_Z, 1.0), m, Transform::default());
    s.objects[q].cast_shadow = true;
    let frame = render(&s, 2);
    let shadow = frame.shadow.as_ref().unwrap();
    // World x on the z = 0 row of the top view (±4 units across SIZE pixels).
    let at = |x: f32| {
        let px = ((x / 4.0 * 0.5 + 0.5) * SIZE as f32) as u32;
        shadow[((SIZE / 2) * SIZE + px) as usize]
    };
    for x in [-2.3, -2.0, -1.7] {
        assert!(at(x) > 0.99, "x = {x}: the transparent half cast a shadow ({})", at(x));
    }
    for x in [-1.35, -1.2] {
        assert!(at(x) < 0.01, "x = {x}: the opaque half cast none ({})", at(x));
    }
}

/// Per pixel of an orthographic camera, the unit facet normal (f64) of the
/// mesh triangle its centre ray hits first, by brute-force ray casting.
fn facet_normals(camera: &Camera, width: u32, height: u32, mesh: &Mesh) -> Vec<Option<DVec3>> {
    let Projection::Orthographic { left, right, top, bottom } = camera.projection else { unreachable!() };
    let (cr, cu, cf) = camera_frame(camera);
    let tris: Vec<[DVec3; 3]> =
        mesh.indices.chunks_exact(3).map(|t| [0, 1, 2].map(|k| mesh.positions[t[k] as usize].as_dvec3())).collect();
    let mut out = Vec::with_capacity((width * height) as usize);
    for y in 0..height {
        for x in 0..width {
            let sx = left as f64 + (x as f64 + 0.5) / width as f64 * (right - left) as f64;
            let sy = top as f64 - (y as f64 + 0.5) / height as f64 * (top - bottom) as f64;
            let o = camera.position.as_dvec3() + cr * sx + cu * sy;
            let mut best = (f64::INFINITY, None);
            for [a, b, c] in &tris {
                // Möller–Trumbore, both faces.
                let (e1, e2) = (*b - *a, *c - *a);
                let pv = cf.cross(e2);
                let det = e1.dot(pv);
                if det.abs() < 1e-12 {
                    continue;
                }
                let tv = o - *a;
                let u = tv.dot(pv) / det;
                let qv = tv.cross(e1);
                let v = cf.dot(qv) / det;
                let t = e2.dot(qv) / det;
                if u < 0.0 || v < 0.0 || u + v > 1.0 || t <= 0.0 {
                    continue;
                }
                if t < best.0 {
                    best = (t, Some(e1.cross(e2).normalize()));
                }
            }
            out.push(best.1);
        }
    }
    out
}

#[test]
fn no_shadow_terminator_streaks_on_a_coarse_sphere_under_any_filter() {
    // A 16x8 sphere lit 4°, 8° and 12° above the horizon. Shading uses its
    // smooth normals, and the smooth sphere they describe is lit exactly where
    // n·l > 0 (a convex body cannot shadow where it faces the light). So every
    // pixel whose shading normal has n·l > 0.03 must be lit, and its colour must
    // equal the colour with shadows off. Looked up on its flat facets, the
    // facets that face away near the terminator came out shadowed in streaks.
    // Independently, a pixel on a facet that faces the light (geometric
    // n·l > 0.03, by ray casting the mesh) is lit for the facets themselves.
    let sphere = chiaro::primitives::SphereGeometry {
        radius: 1.0,
        width_segments: 16,
        height_segments: 8,
        ..Default::default()
    };
    let mesh = sphere.mesh();
    let camera = ortho(Vec3::new(0.0, 0.6, 5.0), Vec3::ZERO, Vec3::Y, 1.3);
    let facets = facet_normals(&camera, 160, 160, &mesh);
    let margin = 0.03;
    for elevation in [4f32, 8.0, 12.0] {
        let t = elevation.to_radians();
        let to_light = Vec3::new(t.cos() * 0.8, t.sin(), t.cos() * 0.6).normalize();
        let l = to_light.as_dvec3();
        for kind in ShadowType::ALL {
            let mut s = empty_scene(160, 160, camera);
            s.renderer.shadow_map.enabled = true;
            s.renderer.shadow_map.kind = kind;
            let m = add_material(&mut s, material(MaterialKind::Lambert, Vec3::ONE, Side::Front));
            let o = add_object(&mut s, mesh.clone(), m, Transform::default());
            s.objects[o].cast_shadow = true;
            s.objects[o].receive_shadow = true;
            let mut light = light(LightKind::Directional { target: Vec3::ZERO }, 1.0, to_light * 10.0);
            light.cast_shadow = true;
            light.shadow.camera =
                chiaro::ShadowFrustum { left: -2.0, right: 2.0, top: 2.0, bottom: -2.0, near: 0.5, far: 20.0 };
            light.shadow.map_size = 512;
            s.lights.push(light);
            let passes = PassSet { shadow: true, normal: true, ..Default::default() };
            let renderer = chiaro::Renderer::builder().threads(2).build().unwrap();
            let frame = renderer.render(&s, &s.camera, passes).unwrap();
            s.renderer.shadow_map.enabled = false;
            let unshadowed = renderer.render(&s, &s.camera, PassSet::default()).unwrap();
            let (shadow, normal) = (frame.shadow.as_ref().unwrap(), frame.normal.as_ref().unwrap());
            let smooth_lit: Vec<usize> =
                (0..normal.len()).filter(|&i| facets[i].is_some() && normal[i].as_dvec3().dot(l) > margin).collect();
            assert!(smooth_lit.len() > 8000, "{}", smooth_lit.len());
            let streaks = smooth_lit.iter().filter(|&&i| shadow[i] < 0.99).count();
            let darker = smooth_lit.iter().filter(|&&i| frame.color[i].x < unshadowed.color[i].x - 1e-6).count();
            let facet_lit: Vec<usize> = (0..facets.len())
                .filter(|&i| facets[i].is_some_and(|g| g.dot(l) > margin) && normal[i].as_dvec3().dot(l) > 0.0)
                .collect();
            let facet_shadowed = facet_lit.iter().filter(|&&i| shadow[i] < 0.99).count();
            eprintln!(
                "{} at {elevation}°: {streaks} of {} smooth-lit pixels shadowed, {darker} darker; \
                 {facet_shadowed} of {} facet-lit",
                kind.name(),
                smooth_lit.len(),
                facet_lit.len()
            );
            assert_eq!(streaks, 0, "{} at {elevation}°: {streaks} light-facing pixels shadowed", kind.name());
            assert_eq!(darker, 0, "{} at {elevation}°: {darker} light-facing pixels darkened", kind.name());
            assert_eq!(facet_shadowed, 0, "{} at {elevation}°: {facet_shadowed} lit facets shadowed", kind.name());
        }
    }
}

#[test]
fn vsm_penumbra_widens_with_its_blur_radius_as_three_js_blurs() {
    // three.js blurs VSM moments over ±radius texels with blur_samples equal
    // taps per axis (vsm.glsl). At a straight edge of a flat caster over a flat
    // receiver, a fraction f = 1/2 − x/2r of the box is caster (x texels from
    // the edge) and Chebyshev's bound is exactly p = 1 − f; three.js's
    // light-bleeding cut (p − 0.3)/0.65 then rises from 10% at x = −0.27 r to
    // 90% at x = 0.77 r: a 10–90% width of 1.04 r texels. PCF's disk of radius
    // 1 texel stays near its own width, so at radius 4 VSM is visibly softer.
    let pcf = rise_texels(&columns(&edge_shadow(ShadowType::Pcf, 0.5, 1.0, 8)));
    let mut widths = Vec::new();
    for radius in [2.0f32, 4.0, 8.0] {
        let w = rise_texels(&columns(&edge_shadow(ShadowType::Vsm, 0.5, radius, 17)));
        let expected = 1.04 * radius as f64;
        eprintln!("vsm radius {radius}: 10-90% width {w:.2} texels (analytic {expected:.2}); pcf radius 1: {pcf:.2}");
        assert!(
            (w - expected).abs() <= 0.12 * expected + 0.4,
            "radius {radius}: {w:.2} texels, expected {expected:.2}"
        );
        widths.push(w);
    }
    assert!(widths[1] - pcf >= 2.0, "vsm radius 4 ({:.2}) is not wider than pcf ({pcf:.2})", widths[1]);
    // The default blur (radius 1, 8 taps) is still three.js's: about one texel.
    let default = rise_texels(&columns(&edge_shadow(ShadowType::Vsm, 0.5, 1.0, 8)));
    assert!((default - 1.04).abs() < 0.6, "default vsm width {default:.2}");
}

/// Grain in a penumbra along a straight edge: the RMS difference between
/// vertically adjacent pixels (along the edge, where a noise-free filter is
/// constant), over the columns whose mean lies in (0.1, 0.9).
fn penumbra_grain(shadow: &[f32]) -> (f64, usize) {
    let p = columns(shadow);
    let cols: Vec<u32> = (0..SIZE).filter(|&x| p[x as usize] > 0.1 && p[x as usize] < 0.9).collect();
    let mut sum = 0.0;
    let mut n = 0;
    for &x in &cols {
        for y in 0..SIZE - 1 {
            let d = shadow[((y + 1) * SIZE + x) as usize] as f64 - shadow[(y * SIZE + x) as usize] as f64;
            sum += d * d;
            n += 1;
        }
    }
    ((sum / n as f64).sqrt(), cols.len())
}

#[test]
fn pcss_penumbra_is_smooth_along_a_straight_edge() {
    // The caster 2 units up and a light 0.1 wide (tangent): an analytic
    // penumbra 0.2 units (10 texels, 26 pixels) wide, constant along the edge.
    // 16 Vogel taps rotated per pixel gave grain of RMS 0.045 between
    // neighbours; the profile must also still rise smoothly and monotonically.
    // The edge along the map's texel rows, and across them at 30° (where the
    // map's own staircase is all a filter has to smooth).
    for degrees in [0.0, 30.0] {
        let shadow = edge_shadow_turned(ShadowType::Pcss, 2.0, 1.0, 8, degrees);
        let (grain, columns_in) = penumbra_grain(&shadow);
        let width = rise_texels(&columns(&shadow));
        eprintln!(
            "pcss, edge at {degrees}°: grain {grain:.4} over {columns_in} penumbra columns, 10-90% width {width:.2} texels"
        );
        assert!(columns_in >= 15, "penumbra only {columns_in} columns wide");
        assert!(grain < 0.01, "edge at {degrees}°: grain {grain:.4}");
        // A disk of radius R = 5 texels over a straight edge covers it from 10% to
        // 90% between x = ∓0.685 R (the disk's area CDF): 6.85 texels.
        assert!((width - 6.85).abs() < 1.0, "edge at {degrees}°: width {width:.2}");
        let p = columns(&shadow);
        for w in p.windows(2) {
            assert!(w[1] >= w[0] - 1e-3, "edge at {degrees}°: profile not monotonic: {w:?}");
        }
    }
}
