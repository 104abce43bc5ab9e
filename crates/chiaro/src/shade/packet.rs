//! The packet shader: the shade stage in SIMD packets from the visibility buffer.
//!
//! Per tile, every distinct (triangle, pixel) pair of the visibility buffer is
//! an item; items are grouped by triangle (a counting sort on the tile's bin
//! list), and each triangle's items are shaded N at a time in structure-of-
//! arrays lanes with a mask for the last, partial packet. Everything constant
//! over a triangle is hoisted out of the lane loop ([`Uniforms`]): its
//! interpolation planes in f32 relative to the tile, its vertex attributes,
//! material, face flip, geometric normal (the shadow receiver plane), the uv
//! transforms. The kernel's feature branches (map, normal map, lights,
//! shadows) are decided once per triangle, as llvmpipe compiles one shader per
//! state and ispc separates uniform from varying values.
//!
//! Normal and bump maps perturb the normal in lane form ([`Detail`]; bump
//! maps through the packet height gradient, `texture::gradient_simd`, and
//! [`bump::perturb_packet`]). The plain standard material (bump-mapped or
//! not) is shaded in the same packets by [`super::standard_simd`]. Materials
//! the packet kernel does not cover (the physical material's layers) are
//! shaded by the scalar reference ([`ShadeContext::shade`]) item by item, and
//! PCSS and VSM (with moments) shadow lookups lane by lane: those give the
//! same bits on every path by construction. Results are resolved per pixel in the
//! scalar `shade_tile`'s order, so MSAA weights and passes are unchanged.

// Lane loops index several parallel arrays by lane on purpose.
#![allow(clippy::needless_range_loop)]

use glam::{Mat3, Vec2, Vec3, Vec4};

use super::lights::DirectLight;
use super::normal_map::NormalMapType;
use super::standard_simd::{self, Point, StandardUniforms};
use super::{Fragment, PassSet, ShadeContext, TileOutput, bump};
use crate::raster::{NO_TRIANGLE, VisBuffer, sample_offsets};
use crate::scene::{Material, MaterialKind};
use crate::shadow::lookup_simd::packet_filter;
use crate::shadow::terminator::{SmoothPacket, SmoothTriangle};
use crate::simd::Isa;
use crate::simd::math::pow;
use crate::simd::vector::{F, I, M, V3};
use crate::tangent::TangentSource;
use crate::texture::BumpFilter;
use crate::texture::sample_simd::{PacketMap, UvPacket};

