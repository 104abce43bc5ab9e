//! The shadow pass: casters rendered depth-only into a light view. It reuses the
//! main pipeline's clipping, fixed-point setup and binning, then rasterizes each
//! 64² map tile in parallel with a lean kernel that only keeps the nearest depth.

use glam::{Mat4, Vec2, Vec3, Vec4};
use rayon::prelude::*;
use std::sync::atomic::{AtomicU64, Ordering};

use crate::bin::{TILE_SIZE, bin_triangles};
use crate::geometry::{ClipVertex, MAX_CLIPPED, clip_triangle};
use crate::scene::{AlphaMode, Material, Object};
use crate::setup::{RasterTriangle, SUBPIXEL_ONE, Viewport, perspective_planes, setup_triangle};
use crate::shadow::camera::{ShadowView, ViewLens};
use crate::shadow::map::{self, ShadowMap};

/// World-space triangles of every visible shadow-casting object, in scene order.
#[derive(Default)]
pub struct Casters {
    pub world: Vec<Vec3>,
    pub triangles: Vec<[u32; 3]>,
    /// Per triangle, the alpha-test cut-out it is drawn with, if its material
    /// has one (three.js's depth material copies `map` and `alphaTest`, so
    /// masked foliage casts cut-out shadows).
    pub cutouts: Vec<Option<u32>>,
    /// The cut-outs: a masked material's alpha source and threshold.
    pub cutout_materials: Vec<Cutout>,
    /// Per vertex uv, for the cut-out triangles' alpha lookups.
    pub uvs: Vec<Vec2>,
    /// Per caster object, its vertices, triangles and world bounds: an object
    /// whose bounds miss a light's view is neither transformed nor set up.
    pub objects: Vec<CasterObject>,
}

/// One caster object's share of [`Casters`]: index ranges and world bounds.
#[derive(Clone, Debug)]
pub struct CasterObject {
    pub vertices: std::ops::Range<u32>,
    pub triangles: std::ops::Range<u32>,
    pub lo: Vec3,
    pub hi: Vec3,
}

/// What one depth pass did, for tests and benchmarks: the work follows what
/// lies in the light's view and what is not hidden in the map already.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct DepthStats {
    /// Caster objects whose world bounds lie outside the light's view.
    pub objects_culled: u64,
    /// Triangles of the objects in view, before the per-triangle test.
    pub triangles_in_view_objects: u64,
    /// Of those, triangles with every vertex outside one plane of the view.
    pub triangles_culled: u64,
    /// Triangles set up for the map (clipped pieces counted each).
    pub triangles_set_up: u64,
    /// 8x8 texel blocks a triangle skipped because the map is nearer there.
    pub blocks_skipped: u64,
    /// Texels the depth kernel visited.
    pub texels_rastered: u64,
}

/// What an alpha-tested caster needs per texel: opacity × map alpha ≥ cutoff.
#[derive(Clone, Debug)]
pub struct Cutout {
    pub opacity: f32,
    pub map: Option<crate::texture::TextureMap>,
    pub cutoff: f32,
}

