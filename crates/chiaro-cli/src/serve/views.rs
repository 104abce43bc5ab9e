//! The page's views of a render, as PNG (the CLI's encoders, so bytes match
//! `chiaro render`), the passes as .npy, and the values under one pixel.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use chiaro::Frame;
use chiaro::shadow::camera::ShadowView;
use chiaro_io::image::{Pass, PassData, PassKind, write_pass, write_png_rgb8};
use glam::{Vec2, Vec3};
use serde_json::json;

use super::http_error::HttpError;
use super::render_worker::Rendered;

/// A folder of its own for the encoders' files, removed with the server.
pub struct Scratch {
    dir: PathBuf,
    next: AtomicU64,
}

impl Scratch {
    pub fn new() -> std::io::Result<Scratch> {
        static SERVERS: AtomicU64 = AtomicU64::new(0);
        let n = SERVERS.fetch_add(1, Ordering::Relaxed);
        let dir = std::env::temp_dir().join(format!("chiaro-serve-{}-{n}", std::process::id()));
        std::fs::create_dir_all(&dir)?;
        Ok(Scratch { dir, next: AtomicU64::new(0) })
    }

    /// The bytes `write` puts in a file named `*.ext` (the CLI's writers take paths).
    fn encode(
        &self,
        ext: &str,
        write: impl FnOnce(&Path) -> Result<(), chiaro_io::image::ImageError>,
    ) -> Result<Vec<u8>, HttpError> {
        let path = self.dir.join(format!("{}.{ext}", self.next.fetch_add(1, Ordering::Relaxed)));
        let result = write(&path).map_err(|e| HttpError::new(500, e.to_string())).and_then(|()| {
            std::fs::read(&path).map_err(|e| HttpError::new(500, format!("reading back {}: {e}", path.display())))
        });
        let _ = std::fs::remove_file(&path);
        result
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// The views the page offers (`view` of `/api/view/VIEW.png`).
pub const VIEWS: [&str; 9] =
    ["color", "uv", "depth", "normal", "object_id", "shadow", "light_depth", "depth_mismatch", "difference"];

/// A frame pass as `chiaro render --aov` writes it (the job engine's own functions).
fn frame_pass(frame: &Frame, kind: PassKind, light: usize) -> Result<Pass, HttpError> {
    match kind {
        PassKind::Shadow => unreachable!("shadow_pass"),
        PassKind::LightDepth => match frame.light_depth.get(light) {
            Some(None) => Err(HttpError::new(409, "no light depth map: renderer.shadow_map.enabled is off")),
            None => Err(no_light(frame, light)),
            Some(Some(_)) => {
                chiaro_io::job::light_depth_pass(frame, light).map_err(|e| HttpError::new(500, e.to_string()))
            }
        },
        kind => Ok(chiaro_io::job::frame_pass(frame, kind)),
    }
}

fn no_light(frame: &Frame, light: usize) -> HttpError {
    HttpError::new(409, format!("light {light}: the scene has {} shadow-casting light(s)", frame.shadow_channels))
}

/// Light K's lit values (1 lit, 0 shadowed) per pixel.
fn shadow_pass(r: &Rendered, light: usize) -> Result<Pass, HttpError> {
    let f = &r.frame;
    let c = f.shadow_channels;
    if light >= c {
        return Err(no_light(f, light));
    }
    let all = r.shadow_pass().map_err(|e| HttpError::new(500, e))?;
    let data = all.iter().skip(light).step_by(c).copied().collect();
    Ok(Pass { kind: PassKind::Shadow, width: f.width, height: f.height, data: PassData::F32 { channels: 1, data } })
}

/// The PNG of one view of a render; `light` is the K of the light views.
pub fn view_png(r: &Rendered, view: &str, light: usize, scratch: &Scratch) -> Result<Vec<u8>, HttpError> {
    let f = &r.frame;
    let kind = match view {
        "color" => return scratch.encode("png", |p| write_png_rgb8(p, f.width, f.height, &f.srgb8())),
        "difference" => {
            let (rgb, _) = difference(r)?;
            return scratch.encode("png", |p| write_png_rgb8(p, f.width, f.height, &rgb));
        }
        "depth_mismatch" => {
            let rgb = depth_mismatch(r, light)?;
            return scratch.encode("png", |p| write_png_rgb8(p, f.width, f.height, &rgb));
        }
        "uv" => PassKind::Uv,
        "depth" => PassKind::Depth,
        "normal" => PassKind::Normal,
        "object_id" => PassKind::ObjectId,
        "shadow" => {
            let pass = shadow_pass(r, light)?;
            return scratch.encode("png", |p| write_pass(p, &pass));
        }
        "light_depth" => PassKind::LightDepth,
        _ => return Err(HttpError::not_found(format!("no view '{view}'; views: {}", VIEWS.join(", ")))),
    };
    let pass = frame_pass(f, kind, light)?;
    scratch.encode("png", |p| write_pass(p, &pass))
}

/// A pass's raw values as .npy (`--aov NAME=x.npy`): color, depth, uv,
/// normal, object_id, shadow (every light), light_depth.K.
pub fn pass_npy(r: &Rendered, name: &str, scratch: &Scratch) -> Result<Vec<u8>, HttpError> {
    let f = &r.frame;
    let pass = match name {
        "color" => frame_pass(f, PassKind::Color, 0)?,
        "depth" => frame_pass(f, PassKind::Depth, 0)?,
        "uv" => frame_pass(f, PassKind::Uv, 0)?,
        "normal" => frame_pass(f, PassKind::Normal, 0)?,
        "object_id" => frame_pass(f, PassKind::ObjectId, 0)?,
        "shadow" if f.shadow_channels > 0 => Pass {
            kind: PassKind::Shadow,
            width: f.width,
            height: f.height,
            data: PassData::F32 {
                channels: f.shadow_channels,
                data: r.shadow_pass().map_err(|e| HttpError::new(500, e))?.to_vec(),
            },
        },
        _ => match name.strip_prefix("light_depth.").map(str::parse::<usize>) {
            Some(Ok(k)) => frame_pass(f, PassKind::LightDepth, k)?,
            _ => return Err(HttpError::not_found(format!("no pass '{name}' in this render"))),
        },
    };
    scratch.encode("npy", |p| write_pass(p, &pass))
}

/// |A − B| of the two settings' 8-bit colour, times 4 so small changes show,
/// and the number of pixels that differ at all.
pub fn difference(r: &Rendered) -> Result<(Vec<u8>, usize), HttpError> {
    let b = r.compare.as_ref().ok_or_else(|| HttpError::bad_request("the difference view needs `compare` edits"))?;
    let (a, b) = (r.frame.srgb8(), b.srgb8());
    if a.len() != b.len() {
        return Err(HttpError::bad_request("the compared settings must keep the image size"));
    }
    let rgb: Vec<u8> = a.iter().zip(b.iter()).map(|(&x, &y)| x.abs_diff(y).saturating_mul(4)).collect();
    let differing = a.chunks_exact(3).zip(b.chunks_exact(3)).filter(|(x, y)| x != y).count();
    Ok((rgb, differing))
}

/// The world point a pixel sees: the ray through its centre at the depth pass's distance.
fn world_point(r: &Rendered, x: u32, y: u32, depth: f32) -> Vec3 {
    let (w, h) = (r.frame.width, r.frame.height);
    let camera = &r.scene.camera;
    let inverse = camera.projection_matrix(w, h).inverse();
    let ndc = Vec2::new((x as f32 + 0.5) / w as f32 * 2.0 - 1.0, 1.0 - (y as f32 + 0.5) / h as f32 * 2.0);
    let near = inverse.project_point3(ndc.extend(-1.0));
    let far = inverse.project_point3(ndc.extend(1.0));
    // View space looks down −Z: the depth pass is −z.
    let t = (depth + near.z) / (near.z - far.z);
    camera.view_matrix().inverse().transform_point3(near + (far - near) * t)
}

/// For shadow-casting light K: the point's depth in the light's view, the
/// depth the map stores at its texel (nearest, no filter, no bias), and the texel.
pub struct LightSample {
    pub depth: f32,
    pub stored: Option<f32>,
    pub texel: (f32, f32),
    /// World size of one texel there, the scale of the mismatch view.
    pub texel_world: f32,
}

fn light_sample(r: &Rendered, k: usize, p: Vec3) -> Option<LightSample> {
    let set = r.shadows();
    let maps = set.direct.get(*set.channels.get(k)?)?.as_ref()?;
    let face = if maps.is_cube() { ShadowView::cube_face(p - maps.position) } else { 0 };
    let view = &maps.views[face];
    let (tx, ty, depth) = view.to_texel(view.to_view(p));
    let size = view.size as f32;
    let inside = (0.0..size).contains(&tx) && (0.0..size).contains(&ty) && depth >= view.near && depth <= view.far;
    let stored = inside.then(|| maps.maps[face].texel(tx.floor() as i32, ty.floor() as i32));
    Some(LightSample { depth, stored, texel: (tx, ty), texel_world: view.texel_world(depth) })
}

/// Light K's depth of each pixel against its map's: grey where the map
/// stores nothing or the point is outside it, white where they agree within
/// a texel's size (the surface is what the light sees), red where the point
/// is behind the stored depth (in shadow), blue in front; stronger with the gap.
fn depth_mismatch(r: &Rendered, k: usize) -> Result<Vec<u8>, HttpError> {
    let f = &r.frame;
    if !r.scene.renderer.shadow_map.enabled {
        return Err(HttpError::new(409, "no light depth map: renderer.shadow_map.enabled is off"));
    }
    if k >= f.shadow_channels {
        return Err(no_light(f, k));
    }
    let depth = f.depth.as_deref().unwrap_or_default();
    let mut rgb = vec![0u8; (f.width * f.height * 3) as usize];
    for y in 0..f.height {
        for x in 0..f.width {
            let i = (y * f.width + x) as usize;
            let d = depth[i];
            let c = if !d.is_finite() {
                [0, 0, 0]
            } else {
                match light_sample(r, k, world_point(r, x, y, d)) {
                    Some(LightSample { depth, stored: Some(s), texel_world, .. }) if s.is_finite() => {
                        let gap = ((depth - s) / (4.0 * texel_world.max(1e-6))).clamp(-1.0, 1.0);
                        let fade = (255.0 * (1.0 - gap.abs())) as u8;
                        if gap >= 0.0 { [255, fade, fade] } else { [fade, fade, 255] }
                    }
                    _ => [96, 96, 96],
                }
            };
            rgb[i * 3..i * 3 + 3].copy_from_slice(&c);
        }
    }
    Ok(rgb)
}

fn finite(x: f32) -> serde_json::Value {
    if x.is_finite() { json!(x) } else { serde_json::Value::Null }
}

/// The values under pixel (x, y): colour, uv, depth, normal, object, and per
/// shadow-casting light the lit value, the point's light-space depth and the stored depth.
pub fn pixel(r: &Rendered, x: u32, y: u32) -> Result<serde_json::Value, HttpError> {
    let f = &r.frame;
    if x >= f.width || y >= f.height {
        return Err(HttpError::bad_request(format!("pixel ({x}, {y}) is outside the {}x{} image", f.width, f.height)));
    }
    let i = (y * f.width + x) as usize;
    let rgb = f.srgb8();
    let depth = f.depth.as_ref().map_or(f32::INFINITY, |d| d[i]);
    let uv = f.uv.as_ref().map(|u| u[i]).unwrap_or(Vec2::NAN);
    let normal = f.normal.as_ref().map(|n| n[i]).unwrap_or(Vec3::NAN);
    let id = f.object_id.as_ref().map_or(u32::MAX, |o| o[i]);
    let object = r.scene.objects.get(id as usize).map(|o| o.name.clone());
    let shadow = if f.shadow_channels > 0 { r.shadow_pass().map_err(|e| HttpError::new(500, e))? } else { &[] };
    let lights: Vec<_> = (0..f.shadow_channels)
        .map(|k| {
            let lit = shadow.get(i * f.shadow_channels + k).copied().unwrap_or(1.0);
            let sample = depth.is_finite().then(|| light_sample(r, k, world_point(r, x, y, depth))).flatten();
            json!({
                "k": k,
                "lit": lit,
                "light_depth": sample.as_ref().map(|s| finite(s.depth)),
                // false: outside the light's map (lit by definition); null stored depth inside: no caster there.
                "in_map": sample.as_ref().is_some_and(|s| s.stored.is_some()),
                "stored_depth": sample.as_ref().and_then(|s| s.stored).map(finite),
                "mismatch": sample.as_ref().and_then(|s| Some(finite(s.depth - s.stored?))),
                "texel": sample.as_ref().map(|s| [s.texel.0, s.texel.1]),
            })
        })
        .collect();
    Ok(json!({
        "generation": r.generation,
        "x": x, "y": y,
        "color": [rgb[i * 3], rgb[i * 3 + 1], rgb[i * 3 + 2]],
        "depth": finite(depth),
        "uv": if uv.is_nan() { serde_json::Value::Null } else { json!([uv.x, uv.y]) },
        "normal": if normal.is_nan() { serde_json::Value::Null } else { json!(normal.to_array()) },
        "object_id": if id == u32::MAX { serde_json::Value::Null } else { json!(id) },
        "object": object,
        "lights": lights,
    }))
}