/// Shades and resolves a rasterized tile with the packet kernels of `isa`;
/// `list` is the tile's bin list (ascending triangle ids). Same result as
/// [`super::shade_tile`] up to the vector maths' rounding, and the same
/// bytes on every ISA and packet width. Writes the tile into `out`.
#[allow(clippy::too_many_arguments)]
pub fn shade_tile_packets(
    ctx: &ShadeContext,
    vis: &VisBuffer,
    x0: u32,
    y0: u32,
    passes: PassSet,
    list: &[u32],
    isa: Isa,
    out: &mut TileOutput,
) {
    match isa {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `Isa::Avx2` / `Isa::Avx512` are only produced by
        // `SimdPath::resolve`, which checks the CPU supports them.
        Isa::Avx2 => unsafe { tile_avx2(ctx, vis, x0, y0, passes, list, out) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: as above.
        Isa::Avx512 => unsafe { tile_avx512(ctx, vis, x0, y0, passes, list, out) },
        _ => shade_tile_lanes::<4>(ctx, vis, x0, y0, passes, list, out),
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt")]
unsafe fn tile_avx2(
    ctx: &ShadeContext,
    vis: &VisBuffer,
    x0: u32,
    y0: u32,
    passes: PassSet,
    list: &[u32],
    out: &mut TileOutput,
) {
    shade_tile_lanes::<8>(ctx, vis, x0, y0, passes, list, out)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx2,fma,bmi1,bmi2,lzcnt,popcnt")]
unsafe fn tile_avx512(
    ctx: &ShadeContext,
    vis: &VisBuffer,
    x0: u32,
    y0: u32,
    passes: PassSet,
    list: &[u32],
    out: &mut TileOutput,
) {
    shade_tile_lanes::<16>(ctx, vis, x0, y0, passes, list, out)
}

/// One (triangle, pixel) pair: the triangle's covered samples in that pixel
/// and the sum of their offsets (1/16 px), for centroid shading.
#[derive(Clone, Copy, Debug)]
struct Item {
    tri: u32,
    x: u16,
    y: u16,
    covered: u16,
    sum: (i16, i16),
}

impl Item {
    /// The shading point in pixel space, exactly as the scalar `shade_tile` computes it.
    #[inline]
    fn point(&self, samples: u32, x0: u32, y0: u32) -> (f64, f64) {
        let px = (x0 + self.x as u32) as f64 + 0.5;
        let py = (y0 + self.y as u32) as f64 + 0.5;
        if self.covered as u32 == samples {
            (px, py)
        } else {
            let n = self.covered as f64 * 16.0;
            (px + self.sum.0 as f64 / n, py + self.sum.1 as f64 / n)
        }
    }

    /// The same point relative to the tile origin, in f32.
    #[inline]
    fn local(&self, samples: u32) -> (f32, f32) {
        let (x, y) = self.point(samples, 0, 0);
        (x as f32, y as f32)
    }
}

/// The per-item results the resolve needs.
#[derive(Clone, Copy, Debug)]
struct Shaded {
    albedo: Vec3,
    normal: Vec3,
    uv: Vec2,
    depth: f32,
}

impl From<Fragment> for Shaded {
    fn from(f: Fragment) -> Self {
        Shaded { albedo: f.albedo, normal: f.normal, uv: f.uv, depth: f.depth }
    }
}

/// Per-thread buffers reused from tile to tile.
#[derive(Default)]
struct Scratch {
    items: Vec<Item>,
    first: Vec<u32>,
    slot: Vec<u32>,
    counts: Vec<u32>,
    next: Vec<u32>,
    order: Vec<u32>,
    /// One-sample tiles: runs of one triangle along a row, as
    /// (slot, packed (y, x) of the first pixel, length).
    runs: Vec<[u32; 3]>,
    /// Attributes per item, only when a pass needs them.
    shaded: Vec<Shaded>,
    colors: Vec<Vec3>,
}

thread_local! {
    static SCRATCH: std::cell::RefCell<Scratch> = std::cell::RefCell::new(Scratch::default());
}

/// [`shade_tile_packets`] at a fixed packet width, compiled for whatever
/// target features the caller has.
#[inline(always)]
fn shade_tile_lanes<const N: usize>(
    ctx: &ShadeContext,
    vis: &VisBuffer,
    x0: u32,
    y0: u32,
    passes: PassSet,
    list: &[u32],
    out: &mut TileOutput,
) {
    // Taken out and put back rather than used inside `with`: a closure body
    // would be compiled without the caller's target features.
    let mut scratch = SCRATCH.with(|cell| cell.take());
    tile_with::<N>(ctx, vis, x0, y0, passes, list, &mut scratch, out);
    SCRATCH.with(|cell| cell.replace(scratch));
}

#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn tile_with<const N: usize>(
    ctx: &ShadeContext,
    vis: &VisBuffer,
    x0: u32,
    y0: u32,
    passes: PassSet,
    list: &[u32],
    scratch: &mut Scratch,
    out: &mut TileOutput,
) {
    if vis.samples == 1 {
        return tile_single::<N>(ctx, vis, x0, y0, passes, list, scratch, out);
    }
    let Scratch { items, first, slot, counts, next, order, shaded, colors, .. } = scratch;
    let pixels = (vis.width * vis.height) as usize;
    let samples = vis.samples as usize;
    let offsets = sample_offsets(vis.samples);
    let tile_width = vis.width as usize;
    let total = offsets.iter().fold((0i16, 0i16), |(a, b), &(x, y)| (a + x as i16, b + y as i16));
    // 1. Items per pixel, in sample order (as the scalar resolve visits them).
    items.clear();
    first.clear();
    for p in 0..pixels {
        first.push(items.len() as u32);
        let (x, y) = ((p % tile_width) as u16, (p / tile_width) as u16);
        let ids = &vis.id[p * samples..(p + 1) * samples];
        let id0 = ids[0];
        if ids.iter().all(|&id| id == id0) {
            items.push(Item { tri: id0, x, y, covered: samples as u16, sum: total });
            continue;
        }
        let start = items.len();
        for (s, &id) in ids.iter().enumerate() {
            let (ox, oy) = offsets[s];
            match items[start..].iter_mut().find(|d| d.tri == id) {
                Some(d) => {
                    d.covered += 1;
                    d.sum.0 += ox as i16;
                    d.sum.1 += oy as i16;
                }
                None => items.push(Item { tri: id, x, y, covered: 1, sum: (ox as i16, oy as i16) }),
            }
        }
    }
    first.push(items.len() as u32);

    // 2. Group items by triangle: counting sort on the position in the bin list.
    let (background_slot, unlisted_slot, slots) = count_slots(list, items.iter().map(|it| it.tri), slot, counts);
    order.clear();
    order.resize(items.len(), 0);
    next.clear();
    next.extend_from_slice(counts);
    for (i, &s) in slot.iter().enumerate() {
        order[next[s as usize] as usize] = i as u32;
        next[s as usize] += 1;
    }

    // 3. Shade each triangle's items in packets.
    let empty = Shaded { albedo: Vec3::ZERO, normal: Vec3::NAN, uv: Vec2::NAN, depth: f32::INFINITY };
    // Colour for every item; the other attributes only when a pass reads them
    // (48 bytes an item otherwise written and read for nothing).
    let attrs = passes.albedo || passes.depth || passes.uv || passes.normal;
    colors.clear();
    colors.resize(items.len(), Vec3::ZERO);
    shaded.clear();
    if attrs {
        shaded.resize(items.len(), empty);
    }
    let constant_background = ctx.environment.is_none() || ctx.background_rays.is_none();
    for s in 0..slots {
        let group = &order[counts[s] as usize..counts[s + 1] as usize];
        if group.is_empty() {
            continue;
        }
        if s == background_slot {
            for &i in group {
                let it = &items[i as usize];
                colors[i as usize] = if constant_background {
                    ctx.background
                } else {
                    let (px, py) = it.point(vis.samples, x0, y0);
                    ctx.background_at(px, py)
                };
            }
            continue;
        }
        let tri = items[group[0] as usize].tri;
        let uniforms = if s == unlisted_slot { None } else { Uniforms::new(ctx, tri, x0, y0) };
        let Some(u) = uniforms else {
            for &i in group {
                let it = &items[i as usize];
                let (px, py) = it.point(vis.samples, x0, y0);
                let f = ctx.shade(it.tri, px, py);
                colors[i as usize] = f.color;
                if attrs {
                    shaded[i as usize] = f.into();
                }
            }
            continue;
        };
        for chunk in group.chunks(N) {
            let mask = M::<N>::first(chunk.len());
            let mut lx = [0.5f32; N];
            let mut ly = [0.5f32; N];
            for (k, &i) in chunk.iter().enumerate() {
                (lx[k], ly[k]) = items[i as usize].local(vis.samples);
            }
            let out = shade_packet::<N>(ctx, &u, F(lx), F(ly), (x0, y0), mask);
            for (k, &i) in chunk.iter().enumerate() {
                colors[i as usize] = out.color.lane(k);
                if !attrs {
                    continue;
                }
                shaded[i as usize] = Shaded {
                    albedo: out.albedo.lane(k),
                    normal: out.normal.lane(k),
                    uv: Vec2::new(out.u.0[k], out.v.0[k]),
                    depth: out.depth.0[k],
                };
            }
        }
    }

    // 4. Resolve, in the scalar shade_tile's order and arithmetic, straight
    // into the frame's images.
    let inv_samples = 1.0 / vis.samples as f32;
    let mut next_xy = (0usize, 0usize);
    for p in 0..pixels {
        // (x, y) of pixel p, stepped rather than divided.
        let (x, y) = next_xy;
        next_xy = if x + 1 == tile_width { (0, y + 1) } else { (x + 1, y) };
        let range = first[p] as usize..first[p + 1] as usize;
        let mut color = Vec3::ZERO;
        let mut albedo = Vec3::ZERO;
        let mut background = 0.0;
        let mut dominant: Option<(u16, usize)> = None;
        for i in range {
            let it = &items[i];
            let weight = it.covered as f32 * inv_samples;
            color += colors[i] * weight;
            if it.tri == NO_TRIANGLE {
                background += weight;
                continue;
            }
            if attrs {
                albedo += shaded[i].albedo * weight;
            }
            if dominant.is_none_or(|(c, _)| it.covered > c) {
                dominant = Some((it.covered, i));
            }
        }
        let f = if attrs { dominant.map(|(_, i)| &shaded[i]) } else { None };
        out.set_background_weight(x, y, background);
        out.put(
            (x, y),
            color,
            albedo,
            f.map_or(f32::INFINITY, |f| f.depth),
            f.map_or(Vec2::NAN, |f| f.uv),
            f.map_or(Vec3::NAN, |f| f.normal),
            match dominant {
                Some((_, i)) if passes.object_id => ctx.triangles[items[i].tri as usize].object,
                _ => u32::MAX,
            },
        );
        if passes.shadow {
            match dominant {
                Some((_, i)) => {
                    // At the pixel centre, as the scalar shade_tile.
                    let it = &items[i];
                    let (px, py) = ((x0 + it.x as u32) as f64 + 0.5, (y0 + it.y as u32) as f64 + 0.5);
                    ctx.shadow_values(it.tri, px, py, out.shadow(x, y));
                }
                None => out.shadow(x, y).fill(1.0),
            }
        }
    }
}

/// The counting sort's first half: `slot[i]` = the position in the tile's
/// bin list of entry i's triangle, with slot `list.len()` for background and
/// `list.len() + 1` for an id not in the list (none are expected; they are
/// shaded one by one); `counts[s]..counts[s + 1]` is slot s's range in the
/// sorted order. Returns (background slot, unlisted slot, slot count).
#[inline(always)]
fn count_slots(
    list: &[u32],
    tris: impl Iterator<Item = u32>,
    slot: &mut Vec<u32>,
    counts: &mut Vec<u32>,
) -> (usize, usize, usize) {
    let (background_slot, unlisted_slot) = (list.len(), list.len() + 1);
    let slots = list.len() + 2;
    slot.clear();
    counts.clear();
    counts.resize(slots + 1, 0);
    let mut last = (NO_TRIANGLE, background_slot as u32);
    for tri in tris {
        if tri != last.0 {
            let s = if tri == NO_TRIANGLE { background_slot } else { list.binary_search(&tri).unwrap_or(unlisted_slot) };
            last = (tri, s as u32);
        }
        slot.push(last.1);
        counts[last.1 as usize + 1] += 1;
    }
    for s in 0..slots {
        counts[s + 1] += counts[s];
    }
    (background_slot, unlisted_slot, slots)
}

/// [`tile_with`] for one sample per pixel, the common case: every pixel is
/// one item, so the per-pixel item list, its dedupe and the weighted resolve
/// are skipped. Pixels are grouped by triangle (the same counting sort), each
/// packet's points are the pixel centres, and results go straight into the
/// frame's images with the resolve's arithmetic (`0 + c·1`), so the bytes are
/// those of the general path.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn tile_single<const N: usize>(
    ctx: &ShadeContext,
    vis: &VisBuffer,
    x0: u32,
    y0: u32,
    passes: PassSet,
    list: &[u32],
    scratch: &mut Scratch,
    out: &mut TileOutput,
) {
    let Scratch { runs, counts, next, order, .. } = scratch;
    let tile_width = vis.width as usize;
    let pixels = tile_width * vis.height as usize;
    let ids = &vis.id[..pixels];
    // Group pixels by triangle (the counting sort of `tile_with`), sorting
    // packed (y, x): runs of one id along each row are counted and placed
    // whole (a per-pixel scatter was a tenth of the kernel), in the same
    // order as pixel by pixel.
    let (background_slot, unlisted_slot) = (list.len(), list.len() + 1);
    let slots = list.len() + 2;
    counts.clear();
    counts.resize(slots + 1, 0);
    runs.clear();
    let mut last = (NO_TRIANGLE, background_slot as u32);
    for (y, row) in ids.chunks_exact(tile_width).enumerate() {
        let mut x = 0;
        while x < row.len() {
            let tri = row[x];
            let mut end = x + 1;
            while end < row.len() && row[end] == tri {
                end += 1;
            }
            if tri != last.0 {
                let s = if tri == NO_TRIANGLE { background_slot } else { list.binary_search(&tri).unwrap_or(unlisted_slot) };
                last = (tri, s as u32);
            }
            runs.push([last.1, ((y as u32) << 16) | x as u32, (end - x) as u32]);
            counts[last.1 as usize + 1] += (end - x) as u32;
            x = end;
        }
    }
    for s in 0..slots {
        counts[s + 1] += counts[s];
    }
    order.clear();
    order.resize(pixels, 0);
    next.clear();
    next.extend_from_slice(counts);
    for &[s, packed, len] in runs.iter() {
        let at = next[s as usize] as usize;
        for (k, o) in order[at..at + len as usize].iter_mut().enumerate() {
            *o = packed + k as u32;
        }
        next[s as usize] += len;
    }
    let attrs = passes.albedo || passes.depth || passes.uv || passes.normal;
    let constant_background = ctx.environment.is_none() || ctx.background_rays.is_none();
    let xy = |packed: u32| ((packed & 0xffff) as usize, (packed >> 16) as usize);
    // The resolve of one item covering the whole pixel (weight 1).
    let resolved = |c: Vec3| Vec3::ZERO + c * 1.0;
    // One shaded pixel into the frame's images (inlined: a closure here was
    // called out of line, without the kernel's target features).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn put_shaded(
        ctx: &ShadeContext,
        passes: PassSet,
        (x0, y0): (u32, u32),
        out: &mut TileOutput,
        (x, y): (usize, usize),
        tri: u32,
        color: Vec3,
        f: &Shaded,
    ) {
        let resolved = |c: Vec3| Vec3::ZERO + c * 1.0;
        let id = if passes.object_id { ctx.triangles[tri as usize].object } else { u32::MAX };
        out.put((x, y), resolved(color), resolved(f.albedo), f.depth, f.uv, f.normal, id);
        if passes.shadow {
            let (px, py) = ((x0 as usize + x) as f64 + 0.5, (y0 as usize + y) as f64 + 0.5);
            ctx.shadow_values(tri, px, py, out.shadow(x, y));
        }
    }
    let empty = Shaded { albedo: Vec3::ZERO, normal: Vec3::NAN, uv: Vec2::NAN, depth: f32::INFINITY };
    for s in 0..slots {
        let group = &order[counts[s] as usize..counts[s + 1] as usize];
        if group.is_empty() {
            continue;
        }
        if s == background_slot {
            for &packed in group {
                let (x, y) = xy(packed);
                let color = if constant_background {
                    ctx.background
                } else {
                    ctx.background_at((x0 as usize + x) as f64 + 0.5, (y0 as usize + y) as f64 + 0.5)
                };
                out.put((x, y), resolved(color), Vec3::ZERO, f32::INFINITY, Vec2::NAN, Vec3::NAN, u32::MAX);
                // All background (surface pixels keep the frame's zeroed weight).
                out.set_background_weight(x, y, 1.0);
                if passes.shadow {
                    out.shadow(x, y).fill(1.0);
                }
            }
            continue;
        }
        let (fx, fy) = xy(group[0]);
        let tri = ids[fy * tile_width + fx];
        let uniforms = if s == unlisted_slot { None } else { Uniforms::new(ctx, tri, x0, y0) };
        let Some(u) = uniforms else {
            for &packed in group {
                let (x, y) = xy(packed);
                let tri = ids[y * tile_width + x];
                let f = ctx.shade(tri, (x0 as usize + x) as f64 + 0.5, (y0 as usize + y) as f64 + 0.5);
                let shaded = if attrs { Shaded::from(f) } else { empty };
                put_shaded(ctx, passes, (x0, y0), out, (x, y), tri, f.color, &shaded);
            }
            continue;
        };
        for chunk in group.chunks(N) {
            let mask = M::<N>::first(chunk.len());
            // Pixel centres from the packed (y, x) as vector operations: lanes
            // stored one by one and loaded as a vector stalled store forwarding
            // (10% of the kernel). Missing lanes are (0, 0): pixel centre 0.5.
            let mut packed = [0i32; N];
            if let Ok(full) = <&[u32; N]>::try_from(chunk) {
                for k in 0..N {
                    packed[k] = full[k] as i32;
                }
            } else {
                for (k, &p) in chunk.iter().enumerate() {
                    packed[k] = p as i32;
                }
            }
            let packed = I(packed);
            let lx = packed.and(I::splat(0xffff)).to_f32() + F::splat(0.5);
            let ly = packed.shift_right(16).to_f32() + F::splat(0.5);
            let r = shade_packet::<N>(ctx, &u, lx, ly, (x0, y0), mask);
            for (k, &packed) in chunk.iter().enumerate() {
                let shaded = if attrs {
                    Shaded {
                        albedo: r.albedo.lane(k),
                        normal: r.normal.lane(k),
                        uv: Vec2::new(r.u.0[k], r.v.0[k]),
                        depth: r.depth.0[k],
                    }
                } else {
                    empty
                };
                put_shaded(ctx, passes, (x0, y0), out, xy(packed), tri, r.color.lane(k), &shaded);
            }
        }
    }
}

/// How the packet kernel perturbs the normal.
#[derive(Clone, Copy, Debug)]
enum Detail<'a> {
    None,
    /// Tangent-space normal map; `mesh_tangents` when all three vertices have one.
    Tangent {
        map: PacketMap<'a>,
        mesh_tangents: Option<[Vec4; 3]>,
        scale: Vec2,
    },
    /// Object-space normal map with the object's normal matrix.
    Object {
        map: PacketMap<'a>,
        normal_matrix: Mat3,
    },
    /// Bump map (`detail::shading_normal`'s bump branch): the height's screen
    /// derivatives from its analytic gradient, Mikkelsen's perturbation.
    Bump {
        map: PacketMap<'a>,
        filter: BumpFilter,
        scale: f32,
    },
}