impl Casters {
    /// `with_receivers` adds receivers too: VSM needs them in the map (as three.js
    /// does), or a receiver's neighbourhood averages in empty, far texels.
    pub fn gather(objects: &[Object], materials: &[Material], with_receivers: bool) -> Casters {
        let mut casters = Casters::default();
        let mut cutout_of_material: Vec<Option<u32>> = vec![None; materials.len()];
        for object in objects.iter().filter(|o| o.visible && (o.cast_shadow || (with_receivers && o.receive_shadow))) {
            let model = object.transform.matrix();
            let base = casters.world.len() as u32;
            let first_triangle = casters.triangles.len() as u32;
            casters.world.extend(object.mesh.positions.iter().map(|&p| model.transform_point3(p)));
            let world = &casters.world[base as usize..];
            let lo = world.iter().fold(Vec3::INFINITY, |a, &p| a.min(p));
            let hi = world.iter().fold(Vec3::NEG_INFINITY, |a, &p| a.max(p));
            casters.uvs.extend(object.mesh.uvs.iter().copied());
            casters.uvs.resize(casters.world.len(), Vec2::ZERO);
            let cutout = match materials.get(object.material) {
                Some(m) => match m.alpha_mode {
                    AlphaMode::Mask { cutoff } => Some(*cutout_of_material[object.material].get_or_insert_with(|| {
                        casters.cutout_materials.push(Cutout { opacity: m.opacity, map: m.map.clone(), cutoff });
                        casters.cutout_materials.len() as u32 - 1
                    })),
                    _ => None,
                },
                None => None,
            };
            let count = object.mesh.indices.len() / 3;
            casters
                .triangles
                .extend(object.mesh.indices.chunks_exact(3).map(|t| [base + t[0], base + t[1], base + t[2]]));
            casters.cutouts.extend(std::iter::repeat_n(cutout, count));
            casters.objects.push(CasterObject {
                vertices: base..casters.world.len() as u32,
                triangles: first_triangle..casters.triangles.len() as u32,
                lo,
                hi,
            });
        }
        casters
    }
}

/// Map rows per parallel job of the depth pass (a quarter of a tile: enough
/// jobs to balance two or more threads when casters fill only part of the map).
const BAND_ROWS: u32 = 16;
// A band holds whole blocks of the map's depth ranges.
const _: () = assert!((BAND_ROWS as usize).is_multiple_of(map::RANGE_BLOCK));

/// Interpolation planes are not needed for opaque casters' depth.
const NO_PLANES: [[f64; 3]; 3] = [[0.0; 3]; 3];

/// A depth pass's lists and map storage, kept from frame to frame by a
/// [`crate::Renderer`]: fresh memory costs a page fault per 4 KiB on first
/// touch (most of a 2048² pass's setup time on a VM), reused memory does not.
/// What it holds between passes does not change any result.
#[derive(Default)]
pub struct DepthScratch {
    /// The map's texels (moved into the [`ShadowMap`], given back after the frame).
    pub depth: Vec<f32>,
    clip: Vec<Vec4>,
    live: Vec<u32>,
    parts: Vec<SetupPart>,
    triangles: Vec<RasterTriangle>,
    /// Per set-up triangle, its index in `cut` (or [`NO_CUTOUT`]); empty when
    /// no triangle is cut out.
    cut_of: Vec<u32>,
    cut: Vec<CutoutTriangle>,
}

/// One parallel chunk's set-up triangles, and its cut-out ones by local index.
#[derive(Default)]
struct SetupPart {
    triangles: Vec<RasterTriangle>,
    cut: Vec<(u32, CutoutTriangle)>,
    culled: u64,
}

/// `DepthScratch::cut_of` for an opaque triangle.
const NO_CUTOUT: u32 = u32::MAX;

/// A set-up cut-out triangle: which cut-out, its vertices' uvs, and the
/// perspective-correct barycentric planes that locate a texel's uv.
#[derive(Clone, Copy)]
struct CutoutTriangle {
    cutout: u32,
    uv: [Vec2; 3],
    planes: [[f64; 3]; 3],
}

/// Side of the square texel blocks whose farthest depth the pass keeps per
/// map tile: a triangle is skipped in a block that is nearer everywhere.
const BLOCK: u32 = 8;

/// Whether every point lies outside one plane of the clip volume
/// (-w <= x, y, z <= w): then so does their convex hull, which covers no texel.
#[inline]
fn outside_one_plane(points: &[Vec4]) -> bool {
    let planes = [Vec4::new(1.0, 0.0, 0.0, 1.0), Vec4::new(-1.0, 0.0, 0.0, 1.0), Vec4::new(0.0, 1.0, 0.0, 1.0),
        Vec4::new(0.0, -1.0, 0.0, 1.0), Vec4::new(0.0, 0.0, 1.0, 1.0), Vec4::new(0.0, 0.0, -1.0, 1.0)];
    planes.iter().any(|plane| points.iter().all(|p| plane.dot(*p) < 0.0))
}

