//! Sampling tests against hand-computed answers.

use super::*;

/// Zero derivatives: always magnification.
const Z: Vec2 = Vec2::ZERO;

/// A grey texture (r = g = b = value, a = 1) from values listed top row first.
fn grey(width: u32, height: u32, values: &[f32]) -> Texture {
    let texels = values.iter().map(|&v| Vec4::new(v, v, v, 1.0)).collect();
    Texture::from_linear_rgba(width, height, texels).unwrap()
}

/// Deterministic pseudo-random texel values in [0, 1).
fn hashed(width: u32, height: u32) -> Texture {
    let values: Vec<f32> =
        (0..width as u64 * height as u64).map(|i| ((i * 2_654_435_761) % 1000) as f32 / 1000.0).collect();
    grey(width, height, &values)
}

/// 1-texel checker: white where x + y is even.
fn checker(size: u32) -> Texture {
    let values: Vec<f32> = (0..size * size).map(|i| ((i % size + i / size + 1) % 2) as f32).collect();
    grey(size, size, &values)
}

fn sampler(mag: MagFilter, min: MinFilter) -> Sampler {
    Sampler { mag_filter: mag, min_filter: min, ..Sampler::default() }
}

fn r(tex: &Texture, s: &Sampler, u: f32, v: f32) -> f32 {
    tex.sample(s, Vec2::new(u, v), Z, Z).x
}

fn assert_close(got: f32, want: f32, what: &str) {
    assert!((got - want).abs() < 1e-5, "{what}: got {got}, want {want}");
}

/// uv of the centre of texel (x, y), y counted from the top row, in a w x h level.
fn texel_centre(x: u32, y: u32, w: u32, h: u32) -> Vec2 {
    Vec2::new((x as f32 + 0.5) / w as f32, 1.0 - (y as f32 + 0.5) / h as f32)
}

// Top row [0, 1], bottom row [2, 3].
fn two_by_two() -> Texture {
    grey(2, 2, &[0.0, 1.0, 2.0, 3.0])
}

#[test]
fn nearest_on_2x2_and_uv_origin_is_bottom_left() {
    let t = two_by_two();
    let s = sampler(MagFilter::Nearest, MinFilter::Nearest);
    assert_eq!(r(&t, &s, 0.0, 0.0), 2.0);
    assert_eq!(r(&t, &s, 0.25, 0.25), 2.0);
    assert_eq!(r(&t, &s, 0.75, 0.25), 3.0);
    assert_eq!(r(&t, &s, 0.25, 0.75), 0.0);
    assert_eq!(r(&t, &s, 0.75, 0.75), 1.0);
    assert_eq!(r(&t, &s, 0.999, 0.999), 1.0);
}

#[test]
fn bilinear_on_2x2() {
    let t = two_by_two();
    let s = Sampler::default();
    // Texel centres are exact.
    assert_eq!(r(&t, &s, 0.25, 0.75), 0.0);
    assert_eq!(r(&t, &s, 0.75, 0.25), 3.0);
    // Exact midpoint: mean of all four.
    assert_eq!(r(&t, &s, 0.5, 0.5), 1.5);
    // Midway along the bottom row: (2 + 3) / 2.
    assert_eq!(r(&t, &s, 0.5, 0.25), 2.5);
    // s = 0.375*2 - 0.5 = 0.25: 2*0.75 + 3*0.25.
    assert_eq!(r(&t, &s, 0.375, 0.25), 2.25);
    // t = 0.375*2 - 0.5 = 0.25 up from the bottom row: 2*0.75 + 0*0.25.
    assert_eq!(r(&t, &s, 0.25, 0.375), 1.5);
    // Clamp-to-edge: the corner reads the bottom-left texel alone.
    assert_eq!(r(&t, &s, 0.0, 0.0), 2.0);
}

