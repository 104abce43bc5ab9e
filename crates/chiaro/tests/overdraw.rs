//! Overdraw: eight full-screen textured quads drawn back to front give the
//! image of the front quad alone, and the visibility buffer hands the shade
//! stage one fragment per pixel, as for a single quad.

mod common;

use chiaro::bin::{TILE_SIZE, bin_triangles};
use chiaro::geometry::{ClipVertex, MAX_CLIPPED, clip_triangle, transform_scene};
use chiaro::raster::{NO_TRIANGLE, VisBuffer, for_each_covered_sample, raster_tile, sample_offsets};
use chiaro::setup::{Viewport, perspective_planes, setup_triangle};
use chiaro::{LightKind, MaterialKind, PassSet, Scene, Side};
use common::*;
use glam::{Vec3, Vec4};

const W: u32 = 150;
const H: u32 = 100;

/// Quads at depths 6, 5.5, ..., 2.5 in submission order (back to front), each
/// 1.5x the size of the view at its depth, each with its own texture.
fn quads(count: usize, only_front: bool, samples: u32) -> Scene {
    let camera = perspective_camera(50.0, Vec3::ZERO, Vec3::new(0.0, 0.0, -1.0));
    let mut scene = empty_scene(W, H, camera);
    scene.renderer.samples = samples;
    scene.lights.push(light(LightKind::Directional { target: Vec3::ZERO }, 1.0, Vec3::new(1.0, 1.0, 3.0)));
    scene.lights.push(light(LightKind::Point { distance: 0.0, decay: 2.0 }, 3.0, Vec3::new(-1.0, 0.5, 0.0)));
    let t = (25f32).to_radians().tan();
    for k in 0..count {
        if only_front && k + 1 != count {
            continue;
        }
        let depth = 6.0 - 0.5 * k as f32;
        let mut m = material(MaterialKind::Phong, Vec3::ONE, Side::Front);
        let shade = (30 + 25 * k) as u8;
        m.map = Some(checker_map(4, 8, [shade, 255 - shade, 128], [255, shade, 40]));
        let mat = add_material(&mut scene, m);
        let h = 2.0 * depth * t * 1.5;
        add_object(&mut scene, plane_mesh(h * W as f32 / H as f32, h), mat, at(Vec3::new(0.0, 0.0, -depth)));
    }
    scene
}

#[test]
fn back_to_front_layers_show_only_the_front_quad() {
    for samples in [1, 4] {
        let passes = PassSet { object_id: true, uv: true, ..Default::default() };
        let renderer = chiaro::Renderer::builder().threads(2).build().unwrap();
        let (a, b) = (quads(8, false, samples), quads(8, true, samples));
        let all = renderer.render(&a, &a.camera, passes).unwrap();
        let front = renderer.render(&b, &b.camera, passes).unwrap();
        assert!(all.object_id.as_ref().unwrap().iter().all(|&i| i == 7), "front quad (object 7) everywhere");
        assert!(front.object_id.as_ref().unwrap().iter().all(|&i| i == 0));
        assert!(all.to_srgb8() == front.to_srgb8(), "{samples} samples: layered image differs from the front quad");
        assert!(all.color == front.color);
        assert!(all.uv == front.uv);
    }
}

/// Shading work, measured without timing: runs the pipeline's geometry, setup,
/// bin and raster stages, and counts what `shade_tile` would shade (one
/// fragment per distinct triangle per pixel in the visibility buffer),
/// alongside the covered samples a forward renderer would shade.
fn shading_work(scene: &Scene) -> (usize, usize) {
    let viewport = Viewport { width: W, height: H };
    let view_proj = scene.camera.projection_matrix(W, H) * scene.camera.view_matrix();
    let (vb, draw) = transform_scene(&scene.objects, &scene.materials, view_proj);
    let mut raster = Vec::new();
    let mut poly = [ClipVertex { clip: Vec4::ZERO, bary: Vec3::ZERO }; MAX_CLIPPED + 3];
    for t in &draw {
        let clip = t.vertices.map(|v| vb.clip[v as usize]);
        let n = clip_triangle(clip, &mut poly);
        let planes = perspective_planes(clip, viewport).unwrap();
        for k in 1..n.saturating_sub(1) {
            if let Some((r, _)) =
                setup_triangle([poly[0], poly[k], poly[k + 1]], Some(&planes), t.object, t.vertices, viewport, |f| f)
            {
                raster.push(r);
            }
        }
    }
    let offsets = sample_offsets(scene.renderer.samples);
    let bins = bin_triangles(&raster, W, H);
    let mut fragments = 0;
    let mut forward = 0;
    for tile in 0..bins.tile_count() {
        let (x0, y0) = ((tile as u32 % bins.tiles_x) * TILE_SIZE, (tile as u32 / bins.tiles_x) * TILE_SIZE);
        let (tw, th) = (TILE_SIZE.min(W - x0), TILE_SIZE.min(H - y0));
        let mut vis = VisBuffer::new(tw, th, offsets.len() as u32);
        raster_tile(&mut vis, x0, y0, &raster, &bins.lists[tile], offsets);
        for y in 0..th {
            for x in 0..tw {
                let mut ids: Vec<u32> = vis.pixel_ids(x, y).iter().copied().filter(|&i| i != NO_TRIANGLE).collect();
                ids.sort();
                ids.dedup();
                fragments += ids.len();
            }
        }
        for &i in &bins.lists[tile] {
            for_each_covered_sample(&raster[i as usize], (x0, y0, tw, th), offsets, |_, _, _| forward += 1);
        }
    }
    (fragments, forward)
}

#[test]
fn shading_work_does_not_grow_with_overdraw() {
    let (one, one_forward) = shading_work(&quads(8, true, 1));
    let (eight, eight_forward) = shading_work(&quads(8, false, 1));
    // Each pixel lies in exactly one of a quad's two triangles (the diagonal goes
    // to one of them), so a full-screen quad is one fragment per pixel.
    assert_eq!(one, (W * H) as usize);
    assert_eq!(eight, one, "visible fragments must not grow with layers");
    // What a renderer shading every covered sample would pay instead.
    assert_eq!(one_forward, (W * H) as usize);
    assert_eq!(eight_forward, 8 * one_forward);
}