/// Everything constant over one triangle, hoisted out of the lane loop.
struct Uniforms<'a> {
    /// e_i = a[i]·lx + b[i]·ly + c[i] in tile-local pixels, scaled so S ≈ 1.
    a: [f32; 3],
    b: [f32; 3],
    c: [f32; 3],
    sx: f32,
    sy: f32,
    world: [Vec3; 3],
    normal: [Vec3; 3],
    uv: [Vec2; 3],
    color: Option<[Vec4; 3]>,
    material: &'a Material,
    map: Option<PacketMap<'a>>,
    emissive_map: Option<PacketMap<'a>>,
    detail: Detail<'a>,
    flip: bool,
    /// The triangle's unit geometric normal, when it receives shadows.
    receiver: Option<Vec3>,
    /// Its smooth surface for the lookups near the terminator (`shadow::terminator`).
    smooth: Option<SmoothTriangle>,
    phong: bool,
    lit: bool,
    /// The standard material's maps and factors (shade/standard_simd.rs).
    standard: Option<StandardUniforms<'a>>,
    /// The colour map and the normal map read the same texels
    /// ([`PacketMap::shares_footprint`]): sampled together.
    paired: bool,
}

impl<'a> Uniforms<'a> {
    /// The triangle's uniforms, or `None` when its material needs the scalar path.
    fn new(ctx: &ShadeContext<'a>, index: u32, x0: u32, y0: u32) -> Option<Uniforms<'a>> {
        let tri = &ctx.triangles[index as usize];
        let object = &ctx.objects[tri.object as usize];
        let material = &ctx.materials[object.material];
        // Maps on the second uv set are read by the scalar shader too (rare: glTF texCoord 1).
        if !ctx.vertices.uv1.is_empty() && super::reads_uv1(material) {
            return None;
        }
        // Standard materials with physical layers stay scalar (StandardUniforms::new).
        let standard = match material.kind {
            MaterialKind::Standard => Some(StandardUniforms::new(material)?),
            _ => None,
        };
        let vertices = tri.vertices.map(|v| v as usize);
        let vb = ctx.vertices;
        // Planes relative to the tile origin, normalised by S at the tile centre
        // (b_i = e_i / S does not change), then rounded to f32.
        let (ox, oy) = (x0 as f64, y0 as f64);
        let p = &tri.planes;
        let half = (crate::bin::TILE_SIZE / 2) as f64;
        let s_c: f64 = (0..3).map(|i| p[i][0] * (ox + half) + p[i][1] * (oy + half) + p[i][2]).sum();
        let k = if s_c.is_finite() && s_c != 0.0 { 1.0 / s_c.abs() } else { 1.0 };
        let a = [0, 1, 2].map(|i| (p[i][0] * k) as f32);
        let b = [0, 1, 2].map(|i| (p[i][1] * k) as f32);
        let c = [0, 1, 2].map(|i| ((p[i][0] * ox + p[i][1] * oy + p[i][2]) * k) as f32);
        let sx = ((p[0][0] + p[1][0] + p[2][0]) * k) as f32;
        let sy = ((p[0][1] + p[1][1] + p[2][1]) * k) as f32;
        if !(a.iter().chain(&b).chain(&c).all(|v| v.is_finite()) && sx.is_finite() && sy.is_finite()) {
            return None;
        }
        let detail = if let Some(map) = &material.normal_map {
            let map = PacketMap::new(map);
            match material.normal_map_type {
                NormalMapType::Object => Detail::Object {
                    map,
                    normal_matrix: Mat3::from_mat4(object.transform.matrix()).inverse().transpose(),
                },
                NormalMapType::Tangent => {
                    let t = vertices.map(|v| vb.tangent[v]);
                    let mesh_tangents =
                        (material.tangents != TangentSource::Derivative && t.iter().all(|t| t.w != 0.0)).then_some(t);
                    Detail::Tangent { map, mesh_tangents, scale: material.normal_scale }
                }
            }
        } else if let Some(map) = &material.bump_map {
            Detail::Bump { map: PacketMap::new(map), filter: material.bump_filter, scale: material.bump_scale }
        } else {
            Detail::None
        };
        let receives = object.receive_shadow && !ctx.shadows.channels.is_empty();
        let receiver = receives.then(|| super::geometric_normal(vb, vertices));
        let flip = super::flips_normal(material.side, tri.front_facing);
        // As ShadeContext::smooth_point: none for flat triangles or back-shaded faces.
        let smooth = match receiver {
            Some(g) if !flip => SmoothTriangle::new(vertices.map(|v| vb.world[v]), vertices.map(|v| vb.normal[v]), g),
            _ => None,
        };
        let map = material.map.as_ref().map(PacketMap::new);
        let paired = match (&map, &detail) {
            (Some(m), Detail::Tangent { map: d, .. } | Detail::Object { map: d, .. }) => m.shares_footprint(d),
            _ => false,
        };
        Some(Uniforms {
            a,
            b,
            c,
            sx,
            sy,
            world: vertices.map(|v| vb.world[v]),
            normal: vertices.map(|v| vb.normal[v]),
            uv: vertices.map(|v| vb.uv[v]),
            color: (!vb.color.is_empty()).then(|| vertices.map(|v| vb.color[v])),
            material,
            map,
            paired,
            emissive_map: material.emissive_map.as_ref().map(PacketMap::new),
            detail,
            flip,
            receiver,
            smooth,
            phong: material.kind == MaterialKind::Phong,
            lit: material.kind != MaterialKind::Basic,
            standard,
        })
    }
}

/// A packet's results.
struct Out<const N: usize> {
    color: V3<N>,
    albedo: V3<N>,
    normal: V3<N>,
    u: F<N>,
    v: F<N>,
    depth: F<N>,
}

#[inline(always)]
fn lerp3f<const N: usize>(w: &[F<N>; 3], v: [f32; 3]) -> F<N> {
    w[0] * v[0] + w[1] * v[1] + w[2] * v[2]
}

/// The kernel: one packet of one triangle's items at points (lx, ly)
/// relative to the tile origin `(x0, y0)`.
#[inline(always)]
fn shade_packet<const N: usize>(
    ctx: &ShadeContext,
    u: &Uniforms,
    lx: F<N>,
    ly: F<N>,
    (x0, y0): (u32, u32),
    mask: M<N>,
) -> Out<N> {
    // Barycentrics and exact derivatives (interpolate.rs), in f32.
    // Written out per vertex, not as array maps: a map's closure is compiled
    // out of line, without the kernel's target features.
    let edge = |i: usize| lx * u.a[i] + ly * u.b[i] + F::splat(u.c[i]);
    let e = [edge(0), edge(1), edge(2)];
    let s = e[0] + e[1] + e[2];
    let inv = F::ONE / s;
    let w = [e[0] * inv, e[1] * inv, e[2] * inv];
    let ddx = |i: usize| (F::splat(u.a[i]) - w[i] * u.sx) * inv;
    let ddy = |i: usize| (F::splat(u.b[i]) - w[i] * u.sy) * inv;
    let dx = [ddx(0), ddx(1), ddx(2)];
    let dy = [ddy(0), ddy(1), ddy(2)];
    let position = V3::lerp3(&w, u.world);
    let uvs_u = u.uv.map(|t| t.x);
    let uvs_v = u.uv.map(|t| t.y);
    let uv = UvPacket {
        u: lerp3f(&w, uvs_u),
        v: lerp3f(&w, uvs_v),
        dudx: lerp3f(&dx, uvs_u),
        dvdx: lerp3f(&dx, uvs_v),
        dudy: lerp3f(&dy, uvs_u),
        dvdy: lerp3f(&dy, uvs_v),
    };
    let mut normal = V3::lerp3(&w, u.normal).normalize_or_zero();
    let smooth = match (u.smooth, u.receiver) {
        (Some(t), Some(g)) => Some(SmoothPacket::new(&t, &w, position, normal, g)),
        _ => None,
    };
    // The colour map and the normal map sampled together when they share a footprint.
    let (mut colour_texel, mut detail_texel) = (None, None);
    if u.paired
        && let (Some(colour), Detail::Tangent { map, .. } | Detail::Object { map, .. }) = (&u.map, &u.detail)
    {
        let (c, d) = colour.sample_pair(map, &uv, mask);
        (colour_texel, detail_texel) = (Some(c), Some(d));
    }
    match &u.detail {
        Detail::None => {}
        Detail::Tangent { map, mesh_tangents, scale } => {
            let texel = match detail_texel.take() {
                Some(t) => t,
                None => map.sample(&uv, mask),
            };
            let decoded = decode_normal(texel);
            // The mesh frame (normal_map::mesh_frame) where the tangent is usable...
            let (mut t, mut b, mut z, mut ok) = (V3::ZERO, V3::ZERO, normal, M::NONE);
            if let Some(tan) = mesh_tangents {
                let tw = lerp3f(&w, tan.map(|t| t.w));
                let tv = V3::lerp3(&w, tan.map(|t| t.truncate()));
                let n = normal.normalize_or_zero();
                let tt = tv - n.scale(n.dot(tv));
                let rcp = F::ONE / tt.length();
                let good = rcp.is_positive_finite() & !tw.eq(F::ZERO);
                t = tt.scale(rcp);
                b = n.cross(t).scale(tw.signum());
                z = n.select(good, normal);
                ok = good;
            }
            // ... else the derivative frame (normal_map::derivative_frame).
            if !(ok | !mask).all() {
                let dp_dx = V3::lerp3(&dx, u.world);
                let dp_dy = V3::lerp3(&dy, u.world);
                let q1perp = dp_dy.cross(normal);
                let q0perp = normal.cross(dp_dx);
                let det = dp_dx.dot(q1perp);
                let sign = det.signum();
                let dt = (q1perp.scale(uv.dudx) + q0perp.scale(uv.dudy)).scale(sign);
                let db = (q1perp.scale(uv.dvdx) + q0perp.scale(uv.dvdy)).scale(sign);
                let m = dt.dot(dt).max(db.dot(db));
                let sc = F::ONE / m.sqrt();
                let good = !det.eq(F::ZERO) & det.is_finite() & !m.eq(F::ZERO) & m.is_finite();
                let use_derivative = !ok & good;
                t = dt.scale(sc).select(use_derivative, t);
                b = db.scale(sc).select(use_derivative, b);
                ok = ok | good;
            }
            // apply_tangent: normalise the decoded normal, scale x/y, into the frame.
            let mut m = decoded.normalize_or(V3::new(F::ZERO, F::ZERO, F::ONE));
            m.x *= F::splat(scale.x);
            m.y *= F::splat(scale.y);
            let perturbed = (t.scale(m.x) + b.scale(m.y) + z.scale(m.z)).normalize_or(z);
            normal = perturbed.select(ok, normal);
        }
        Detail::Object { map, normal_matrix } => {
            let texel = match detail_texel.take() {
                Some(t) => t,
                None => map.sample(&uv, mask),
            };
            let d = decode_normal(texel);
            let (cx, cy, cz) = (normal_matrix.x_axis, normal_matrix.y_axis, normal_matrix.z_axis);
            let mapped = V3::new(
                d.x * cx.x + d.y * cy.x + d.z * cz.x,
                d.x * cx.y + d.y * cy.y + d.z * cz.y,
                d.x * cx.z + d.y * cy.z + d.z * cz.z,
            );
            normal = mapped.normalize_or(normal);
        }
        Detail::Bump { map, filter, scale } => {
            let height = map.red_with_screen_derivatives(*filter, &uv, mask);
            // SurfacePoint::position_derivatives: the world position's screen derivatives.
            let dp_dx = V3::lerp3(&dx, u.world);
            let dp_dy = V3::lerp3(&dy, u.world);
            let s = F::splat(*scale);
            normal = bump::perturb_packet(normal, dp_dx, dp_dy, s * height.dh_dx, s * height.dh_dy);
        }
    }
    if u.flip {
        normal = -normal;
    }
    let view_dir = if ctx.orthographic {
        V3::splat(-ctx.camera_forward)
    } else {
        (V3::splat(ctx.camera_position) - position).normalize_or_zero()
    };
    let m = u.material;
    let mut diffuse = V3::splat(m.color);
    if let Some(map) = &u.map {
        let texel = match colour_texel.take() {
            Some(t) => t,
            None => map.sample(&uv, mask),
        };
        diffuse = diffuse.mul_elem(V3::new(texel[0], texel[1], texel[2]));
    }
    if let Some(c) = &u.color {
        let rgb = V3::lerp3(&w, c.map(|c| c.truncate()));
        diffuse = diffuse.mul_elem(rgb);
    }
    let mut emissive = V3::splat(m.emissive);
    if let Some(map) = &u.emissive_map {
        let texel = map.sample(&uv, mask);
        emissive = emissive.mul_elem(V3::new(texel[0], texel[1], texel[2]));
    }
    let color = if let Some(s) = &u.standard {
        let p = Point { position, normal, view: view_dir, base: diffuse, emissive, w: &w, dx: &dx, dy: &dy, uv: &uv, vertex_normals: u.normal, receiver: u.receiver, smooth, lx, ly, tile: (x0, y0), mask };
        standard_simd::shade(ctx, s, &p)
    } else if !u.lit {
        diffuse
    } else {
        let lambert = diffuse.scale(F::splat(1.0 / std::f32::consts::PI));
        let mut direct_diffuse = V3::ZERO;
        let mut direct_specular = V3::ZERO;
        let exponent = m.shininess.max(1e-4);
        let shininess = F::splat(exponent);
        let spec_norm = F::splat((1.0 / std::f32::consts::PI) * (exponent * 0.5 + 1.0));
        for (k, (_, light)) in ctx.lights.direct.iter().enumerate() {
            let (to_light, radiance, valid) = incident(light, position);
            let dot_nl = normal.dot(to_light).clamp(0.0, 1.0);
            let active = valid & dot_nl.gt(F::ZERO) & mask;
            if !active.any() {
                continue;
            }
            let mut visibility = F::ONE;
            if let (Some(gn), Some(maps)) = (u.receiver, ctx.shadows.direct[k].as_ref()) {
                let kind = ctx.shadows.kind;
                let (position, n) = match smooth {
                    Some(s) => s.lookup(position, to_light),
                    None => (position, V3::splat(gn)),
                };
                if packet_filter(maps, kind) {
                    // GL window position (bottom-left origin), as ShadowSet::visibility.
                    let fx = lx + F::splat(x0 as f32);
                    let fy = F::splat(ctx.shadows.image_height as f32) - (ly + F::splat(y0 as f32));
                    visibility = maps.visibility_packet(position, n, kind, fx, fy, active);
                } else {
                    for i in 0..N {
                        if active.lane(i) {
                            let (px, py) = (x0 as f64 + lx.0[i] as f64, y0 as f64 + ly.0[i] as f64);
                            visibility.0[i] = ctx.shadows.visibility(k, position.lane(i), n.lane(i), px, py);
                        }
                    }
                }
            }
            let irradiance = radiance.scale(dot_nl * visibility);
            direct_diffuse = (direct_diffuse + irradiance.mul_elem(lambert)).select(active, direct_diffuse);
            if u.phong {
                let spec = blinn_phong(to_light, view_dir, normal, m.specular, shininess, spec_norm);
                direct_specular = (direct_specular + irradiance.mul_elem(spec)).select(active, direct_specular);
            }
        }
        // Ambient and hemisphere light (LightSetup::indirect_irradiance).
        let mut irradiance = V3::splat(ctx.lights.ambient);
        for h in &ctx.lights.hemispheres {
            let weight = normal.dot(V3::splat(h.up)) * 0.5 + F::splat(0.5);
            let one_minus = F::ONE - weight;
            irradiance += V3::splat(h.ground).scale(one_minus) + V3::splat(h.sky).scale(weight);
        }
        let indirect = irradiance.mul_elem(lambert);
        // three.js applies emissiveIntensity on lambert and phong too; the same product as the scalar shader's.
        let emissive = emissive.scale(F::splat(m.standard.emissive_intensity));
        direct_diffuse + direct_specular + indirect + emissive
    };
    let depth = (position - V3::splat(ctx.camera_position)).dot(V3::splat(ctx.camera_forward));
    Out { color, albedo: diffuse, normal, u: uv.u, v: uv.v, depth }
}

/// [`DirectLight::incident`] per lane: unit direction to the light, its
/// radiance, and which lanes it reaches (spot cones).
#[inline(always)]
pub(super) fn incident<const N: usize>(light: &DirectLight, p: V3<N>) -> (V3<N>, V3<N>, M<N>) {
    match *light {
        DirectLight::Directional { to_light, color } => (V3::splat(to_light), V3::splat(color), M::ALL),
        DirectLight::Point { position, color, distance, decay } => {
            let (l, d) = towards(position, p);
            (l, V3::splat(color).scale(attenuation(d, distance, decay)), M::ALL)
        }
        DirectLight::Spot { position, direction, cone_cos, penumbra_cos, color, distance, decay } => {
            let (l, d) = towards(position, p);
            let x = l.dot(V3::splat(direction));
            let spot = if penumbra_cos <= cone_cos {
                x.ge(F::splat(cone_cos)).select(F::ONE, F::ZERO)
            } else {
                let t = ((x - F::splat(cone_cos)) / F::splat(penumbra_cos - cone_cos)).clamp(0.0, 1.0);
                t * t * (F::splat(3.0) - t * 2.0)
            };
            let valid = spot.gt(F::ZERO);
            (l, V3::splat(color).scale(spot * attenuation(d, distance, decay)), valid)
        }
    }
}

/// Unit direction from `p` to a light at `position`, and the distance
/// (`v / max(|v|, 1e-20)`, as `DirectLight::incident`).
#[inline(always)]
fn towards<const N: usize>(position: Vec3, p: V3<N>) -> (V3<N>, F<N>) {
    let v = V3::splat(position) - p;
    let d = v.length();
    let r = d.max(F::splat(1e-20));
    (V3::new(v.x / r, v.y / r, v.z / r), d)
}

/// A normal-map texel decoded to a vector (`normal_map::decode`: rgb·2 − 1).
#[inline(always)]
fn decode_normal<const N: usize>(rgb: crate::texture::sample_simd::Rgba<N>) -> V3<N> {
    V3::new(rgb[0] * 2.0 - F::ONE, rgb[1] * 2.0 - F::ONE, rgb[2] * 2.0 - F::ONE)
}

/// three.js's distance attenuation (lights::distance_attenuation); decay 2,
/// 1 and 0 are exact, other exponents use the vector `pow`.
#[inline(always)]
fn attenuation<const N: usize>(d: F<N>, cutoff: f32, decay: f32) -> F<N> {
    let p = if decay == 2.0 {
        d * d
    } else if decay == 1.0 {
        d
    } else if decay == 0.0 {
        F::ONE
    } else {
        pow(d, F::splat(decay))
    };
    let mut falloff = F::ONE / p.max(F::splat(0.01));
    if cutoff > 0.0 {
        let r = d / F::splat(cutoff);
        let f = (F::ONE - r * r * r * r).clamp(0.0, 1.0);
        falloff *= f * f;
    }
    falloff
}

/// three.js's BlinnPhong specular (lights::brdf_blinn_phong); `norm` is
/// (1/π)(shininess/2 + 1).
#[inline(always)]
fn blinn_phong<const N: usize>(l: V3<N>, v: V3<N>, n: V3<N>, specular: Vec3, shininess: F<N>, norm: F<N>) -> V3<N> {
    let h = (l + v).normalize_or_zero();
    let dot_nh = n.dot(h).clamp(0.0, 1.0);
    let dot_vh = v.dot(h).clamp(0.0, 1.0);
    let fresnel = crate::simd::math::exp2((dot_vh * -5.55473 - F::splat(6.98316)) * dot_vh);
    let one_minus = F::ONE - fresnel;
    let f = V3::new(
        F::splat(specular.x) * one_minus + fresnel,
        F::splat(specular.y) * one_minus + fresnel,
        F::splat(specular.z) * one_minus + fresnel,
    );
    let d = norm * pow(dot_nh, shininess);
    f.scale(d * 0.25)
}