#[test]
fn rgba8_row_zero_is_top() {
    // 1x2: top texel red, bottom texel green.
    let rgba = [255, 0, 0, 255, 0, 255, 0, 255];
    let t = Texture::from_rgba8(1, 2, &rgba, ColorSpace::Srgb).unwrap();
    let s = sampler(MagFilter::Nearest, MinFilter::Nearest);
    assert_eq!(t.sample(&s, Vec2::new(0.5, 0.25), Z, Z), Vec4::new(0.0, 1.0, 0.0, 1.0));
    assert_eq!(t.sample(&s, Vec2::new(0.5, 0.75), Z, Z), Vec4::new(1.0, 0.0, 0.0, 1.0));
}

#[test]
fn wrap_modes_along_u() {
    let t = grey(4, 1, &[0.0, 1.0, 2.0, 3.0]);
    let nearest = sampler(MagFilter::Nearest, MinFilter::Nearest);
    // u -> floor(4u): 1.125 -> 4, -0.125 -> -1, 1.375 -> 5, 2.125 -> 8, -0.375 -> -2.
    let us = [1.125, -0.125, 1.375, 2.125, -0.375];
    let cases = [
        (Wrap::Repeat, [0.0, 3.0, 1.0, 0.0, 2.0]),
        (Wrap::Clamp, [3.0, 0.0, 3.0, 3.0, 0.0]),
        (Wrap::Mirror, [3.0, 0.0, 2.0, 0.0, 1.0]),
    ];
    for (wrap, want) in cases {
        let s = nearest.with_wrap(wrap);
        let got: Vec<f32> = us.iter().map(|&u| r(&t, &s, u, 0.5)).collect();
        assert_eq!(got, want, "{wrap:?}");
    }
    // Bilinear across the seam: s = -0.5 blends texels -1 and 0.
    let linear = Sampler::default();
    assert_eq!(r(&t, &linear.with_wrap(Wrap::Repeat), 0.0, 0.5), 1.5);
    assert_eq!(r(&t, &linear.with_wrap(Wrap::Clamp), 0.0, 0.5), 0.0);
    assert_eq!(r(&t, &linear.with_wrap(Wrap::Mirror), 0.0, 0.5), 0.0);
    assert_eq!(r(&t, &linear.with_wrap(Wrap::Repeat), 1.0, 0.5), 1.5);
    assert_eq!(r(&t, &linear.with_wrap(Wrap::Clamp), 1.0, 0.5), 3.0);
    assert_eq!(r(&t, &linear.with_wrap(Wrap::Mirror), 1.0, 0.5), 3.0);
    // Mirror halfway into the next tile: s = 1.25*4 - 0.5 = 4.5 blends 4 -> 3 and 5 -> 2.
    assert_eq!(r(&t, &linear.with_wrap(Wrap::Mirror), 1.25, 0.5), 2.5);
}

#[test]
fn wrap_modes_along_v_count_from_the_bottom() {
    // 1x4 column, top row first: [0, 1, 2, 3]; the bottom texel (v < 0.25) is 3.
    let t = grey(1, 4, &[0.0, 1.0, 2.0, 3.0]);
    let nearest = sampler(MagFilter::Nearest, MinFilter::Nearest);
    // v -> floor(4v) from the bottom: -0.125 -> -1, 1.125 -> 4.
    let cases = [(Wrap::Repeat, [0.0, 3.0]), (Wrap::Clamp, [3.0, 0.0]), (Wrap::Mirror, [3.0, 0.0])];
    for (wrap, want) in cases {
        let s = Sampler { wrap_t: wrap, ..nearest };
        assert_eq!([r(&t, &s, 0.5, -0.125), r(&t, &s, 0.5, 1.125)], want, "{wrap:?}");
    }
}

