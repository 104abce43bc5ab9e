//! The shadow pass's work follows what is in the light's view and not already
//! hidden in the map (issue 13, item 6): counted, not timed, with the depth
//! pass's own counters (`DepthStats`, under the `internals` feature), against
//! counts worked out here from the scene.

use std::sync::Arc;

use chiaro::shadow::camera::ShadowView;
use chiaro::shadow::depth_pass::{Casters, render_depth_counted};
use chiaro::{Material, Mesh, Object, Transform};
use glam::{Vec2, Vec3};

/// `copies` copies of the triangle (0,0,0), (1,0,0), (0,1,0) in one mesh.
fn copies(copies: usize) -> Mesh {
    let positions = vec![Vec3::ZERO, Vec3::X, Vec3::Y];
    Mesh {
        normals: vec![Vec3::Z; 3],
        uvs: vec![Vec2::ZERO; 3],
        indices: (0..copies).flat_map(|_| [0, 1, 2]).collect(),
        positions,
        ..Mesh::default()
    }
}

fn caster(mesh: Mesh, position: Vec3) -> Object {
    Object {
        name: "caster".into(),
        mesh: Arc::new(mesh),
        material: 0,
        transform: Transform { position, ..Default::default() },
        cast_shadow: true,
        receive_shadow: false,
        visible: true,
    }
}

/// A light above the triangle looking down -Z, its box a little wider than it.
fn view(size: u32) -> ShadowView {
    ShadowView::orthographic(
        Vec3::new(0.5, 0.5, 5.0),
        Vec3::new(0.5, 0.5, 0.0),
        [-0.6, 0.6, 0.6, -0.6, 0.5, 10.0],
        size,
    )
}

#[test]
fn hidden_copies_of_a_caster_cost_nothing_after_the_first() {
    let size = 2048;
    let one = Casters::gather(&[caster(copies(1), Vec3::ZERO)], &[Material::default()], false);
    let (one_map, one_stats) = render_depth_counted(&one, &view(size), &mut Default::default());
    let covered = one_map.depth.iter().filter(|d| d.is_finite()).count() as u64;
    // Half of (1 / 1.2)² of the map, give or take the edges.
    let expected = (size as f64 / 1.2).powi(2) / 2.0;
    assert!((covered as f64 - expected).abs() < 0.01 * expected, "{covered} texels, not about {expected}");
    assert_eq!(one_stats.texels_rastered, covered);

    let n = 10_000u64;
    let many = Casters::gather(&[caster(copies(n as usize), Vec3::ZERO)], &[Material::default()], false);
    let (map, stats) = render_depth_counted(&many, &view(size), &mut Default::default());
    assert_eq!(map.depth, one_map.depth, "the map must not change");
    assert_eq!(stats.triangles_set_up, n);
    // Each later copy is skipped in every block: inside, the first copy's plane
    // owns the block; on the edges, the first copy was the block's only
    // triangle. Only the first copy's texels are visited.
    assert_eq!(stats.texels_rastered, covered);
    // Every block of every later copy is skipped (a block counted once per band).
    assert!(stats.blocks_skipped >= (n - 1) * covered / 64, "{}", stats.blocks_skipped);
}

#[test]
fn casters_outside_the_light_view_are_not_set_up() {
    // 100 one-triangle objects on a line along x, one unit apart; the light's
    // box spans x in [-0.1, 1.1], so only the objects at x = 0 and x = 1 can
    // reach it (the one at x = 1 by its left corner, x = 1).
    let objects: Vec<Object> = (0..100).map(|i| caster(copies(1), Vec3::new(i as f32, 0.0, 0.0))).collect();
    let casters = Casters::gather(&objects, &[Material::default()], false);
    let (_, stats) = render_depth_counted(&casters, &view(256), &mut Default::default());
    assert_eq!(stats.objects_culled, 98);
    assert_eq!(stats.triangles_in_view_objects, 2);

    // One object whose bounds meet the view, with most triangles outside it:
    // those are dropped before clipping and setup.
    let mut mesh = Mesh::default();
    for i in 0..50u32 {
        let o = Vec3::new(i as f32 * 2.0, 0.0, 0.0);
        mesh.positions.extend([o, o + Vec3::X, o + Vec3::Y]);
        mesh.indices.extend([3 * i, 3 * i + 1, 3 * i + 2]);
    }
    mesh.normals = vec![Vec3::Z; mesh.positions.len()];
    mesh.uvs = vec![Vec2::ZERO; mesh.positions.len()];
    let casters = Casters::gather(&[caster(mesh, Vec3::ZERO)], &[Material::default()], false);
    let (map, stats) = render_depth_counted(&casters, &view(256), &mut Default::default());
    assert_eq!(stats.objects_culled, 0);
    assert_eq!(stats.triangles_in_view_objects, 50);
    // Only the triangle at x = 0 is inside (the next starts at x = 2).
    assert_eq!(stats.triangles_culled, 49);
    assert_eq!(stats.triangles_set_up, 1);
    // The same map as the lone triangle's.
    let lone = Casters::gather(&[caster(copies(1), Vec3::ZERO)], &[Material::default()], false);
    assert_eq!(map.depth, render_depth_counted(&lone, &view(256), &mut Default::default()).0.depth);
}