/// Renders the casters' nearest depth into a map of `view.size`² texels.
/// Both faces of every caster are drawn whatever its material's side: the
/// surface nearest the light casts, so open meshes and one-sided planes cast
/// too, and contacts do not leak light (three.js's back-face rule does);
/// returned with what the pass did. Casters are culled against the view
/// per object (world bounds) and per triangle (before clipping and setup),
/// and each map tile keeps the farthest depth of its 8x8 blocks, so a
/// triangle behind what a block already holds is not rasterized there: the
/// map is the same, the cost follows what is in view and not hidden.
/// The map is written into `spare` (an earlier map's storage, or empty), whose
/// contents do not matter: reused pages cost no page faults.
pub fn render_depth_counted(casters: &Casters, view: &ShadowView, scratch: &mut DepthScratch) -> (ShadowMap, DepthStats) {
    let size = view.size;
    let viewport = Viewport { width: size, height: size };
    let view_proj: Mat4 = view.view_proj();
    let mut stats = DepthStats::default();
    let DepthScratch { depth: spare, clip, live, parts, triangles, cut_of, cut } = scratch;

    // Objects whose bounds miss the view keep zeroed clip positions: none of
    // their triangles is looked at.
    let in_view: Vec<bool> = casters
        .objects
        .par_iter()
        .map(|o| {
            let corners: [Vec4; 8] = std::array::from_fn(|i| {
                let c = Vec3::new(
                    if i & 1 == 0 { o.lo.x } else { o.hi.x },
                    if i & 2 == 0 { o.lo.y } else { o.hi.y },
                    if i & 4 == 0 { o.lo.z } else { o.hi.z },
                );
                view_proj * c.extend(1.0)
            });
            !outside_one_plane(&corners)
        })
        .collect();
    clip.clear();
    clip.resize(casters.world.len(), Vec4::ZERO);
    {
        let mut slices = Vec::with_capacity(casters.objects.len());
        let mut rest = clip.as_mut_slice();
        for (o, &live) in casters.objects.iter().zip(&in_view) {
            let (mine, tail) = rest.split_at_mut(o.vertices.len());
            rest = tail;
            if live {
                slices.push((mine, &casters.world[o.vertices.start as usize..o.vertices.end as usize]));
            }
        }
        slices.into_par_iter().for_each(|(dst, src)| {
            for (d, &p) in dst.iter_mut().zip(src) {
                *d = view_proj * p.extend(1.0);
            }
        });
    }
    live.clear();
    live.extend(casters.objects.iter().zip(&in_view).filter(|&(_, &v)| v).flat_map(|(o, _)| o.triangles.clone()));
    stats.objects_culled = in_view.iter().filter(|&&v| !v).count() as u64;
    stats.triangles_in_view_objects = live.len() as u64;

    // Set up in parallel chunks, each into its kept list, then joined in order.
    const CHUNK: usize = 4096;
    let clip = &*clip;
    let chunks = live.len().div_ceil(CHUNK);
    parts.truncate(chunks);
    parts.resize_with(chunks, Default::default);
    live.par_chunks(CHUNK).zip(parts.par_iter_mut()).for_each(|(chunk, part)| {
        part.triangles.clear();
        part.cut.clear();
        part.culled = 0;
        let mut poly = [ClipVertex { clip: Vec4::ZERO, bary: Vec3::ZERO }; MAX_CLIPPED + 3];
        for &index in chunk {
            let t = casters.triangles[index as usize];
            let cutout = casters.cutouts[index as usize];
            let tri_clip = t.map(|v| clip[v as usize]);
            if outside_one_plane(&tri_clip) {
                part.culled += 1;
                continue;
            }
            let n = clip_triangle(tri_clip, &mut poly);
            // Only cut-out triangles need interpolation planes.
            let planes = match cutout {
                Some(_) => match perspective_planes(tri_clip, viewport) {
                    Some(p) => p,
                    None => continue,
                },
                None => NO_PLANES,
            };
            for k in 1..n.saturating_sub(1) {
                let sub = [poly[0], poly[k], poly[k + 1]];
                if let Some((r, _)) = setup_triangle(sub, Some(&planes), 0, [0; 3], viewport, |_| true) {
                    if let Some(cutout) = cutout {
                        let uv = t.map(|v| casters.uvs[v as usize]);
                        part.cut.push((part.triangles.len() as u32, CutoutTriangle { cutout, uv, planes }));
                    }
                    part.triangles.push(r);
                }
            }
        }
    });
    triangles.clear();
    cut.clear();
    cut_of.clear();
    let any_cutouts = parts.iter().any(|p| !p.cut.is_empty());
    for part in parts.iter() {
        let base = triangles.len();
        triangles.extend_from_slice(&part.triangles);
        if any_cutouts {
            cut_of.resize(triangles.len(), NO_CUTOUT);
            for (local, c) in &part.cut {
                cut_of[base + *local as usize] = cut.len() as u32;
                cut.push(*c);
            }
        }
        stats.triangles_culled += part.culled;
    }
    // The cut-out of set-up triangle `index`, if it has one.
    let (cut_of, cut, triangles) = (&*cut_of, &*cut, &*triangles);
    let cutout_of = |index: u32| match cut_of.get(index as usize) {
        Some(&c) if c != NO_CUTOUT => Some(&cut[c as usize]),
        _ => None,
    };
    stats.triangles_set_up = triangles.len() as u64;
    let bins = bin_triangles(triangles, size, size);

    // Each band of BAND_ROWS map rows is one job: its tiles' triangles are
    // rasterized tile by tile into a reused buffer (window depth), converted to
    // linear depth and written straight into the band. The map is filled with
    // +inf in parallel first (no serial fill, no zeroing) and every texel is
    // written by exactly one band, so the result does not depend on threads.
    let to_linear = LinearDepth::new(view);
    let tiles_x = bins.tiles_x as usize;
    let stride = size as usize;
    let skipped = AtomicU64::new(0);
    let rastered = AtomicU64::new(0);
    let mut depth = std::mem::take(spare);
    depth.clear();
    depth.par_extend(rayon::iter::repeat_n(f32::INFINITY, stride * stride).with_min_len(1 << 16));
    // Each band's 8x8 blocks' depth ranges (for the map's windows), written
    // as its tiles are: untouched tiles keep [+inf, +inf].
    let blocks_x = stride.div_ceil(map::RANGE_BLOCK);
    let band_blocks = (BAND_ROWS as usize / map::RANGE_BLOCK) * blocks_x;
    let mut blocks = vec![[f32::INFINITY; 2]; blocks_x * blocks_x];
    let bands = depth.par_chunks_mut(stride * BAND_ROWS as usize).zip(blocks.par_chunks_mut(band_blocks));
    bands.enumerate().for_each(|(band_index, (band, band_blocks))| {
        let y0 = band_index as u32 * BAND_ROWS;
        let th = band.len() / stride;
        let mut buffer = [f32::INFINITY; (TILE_SIZE * BAND_ROWS) as usize];
        let (mut band_skipped, mut band_rastered) = (0u64, 0u64);
        for tx in 0..tiles_x {
            let list = &bins.lists[(y0 / TILE_SIZE) as usize * tiles_x + tx];
            if list.is_empty() {
                continue;
            }
            let x0 = tx as u32 * TILE_SIZE;
            let tw = TILE_SIZE.min(size - x0) as usize;
            let tile = &mut buffer[..tw * th];
            tile.fill(f32::INFINITY);
            let region = (x0, y0, tw as u32, th as u32);
            let mut blocks = Blocks::new(region);
            let mut drawn = false;
            for &index in list {
                let t = &triangles[index as usize];
                if t.min_y > (y0 as usize + th - 1) as i32 || t.max_y < y0 as i32 {
                    continue;
                }
                let (live, hidden, rect) = blocks.live(t, triangles);
                band_skipped += hidden;
                if live == 0 {
                    continue;
                }
                let cutout = cutout_of(index).map(|c| (c, &casters.cutout_materials[c.cutout as usize]));
                let within = (rect.0 as u32, rect.2 as u32, (rect.1 - rect.0 + 1) as u32, (rect.3 - rect.2 + 1) as u32);
                band_rastered += raster_depth(tile, region, within, t, cutout, live, blocks.columns);
                blocks.update(tile, live, t, index, cutout.is_none());
                drawn = true;
            }
            if drawn {
                let rows = band.chunks_exact_mut(stride).map(|row| &mut row[x0 as usize..x0 as usize + tw]);
                for (row, src) in rows.zip(tile.chunks_exact(tw)) {
                    to_linear.convert(src, row);
                }
                map::block_ranges(band, stride, x0 as usize, tw, band_blocks);
            }
        }
        skipped.fetch_add(band_skipped, Ordering::Relaxed);
        rastered.fetch_add(band_rastered, Ordering::Relaxed);
    });
    stats.blocks_skipped = skipped.into_inner();
    stats.texels_rastered = rastered.into_inner();
    (ShadowMap::new(size, depth, &blocks), stats)
}