#[test]
fn mip_chain_of_checker_averages_to_mean() {
    let t = checker(4);
    assert_eq!(t.level_count(), 3);
    let sizes: Vec<(u32, u32)> = (0..3).map(|i| (t.level(i).width, t.level(i).height)).collect();
    assert_eq!(sizes, [(4, 4), (2, 2), (1, 1)]);
    for level in 1..3 {
        for texel in t.level(level).texels() {
            assert_eq!(texel, Vec4::new(0.5, 0.5, 0.5, 1.0));
        }
    }
}

#[test]
fn odd_mip_preserves_mean() {
    // 3x3 -> 1x1: each texel weighs 1/3 * 1/3; mean of 1..=9 is 5.
    let t = grey(3, 3, &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0]);
    assert_eq!(t.level_count(), 2);
    assert_close(t.level(1).texel(0, 0).x, 5.0, "3x3 mean");
    // 5x3 -> 2x1 -> 1x1: mean of the values survives both steps.
    let values: Vec<f32> = (0..15).map(|i| (i * i) as f32).collect();
    let mean = values.iter().sum::<f32>() / 15.0;
    let t = grey(5, 3, &values);
    assert_eq!(t.level_count(), 3);
    let l1 = t.level(1);
    assert_close((l1.texel(0, 0).x + l1.texel(1, 0).x) / 2.0, mean, "5x3 level 1 mean");
    assert_close(t.level(2).texel(0, 0).x, mean, "5x3 level 2 mean");
}

#[test]
fn srgb_is_decoded_before_filtering() {
    let rgba = [0, 0, 0, 255, 255, 255, 255, 255, 188, 188, 188, 188];
    let t = Texture::from_rgba8(3, 1, &rgba, ColorSpace::Srgb).unwrap();
    assert_eq!(t.level(0).texel(0, 0), Vec4::new(0.0, 0.0, 0.0, 1.0));
    assert_eq!(t.level(0).texel(1, 0), Vec4::ONE);
    let grey188 = t.level(0).texel(2, 0);
    assert_close(grey188.x, 0.502_886, "188 decoded");
    // Alpha is never sRGB.
    assert_close(grey188.w, 188.0 / 255.0, "alpha 188");
    // Halfway between black and white is 0.5 linear, not sRGB 0.5 (0.214).
    let s = Sampler::default();
    assert_close(r(&t, &s, 1.0 / 3.0, 0.5), 0.5, "black/white blend");
    // Mips average linear values: (0 + 1 + 0.5029) / 3 over the 3 -> 1 step.
    assert_close(t.level(1).texel(0, 0).x, 1.502_886 / 3.0, "mip in linear");

    let data = Texture::from_rgba8(3, 1, &rgba, ColorSpace::Linear).unwrap();
    assert_close(data.level(0).texel(2, 0).x, 188.0 / 255.0, "data map");
}

#[test]
fn lod_counts_texels_per_pixel() {
    let t = hashed(64, 64);
    let texels = |n: f32| n / 64.0;
    assert_eq!(t.lod(Vec2::new(texels(1.0), 0.0), Vec2::new(0.0, texels(1.0))), 0.0);
    assert_eq!(t.lod(Vec2::new(texels(2.0), 0.0), Vec2::new(0.0, texels(2.0))), 1.0);
    assert_eq!(t.lod(Vec2::new(texels(4.0), 0.0), Vec2::new(0.0, texels(4.0))), 2.0);
    // The larger axis wins; lengths are Euclidean: |(3, 4)| = 5 texels.
    assert_eq!(t.lod(Vec2::new(texels(1.0), 0.0), Vec2::new(0.0, texels(4.0))), 2.0);
    assert_close(t.lod(Vec2::new(texels(3.0), texels(4.0)), Z), 5f32.log2(), "diagonal");
    // Non-square textures scale each axis by its own size.
    let wide = hashed(64, 16);
    assert_eq!(wide.lod(Z, Vec2::new(0.0, 4.0 / 16.0)), 2.0);
    assert_eq!(t.lod(Z, Z), f32::NEG_INFINITY);
}