#[test]
fn a_nearer_caster_hides_a_farther_one_whatever_the_order() {
    // Two overlapping squares at different heights, drawn in both orders: the
    // map is the nearer one's, and drawn second the farther one is skipped in
    // every block the nearer one filled.
    let square = |z: f32| {
        let mut m =
            chiaro::primitives::PlaneGeometry { width: 1.0, height: 1.0, width_segments: 4, height_segments: 4 }.mesh();
        for p in &mut m.positions {
            *p += Vec3::new(0.5, 0.5, z);
        }
        m
    };
    let near_first = Casters::gather(
        &[caster(square(1.0), Vec3::ZERO), caster(square(0.0), Vec3::ZERO)],
        &[Material::default()],
        false,
    );
    let far_first = Casters::gather(
        &[caster(square(0.0), Vec3::ZERO), caster(square(1.0), Vec3::ZERO)],
        &[Material::default()],
        false,
    );
    let (a, sa) = render_depth_counted(&near_first, &view(512), &mut Default::default());
    let (b, sb) = render_depth_counted(&far_first, &view(512), &mut Default::default());
    assert_eq!(a.depth, b.depth);
    let covered = a.depth.iter().filter(|d| d.is_finite()).count() as u64;
    // Far first: both are drawn in full. Near first: the far one only where
    // blocks are not full (the squares' 8x8-block border).
    assert_eq!(sb.texels_rastered, 2 * covered);
    assert!(sa.texels_rastered < covered + covered / 10, "{} for {covered}", sa.texels_rastered);
    assert!(sa.blocks_skipped > 0 && sb.blocks_skipped == 0);
}

#[test]
fn copies_seen_at_a_slant_are_skipped_too() {
    // The light looks at the triangle obliquely, so its depth varies across
    // every block: copies are skipped because a block's depth is the first
    // copy's plane, not because of a depth bound.
    let size = 1024;
    let slanted = ShadowView::orthographic(
        Vec3::new(0.5, -3.0, 4.0),
        Vec3::new(0.5, 0.5, 0.0),
        [-0.8, 0.8, 0.8, -0.8, 0.5, 10.0],
        size,
    );
    let one = Casters::gather(&[caster(copies(1), Vec3::ZERO)], &[Material::default()], false);
    let (one_map, _) = render_depth_counted(&one, &slanted, &mut Default::default());
    let covered = one_map.depth.iter().filter(|d| d.is_finite()).count() as u64;
    let n = 2_000u64;
    let many = Casters::gather(&[caster(copies(n as usize), Vec3::ZERO)], &[Material::default()], false);
    let (map, stats) = render_depth_counted(&many, &slanted, &mut Default::default());
    assert_eq!(map.depth, one_map.depth);
    assert_eq!(stats.texels_rastered, covered, "only the first copy is rasterized");
}

/// A depth pass's kept storage, last used for another view and another map
/// size (and holding stale texels), changes nothing in the next map, with
/// opaque and alpha-tested casters.
#[test]
fn reused_depth_storage_gives_the_same_map() {
    use chiaro::texture::{ColorSpace, MagFilter, MinFilter, Sampler, Texture, TextureMap};
    // Transparent for u < 0.5, opaque beyond: the cut-out triangle casts half.
    let rgba = [255, 255, 255, 0, 255, 255, 255, 255];
    let texture = Arc::new(Texture::from_rgba8(2, 1, &rgba, ColorSpace::Srgb).unwrap());
    let sampler = Sampler { mag_filter: MagFilter::Nearest, min_filter: MinFilter::Nearest, ..Sampler::default() };
    let map = TextureMap { texture, sampler, transform: Default::default(), channel: 0 };
    let masked = Material {
        alpha_mode: chiaro::AlphaMode::Mask { cutoff: 0.5 },
        map: Some(map),
        side: chiaro::Side::Double,
        ..Material::default()
    };
    let uvs = vec![Vec2::ZERO, Vec2::X, Vec2::Y];
    let mut cut = caster(Mesh { uvs, ..copies(1) }, Vec3::new(-0.4, -0.3, 0.5));
    cut.material = 1;
    let materials = [Material::default(), masked];
    let opaque = caster(copies(1), Vec3::new(0.2, 0.0, 0.0));
    let casters = Casters::gather(&[opaque.clone(), cut], &materials, false);
    let mut scratch = Default::default();
    let (wide, _) = render_depth_counted(&casters, &view(512), &mut scratch);
    scratch.depth = wide.depth.iter().map(|d| d * 0.5 - 1.0).collect();
    let (reused, stats) = render_depth_counted(&casters, &view(256), &mut scratch);
    let (fresh, fresh_stats) = render_depth_counted(&casters, &view(256), &mut Default::default());
    assert_eq!(reused, fresh);
    assert_eq!(stats, fresh_stats);
    // The cut-out caster adds texels, but only some of its triangle's.
    let alone = Casters::gather(&[opaque], &materials, false);
    let (without, _) = render_depth_counted(&alone, &view(256), &mut Default::default());
    let covered = |m: &chiaro::shadow::map::ShadowMap| m.depth.iter().filter(|d| d.is_finite()).count();
    assert!(covered(&fresh) > covered(&without) + 100, "{} vs {}", covered(&fresh), covered(&without));
    let full = render_depth_counted(
        &Casters::gather(&[caster(copies(1), Vec3::new(-0.4, -0.3, 0.5))], &materials, false),
        &view(256),
        &mut Default::default(),
    );
    assert!(covered(&fresh) < covered(&without) + covered(&full.0), "the cut-out half was drawn");
}