/// What the pass knows of each 8x8 block of one band's tile (at most 64 x 16
/// texels: 8 x 2 blocks): its farthest window depth (+inf while any texel is
/// empty) and, when one opaque triangle's plane is the whole block's depth,
/// that plane (its owner). A triangle is skipped in a block it cannot come
/// strictly nearer in: behind the farthest texel, or nowhere nearer than the
/// owner's plane (the same plane: an exact copy).
struct Blocks {
    region: (u32, u32, u32, u32),
    columns: usize,
    rows: usize,
    far: [f32; 16],
    owner: [Option<[f64; 3]>; 16],
    /// Blocks no triangle has been drawn into yet.
    empty: u32,
    /// The one opaque triangle drawn into a block that was empty: an exact
    /// copy of it (same vertices and plane) changes nothing there.
    sole: [Option<u32>; 16],
    /// The plane that owns every block of the tile, if one does.
    tile_owner: Option<[f64; 3]>,
}

/// An inclusive texel rectangle: (x0, x1, y0, y1).
type Rect = (i32, i32, i32, i32);

/// A bound on the rounding of the kernel's plane evaluation over `r`.
fn slack(plane: [f64; 3], r: Rect) -> f64 {
    let (x, y) = (r.1.unsigned_abs().max(r.0.unsigned_abs()) as f64 + 1.0, r.3.unsigned_abs().max(r.2.unsigned_abs()) as f64 + 1.0);
    8.0 * f64::EPSILON * (plane[0].abs() * x + plane[1].abs() * y + plane[2].abs() + 1.0)
}