#[test]
fn sample_reads_the_level_lod_selects() {
    let t = hashed(64, 64);
    // Level 1 is the 2x2 mean of level 0, computed directly here.
    let l0 = t.level(0);
    let want = (l0.texel(10, 6).x + l0.texel(11, 6).x + l0.texel(10, 7).x + l0.texel(11, 7).x) / 4.0;
    assert_close(t.level(1).texel(5, 3).x, want, "level 1 texel");

    let filters = [
        Sampler::default(),
        sampler(MagFilter::Linear, MinFilter::LinearMipmapNearest),
        sampler(MagFilter::Nearest, MinFilter::NearestMipmapNearest),
        sampler(MagFilter::Nearest, MinFilter::NearestMipmapLinear),
    ];
    for s in filters {
        for level in 0..4u32 {
            let scale = (1u32 << level) as f32 / 64.0;
            let w = 64 >> level;
            let (x, y) = (w / 3, w / 2 + 1);
            let got = t.sample(&s, texel_centre(x, y, w, w), Vec2::new(scale, 0.0), Vec2::new(0.0, scale)).x;
            let want = t.level(level as usize).texel(x, y).x;
            assert_close(got, want, &format!("{s:?} level {level}"));
        }
    }
}

#[test]
fn mipmap_nearest_rounds_lambda() {
    let t = hashed(64, 64);
    let s = sampler(MagFilter::Linear, MinFilter::LinearMipmapNearest);
    let uv = texel_centre(3, 3, 8, 8); // a texel centre on levels 0..=3
    let at = |lambda: f32| {
        let d = 2f32.powf(lambda) / 64.0;
        t.sample(&s, uv, Vec2::new(d, 0.0), Z).x
    };
    let level = |i: usize| t.level(i).bilinear(uv, Wrap::Clamp, Wrap::Clamp).x;
    assert_eq!(at(0.4), level(0));
    assert_eq!(at(0.6), level(1));
    assert_eq!(at(1.4), level(1));
    assert_eq!(at(1.6), level(2));
    // Far past the last level: the 1x1 level.
    assert_eq!(at(20.0), t.level(6).texel(0, 0).x);
}

#[test]
fn trilinear_blends_levels_at_half_lambda() {
    // Level 0: checker (white texel here); level 1: uniform 0.5. λ = log2(√2) = 0.5.
    let t = checker(64);
    let uv = texel_centre(10, 10, 64, 64);
    assert_eq!(t.level(0).texel(10, 10).x, 1.0);
    let d = Vec2::new(2f32.sqrt() / 64.0, 0.0);
    assert_close(t.lod(d, Z), 0.5, "λ");
    let tri = t.sample(&Sampler::default(), uv, d, Z).x;
    assert_close(tri, 0.5 * 1.0 + 0.5 * 0.5, "trilinear");
    let nml = sampler(MagFilter::Nearest, MinFilter::NearestMipmapLinear);
    assert_close(t.sample(&nml, uv, d, Z).x, 0.75, "nearest-mipmap-linear");
    // *MipmapNearest at λ = 0.5 stays on level 0.
    let lmn = sampler(MagFilter::Linear, MinFilter::LinearMipmapNearest);
    assert_eq!(t.sample(&lmn, uv, d, Z).x, 1.0);
}

#[test]
fn non_mipmapped_min_filters_use_level_zero() {
    let t = checker(64);
    let uv = texel_centre(10, 10, 64, 64);
    let d = Vec2::new(8.0 / 64.0, 0.0);
    for min in [MinFilter::Nearest, MinFilter::Linear] {
        let s = sampler(MagFilter::Linear, min);
        assert_eq!(t.sample(&s, uv, d, Z).x, 1.0, "{min:?}");
    }
    // Trilinear at λ = 3 reads the uniform grey level 3.
    assert_close(t.sample(&Sampler::default(), uv, d, Z).x, 0.5, "trilinear λ=3");
}

/// 64x64 horizontal stripes one texel tall: rows with even index (from the top) white.
fn stripes() -> Texture {
    let values: Vec<f32> = (0..64 * 64).map(|i| ((i / 64 + 1) % 2) as f32).collect();
    grey(64, 64, &values)
}

#[test]
fn anisotropic_keeps_contrast_across_the_minor_axis() {
    let t = stripes();
    // 8 texels per pixel along u (along the stripes), 1 along v (across them).
    let dx = Vec2::new(8.0 / 64.0, 0.0);
    let dy = Vec2::new(0.0, 1.0 / 64.0);
    let white = texel_centre(31, 10, 64, 64);
    let black = texel_centre(31, 11, 64, 64);
    // Isotropic trilinear: λ = 3, level 3 is uniform grey.
    let tri = Sampler::default();
    assert_close(t.sample(&tri, white, dx, dy).x, 0.5, "trilinear white row");
    assert_close(t.sample(&tri, black, dx, dy).x, 0.5, "trilinear black row");
    // 16x anisotropic: N = 8 probes at λ = log2(8/8) = 0, along the stripes.
    let aniso = Sampler { anisotropy: 16, ..Sampler::default() };
    assert_close(t.sample(&aniso, white, dx, dy).x, 1.0, "aniso white row");
    assert_close(t.sample(&aniso, black, dx, dy).x, 0.0, "aniso black row");
    // Same footprint with dx and dy swapped roles (major axis along y).
    let t_rot = {
        let values: Vec<f32> = (0..64 * 64).map(|i| ((i % 64 + 1) % 2) as f32).collect();
        grey(64, 64, &values)
    };
    let v_white = texel_centre(10, 31, 64, 64);
    let (dx_r, dy_r) = (Vec2::new(1.0 / 64.0, 0.0), Vec2::new(0.0, 8.0 / 64.0));
    assert_close(t_rot.sample(&aniso, v_white, dx_r, dy_r).x, 1.0, "aniso columns");
    // Capped at 4 probes: λ = log2(8/4) = 1, level 1 of 1-texel stripes is grey.
    let aniso4 = Sampler { anisotropy: 4, ..Sampler::default() };
    assert_close(t.sample(&aniso4, white, dx, dy).x, 0.5, "aniso 4");
    // Anisotropy needs LinearMipmapLinear.
    let lmn = Sampler { anisotropy: 16, min_filter: MinFilter::LinearMipmapNearest, ..Sampler::default() };
    assert_close(t.sample(&lmn, white, dx, dy).x, 0.5, "no aniso with mipmap-nearest");
}

#[test]
fn anisotropic_on_an_isotropic_footprint_is_trilinear() {
    let t = hashed(64, 64);
    let aniso = Sampler { anisotropy: 16, ..Sampler::default() };
    let uv = Vec2::new(0.3, 0.6);
    let (dx, dy) = (Vec2::new(2.5 / 64.0, 0.0), Vec2::new(0.0, 2.5 / 64.0));
    assert_eq!(t.sample(&aniso, uv, dx, dy), t.sample(&Sampler::default(), uv, dx, dy));
}

#[test]
fn anisotropic_probes_tile_the_major_axis() {
    // Stripes along v (vary in u), footprint 2 texels along u: N = 2 probes at
    // λ = 0, at u ± 0.5 texel: from texel centre 10 they land on texel edges,
    // each a 50/50 blend, so the average is 0.5; a single probe would read 1.
    let values: Vec<f32> = (0..64 * 64).map(|i| ((i % 64 + 1) % 2) as f32).collect();
    let t = grey(64, 64, &values);
    let aniso = Sampler { anisotropy: 16, ..Sampler::default() };
    let uv = texel_centre(10, 5, 64, 64);
    let got = t.sample(&aniso, uv, Vec2::new(2.0 / 64.0, 0.0), Vec2::new(0.0, 1.0 / 64.0));
    assert_close(got.x, 0.5, "two probes");
}