/// The least value of `plane` (minus `base`, if given) over the texel
/// centres of `r`: at a corner, as the difference is linear too.
fn least(plane: [f64; 3], base: Option<[f64; 3]>, r: Rect) -> f64 {
    let [a, b, c] = match base {
        Some(q) => [plane[0] - q[0], plane[1] - q[1], plane[2] - q[2]],
        None => plane,
    };
    let at = |x: i32, y: i32| a * (x as f64 + 0.5) + (b * (y as f64 + 0.5) + c);
    at(r.0, r.2).min(at(r.1, r.2)).min(at(r.0, r.3)).min(at(r.1, r.3))
}

impl Blocks {
    fn new(region: (u32, u32, u32, u32)) -> Blocks {
        let (_, _, w, h) = region;
        Blocks {
            region,
            columns: w.div_ceil(BLOCK) as usize,
            rows: h.div_ceil(BLOCK) as usize,
            far: [f32::INFINITY; 16],
            owner: [None; 16],
            empty: u32::MAX,
            sole: [None; 16],
            tile_owner: None,
        }
    }

    /// The largest (`max`) or least edge function of `edges` over the texel
    /// centres of `r`, per edge: at a corner (exact integers, the same
    /// expression and fill-rule bias as the span solve).
    fn edge_extreme(edge: (i64, i64, i64, i64), r: Rect, max: bool) -> i64 {
        let (a, b, c, bias) = edge;
        let half = SUBPIXEL_ONE / 2;
        let x = if (a > 0) == max { r.1 } else { r.0 } as i64 * SUBPIXEL_ONE + half;
        let y = if (b > 0) == max { r.3 } else { r.2 } as i64 * SUBPIXEL_ONE + half;
        a * x + b * y + c + bias
    }