#[test]
fn texture_map_applies_the_uv_transform() {
    let tex = Arc::new(hashed(4, 4));
    let sampler = Sampler::default().with_wrap(Wrap::Repeat);
    let map = TextureMap {
        texture: tex.clone(),
        sampler,
        transform: UvTransform { repeat: Vec2::splat(2.0), ..UvTransform::default() },
        channel: 0,
    };
    let (uv, dx, dy) = (Vec2::new(0.75, 0.3), Vec2::new(0.1, 0.0), Vec2::new(0.0, 0.05));
    let want = tex.sample(&sampler, Vec2::new(1.5, 0.6), dx * 2.0, dy * 2.0);
    assert_eq!(map.sample(uv, dx, dy), want);
    // Identity transform samples directly.
    let plain = TextureMap::new(tex.clone());
    assert_eq!(plain.sample(uv, dx, dy), tex.sample(&Sampler::default(), uv, dx, dy));
}

#[test]
fn non_finite_inputs_give_finite_colours() {
    let t = hashed(16, 8);
    let bad = [f32::NAN, f32::INFINITY, f32::NEG_INFINITY, 1e30, -1e30, f32::MAX];
    let mut samplers = Vec::new();
    for min in [
        MinFilter::Nearest,
        MinFilter::Linear,
        MinFilter::NearestMipmapNearest,
        MinFilter::LinearMipmapNearest,
        MinFilter::NearestMipmapLinear,
        MinFilter::LinearMipmapLinear,
    ] {
        for mag in [MagFilter::Nearest, MagFilter::Linear] {
            for wrap in [Wrap::Repeat, Wrap::Clamp, Wrap::Mirror] {
                for anisotropy in [0, 1, 16, 1000] {
                    samplers.push(Sampler { wrap_s: wrap, wrap_t: wrap, mag_filter: mag, min_filter: min, anisotropy });
                }
            }
        }
    }
    for s in &samplers {
        for &x in &bad {
            let uv = Vec2::new(x, 0.5);
            for d in [Z, Vec2::new(x, 0.0), Vec2::new(0.1, x), Vec2::splat(x)] {
                assert!(t.sample(s, uv, d, Z).is_finite(), "{s:?} {x}");
                assert!(t.sample(s, Vec2::splat(0.3), d, Vec2::new(0.01, 0.0)).is_finite());
                assert!(t.sample(s, Vec2::new(0.5, x), Z, d).is_finite());
            }
        }
    }
}

#[test]
fn invalid_sizes_are_errors() {
    assert_eq!(Texture::from_rgba8(0, 4, &[], ColorSpace::Srgb), Err(TextureError::ZeroSize { width: 0, height: 4 }));
    assert_eq!(Texture::from_linear_rgba(3, 0, Vec::new()), Err(TextureError::ZeroSize { width: 3, height: 0 }));
    assert_eq!(
        Texture::from_rgba8(2, 2, &[0; 15], ColorSpace::Linear),
        Err(TextureError::BufferLength { width: 2, height: 2, expected: 16, actual: 15 })
    );
    assert_eq!(
        Texture::from_linear_rgba(2, 2, vec![Vec4::ZERO; 5]),
        Err(TextureError::BufferLength { width: 2, height: 2, expected: 4, actual: 5 })
    );
    assert_eq!(
        Texture::from_rgba8(16385, 1, &[], ColorSpace::Srgb),
        Err(TextureError::TooLarge { width: 16385, height: 1, max: 16384 })
    );
    let err = Texture::from_linear_rgba(1, 16385, Vec::new()).unwrap_err();
    assert!(err.to_string().contains("16384"), "{err}");
    assert!(Texture::from_linear_rgba(16384, 1, vec![Vec4::ONE; 16384]).is_ok());
}