    /// Whether no texel centre of `r` is inside all of `t`'s edges.
    fn outside(edges: &[(i64, i64, i64, i64); 3], r: Rect) -> bool {
        edges.iter().any(|&e| Self::edge_extreme(e, r, true) < 0)
    }

    /// Whether every texel centre of `r` is inside all of `t`'s edges.
    fn covers(edges: &[(i64, i64, i64, i64); 3], r: Rect) -> bool {
        edges.iter().all(|&e| Self::edge_extreme(e, r, false) >= 0)
    }

    /// Whether `plane` is nowhere strictly nearer than `far` over `r`: the
    /// plane's least value, less the rounding bound, is at most every texel's
    /// depth the kernel would compute there.
    fn behind(plane: [f64; 3], r: Rect, far: f32) -> bool {
        // The kernel keeps a texel only if it is strictly nearer.
        far.is_finite() && (least(plane, None, r) - slack(plane, r)).clamp(0.0, 1.0) as f32 >= far
    }

    /// Whether `plane` is nowhere strictly nearer than the owner's plane over
    /// `r`: the same plane gives the same depths bit for bit; otherwise their
    /// difference is at least the rounding of both everywhere.
    fn above_owner(plane: [f64; 3], owner: Option<[f64; 3]>, r: Rect) -> bool {
        match owner {
            Some(o) if o == plane => true,
            Some(o) => least(plane, Some(o), r) >= slack(plane, r) + slack(o, r),
            None => false,
        }
    }

    /// The block rectangle (clipped to the tile) of block `bit`.
    fn block_rect(&self, bit: usize) -> Rect {
        let (x0, y0, w, h) = self.region;
        let (row, column) = ((bit / self.columns) as u32, (bit % self.columns) as u32);
        let cx0 = (x0 + column * BLOCK) as i32;
        let ry0 = (y0 + row * BLOCK) as i32;
        (cx0, (cx0 + BLOCK as i32 - 1).min((x0 + w) as i32 - 1), ry0, (ry0 + BLOCK as i32 - 1).min((y0 + h) as i32 - 1))
    }

    /// The blocks (bit `row * columns + column`) where `t` covers a texel
    /// centre and may come strictly nearer, how many blocks it is hidden in,
    /// and the rectangle of those blocks within its box.
    fn live(&self, t: &RasterTriangle, triangles: &[RasterTriangle]) -> (u32, u64, Rect) {
        let (x0, y0, w, h) = self.region;
        let bx = (t.min_x.max(x0 as i32), t.max_x.min((x0 + w) as i32 - 1));
        let by = (t.min_y.max(y0 as i32), t.max_y.min((y0 + h) as i32 - 1));
        let empty = (0, -1, 0, -1);
        if bx.0 > bx.1 || by.0 > by.1 {
            return (0, 0, empty);
        }
        let boxed = (bx.0, bx.1, by.0, by.1);
        let edges = [t.edge(0), t.edge(1), t.edge(2)];
        let block_of = |v: i32, origin: u32| ((v - origin as i32) as u32 / BLOCK) as usize;
        let (c0, c1) = (block_of(bx.0, x0), block_of(bx.1, x0));
        let (r0, r1) = (block_of(by.0, y0), block_of(by.1, y0));
        let plane = t.depth_plane;
        // The whole tile first: outside the triangle, or hidden by its owner.
        if Self::outside(&edges, boxed) {
            return (0, 0, empty);
        }
        if Self::above_owner(plane, self.tile_owner, boxed) {
            return (0, ((c1 - c0 + 1) * (r1 - r0 + 1)) as u64, empty);
        }
        let (mut live, mut hidden) = (0u32, 0u64);
        let mut rect = (i32::MAX, i32::MIN, i32::MAX, i32::MIN);
        for row in r0..=r1 {
            let ry0 = (y0 as i32 + (row as u32 * BLOCK) as i32).max(by.0);
            let ry1 = (y0 as i32 + ((row as u32 + 1) * BLOCK) as i32 - 1).min(by.1);
            for column in c0..=c1 {
                let cx0 = (x0 as i32 + (column as u32 * BLOCK) as i32).max(bx.0);
                let cx1 = (x0 as i32 + ((column as u32 + 1) * BLOCK) as i32 - 1).min(bx.1);
                let r = (cx0, cx1, ry0, ry1);
                let bit = row * self.columns + column;
                if Self::outside(&edges, r) {
                    continue;
                }
                let copy = self.sole[bit].is_some_and(|i| {
                    let s = &triangles[i as usize];
                    s.x == t.x && s.y == t.y && s.depth_plane == t.depth_plane
                });
                if copy || Self::above_owner(plane, self.owner[bit], r) || Self::behind(plane, r, self.far[bit]) {
                    hidden += 1;
                    continue;
                }
                live |= 1 << bit;
                rect = (rect.0.min(cx0), rect.1.max(cx1), rect.2.min(ry0), rect.3.max(ry1));
            }
        }
        (live, hidden, if live == 0 { empty } else { rect })
    }

    /// After `t` was drawn into the blocks of `live`: their farthest depths,
    /// and their owners: `t` (opaque) owns a block it covers whole that was
    /// empty or whose owner it is strictly nearer than everywhere; any other
    /// drawing leaves the block without one.
    fn update(&mut self, tile: &[f32], live: u32, t: &RasterTriangle, index: u32, opaque: bool) {
        let (_, _, w, h) = self.region;
        let (w, h) = (w as usize, h as usize);
        let b = BLOCK as usize;
        let edges = [t.edge(0), t.edge(1), t.edge(2)];
        let plane = t.depth_plane;
        for bit in 0..self.rows * self.columns {
            if live & (1 << bit) == 0 {
                continue;
            }
            let (row, column) = (bit / self.columns, bit % self.columns);
            // Depths are never NaN (clamped), so a plain comparison is a max.
            let mut far = f32::NEG_INFINITY;
            for y in row * b..((row + 1) * b).min(h) {
                for &d in &tile[y * w + column * b..y * w + ((column + 1) * b).min(w)] {
                    far = if d > far { d } else { far };
                }
            }
            self.far[bit] = far;
            let r = self.block_rect(bit);
            let was_empty = self.empty & (1 << bit) != 0;
            let nearer = |o: [f64; 3]| least(o, Some(plane), r) > slack(plane, r) + slack(o, r);
            let owns = opaque && Self::covers(&edges, r) && (was_empty || self.owner[bit].is_some_and(nearer));
            self.owner[bit] = if owns { Some(plane) } else { None };
            self.sole[bit] = if opaque && was_empty { Some(index) } else { None };
            self.empty &= !(1 << bit);
        }
        let n = self.rows * self.columns;
        let first = self.owner[0];
        self.tile_owner = first.filter(|p| self.owner[..n].iter().all(|o| *o == Some(*p)));
    }
}

/// Window depth z in [0, 1] to linear depth along the view axis.
#[derive(Clone, Copy)]
struct LinearDepth {
    near: f64,
    far: f64,
    ortho: bool,
}

impl LinearDepth {
    fn new(view: &ShadowView) -> LinearDepth {
        LinearDepth {
            near: view.near as f64,
            far: view.far as f64,
            ortho: matches!(view.lens, ViewLens::Orthographic { .. }),
        }
    }

    /// Converts a row of window depths (`+inf` where empty, kept) into `dst`.
    /// One branch-free loop per lens, so both vectorise.
    #[inline]
    fn convert(self, src: &[f32], dst: &mut [f32]) {
        let (n, f) = (self.near, self.far);
        if self.ortho {
            for (d, &z) in dst.iter_mut().zip(src) {
                let linear = (n + z as f64 * (f - n)) as f32;
                *d = if z.is_finite() { linear } else { z };
            }
        } else {
            // Inverse of three.js `makePerspective`'s depth: ndc = (f+n)/(f-n) - 2fn/((f-n) d).
            for (d, &z) in dst.iter_mut().zip(src) {
                let ndc = 2.0 * z as f64 - 1.0;
                let linear = (2.0 * f * n / ((f + n) - ndc * (f - n))) as f32;
                *d = if z.is_finite() { linear } else { z };
            }
        }
    }
}

/// The depth-only span kernel: per row the covered span comes straight from the
/// three integer edge functions (top-left rule, pixel centres), then only the
/// nearest window depth is kept, in the blocks of `live` (bit `row * columns +
/// column` of the 8x8 blocks) within the rectangle `within` of the tile
/// `region`. No ids, no samples, no shading. Returns the texels visited.
#[allow(clippy::too_many_arguments)]
fn raster_depth(
    depth: &mut [f32],
    region: (u32, u32, u32, u32),
    within: (u32, u32, u32, u32),
    t: &RasterTriangle,
    cutout: Option<(&CutoutTriangle, &Cutout)>,
    live: u32,
    columns: usize,
) -> u64 {
    let (x0, y0, tw, _) = region;
    let [za, zb, zc] = t.depth_plane;
    let mut visited = 0u64;
    crate::raster::for_each_span(t, within, |py, first, last| {
        let row = ((py - y0) * tw) as usize;
        let zy = zb * (py as f64 + 0.5) + zc;
        let bits = live >> (((py - y0) / BLOCK) as usize * columns);
        // The span, cut at block edges; pieces in skipped blocks are left out.
        let mut from = first;
        while from <= last {
            let column = (from - x0) / BLOCK;
            let to = (x0 + (column + 1) * BLOCK - 1).min(last);
            if bits & (1 << column) != 0 {
                let x = from as f64 + 0.5;
                let span = &mut depth[row + (from - x0) as usize..=row + (to - x0) as usize];
                visited += span.len() as u64;
                match cutout {
                    None => nearest_span(span, x, za, zy),
                    Some((tri, c)) => {
                        for (k, d) in span.iter_mut().enumerate() {
                            let z = (za * (x + k as f64) + zy).clamp(0.0, 1.0) as f32;
                            if z < *d && passes_alpha_test(tri, c, x + k as f64, py as f64 + 0.5) {
                                *d = z;
                            }
                        }
                    }
                }
            }
            from = to + 1;
        }
    });
    visited
}

/// Keeps the nearer of each texel's depth and the plane `za·x + zy` at the
/// texel centres `x, x+1, ...`, in fixed chunks of 8 so the loop vectorises.
/// `x + k` is exact in f64, so this is bit-identical to the per-texel form.
#[inline(always)]
fn nearest_span(span: &mut [f32], x: f64, za: f64, zy: f64) {
    const LANES: usize = 8;
    const OFFSET: [f64; LANES] = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0];
    let mut chunks = span.chunks_exact_mut(LANES);
    let mut xb = x;
    for chunk in &mut chunks {
        for j in 0..LANES {
            let z = (za * (xb + OFFSET[j]) + zy).clamp(0.0, 1.0) as f32;
            chunk[j] = if z < chunk[j] { z } else { chunk[j] };
        }
        xb += LANES as f64;
    }
    for (j, d) in chunks.into_remainder().iter_mut().enumerate() {
        let z = (za * (xb + OFFSET[j]) + zy).clamp(0.0, 1.0) as f32;
        *d = if z < *d { z } else { *d };
    }
}

/// The alpha test at a texel centre: opacity × map alpha (filtered with the
/// texel's exact uv footprint) against the cutoff, as the colour pass does.
fn passes_alpha_test(tri: &CutoutTriangle, cutout: &Cutout, x: f64, y: f64) -> bool {
    let mut alpha = cutout.opacity;
    if let Some(map) = &cutout.map {
        let (uv, dx, dy) = crate::interpolate::barycentrics(&tri.planes, x, y).interpolate(tri.uv);
        alpha *= map.sample(uv, dx, dy).w;
    }
    alpha >= cutout.cutoff
}
