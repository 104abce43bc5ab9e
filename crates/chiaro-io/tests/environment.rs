//! Radiance `.hdr` files written here byte by byte (flat and run-length
//! scanlines), and `[environment] background = true` showing them where
//! nothing is drawn.

use std::path::PathBuf;

use chiaro_io::hdr::read_hdr;
use chiaro_io::scene_file::load_scene;
use glam::Vec3;

fn tmp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("chiaro-env-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn header(width: usize, height: usize) -> Vec<u8> {
    format!("#?RADIANCE\n# written by a test\nFORMAT=32-bit_rle_rgbe\n\n-Y {height} +X {width}\n").into_bytes()
}

/// One new-style run-length scanline: per channel, runs of `(128 + n, value)`
/// where a channel is constant over a run, else literal `(n, values...)`.
fn rle_scanline(pixels: &[[u8; 4]]) -> Vec<u8> {
    let w = pixels.len();
    let mut out = vec![2, 2, (w >> 8) as u8, (w & 0xff) as u8];
    for c in 0..4 {
        let mut x = 0;
        while x < w {
            let v = pixels[x][c];
            let run = pixels[x..].iter().take(127).take_while(|p| p[c] == v).count();
            if run >= 3 {
                out.extend_from_slice(&[128 + run as u8, v]);
                x += run;
            } else {
                // A literal stretch up to the next run of three (or 128 values).
                let mut end = x + 1;
                while end < w && end - x < 128 {
                    let ahead = pixels[end..].iter().take(3).take_while(|p| p[c] == pixels[end][c]).count();
                    if ahead >= 3 {
                        break;
                    }
                    end += 1;
                }
                out.push((end - x) as u8);
                out.extend(pixels[x..end].iter().map(|p| p[c]));
                x = end;
            }
        }
    }
    out
}

/// RGBE to linear as Radiance defines it: mantissa × 2^(e − 136).
fn linear(p: [u8; 4]) -> Vec3 {
    if p[3] == 0 {
        return Vec3::ZERO;
    }
    Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32) * 2f32.powi(p[3] as i32 - 136)
}

#[test]
fn hdr_reader_decodes_flat_and_run_length_files() {
    let dir = tmp_dir("read");
    // Flat (uncompressed) pixels: a width below 8 cannot be run-length encoded.
    let flat_pixels: Vec<[u8; 4]> = vec![
        [128, 64, 32, 129],
        [255, 0, 0, 128],
        [0, 0, 0, 0],
        [10, 20, 30, 140],
        [1, 2, 3, 136],
        [200, 100, 50, 130],
    ];
    let mut flat = header(3, 2);
    flat.extend(flat_pixels.iter().flatten());
    std::fs::write(dir.join("flat.hdr"), &flat).unwrap();
    let e = read_hdr(&dir.join("flat.hdr")).unwrap();
    assert_eq!((e.width, e.height), (3, 2));
    for (i, &p) in flat_pixels.iter().enumerate() {
        assert_eq!(e.texels[i], linear(p), "flat pixel {i}");
    }
    assert_eq!(e.texels[0], Vec3::new(1.0, 0.5, 0.25));

    // Run-length scanlines with both runs and literal stretches, two rows.
    let width = 20;
    let rows: Vec<Vec<[u8; 4]>> =
        (0..2)
            .map(|y| {
                (0..width)
                    .map(|x| {
                        if x < 9 {
                            [128, 64, 32, 129]
                        } else {
                            [x as u8 * 7, 3 + y as u8, 255 - x as u8, 131 + y as u8]
                        }
                    })
                    .collect()
            })
            .collect();
    let mut rle = header(width, 2);
    for row in &rows {
        rle.extend(rle_scanline(row));
    }
    // Smaller than the flat encoding: it really is run-length encoded.
    assert!(rle.len() < header(width, 2).len() + width * 2 * 4);
    std::fs::write(dir.join("rle.hdr"), &rle).unwrap();
    let e = read_hdr(&dir.join("rle.hdr")).unwrap();
    assert_eq!((e.width, e.height), (width as u32, 2));
    for (y, row) in rows.iter().enumerate() {
        for (x, &p) in row.iter().enumerate() {
            assert_eq!(e.texels[y * width + x], linear(p), "rle pixel {x},{y}");
        }
    }

    // A run past the end of the line is an error, not a panic.
    let mut bad = header(width, 1);
    bad.extend_from_slice(&[2, 2, 0, width as u8, 128 + 30, 1]);
    bad.extend_from_slice(&[0; 16]); // long enough to pass the size precheck
    std::fs::write(dir.join("bad.hdr"), &bad).unwrap();
    assert!(read_hdr(&dir.join("bad.hdr")).unwrap_err().to_string().contains("overflows"));

    // A header far larger than its data is refused before anything is reserved.
    let mut short = header(4096, 2048);
    short.extend_from_slice(&[0; 64]);
    std::fs::write(dir.join("short.hdr"), &short).unwrap();
    assert!(read_hdr(&dir.join("short.hdr")).unwrap_err().to_string().contains("truncated"));
    let huge = header(16384, 16384);
    std::fs::write(dir.join("huge.hdr"), &huge).unwrap();
    assert!(read_hdr(&dir.join("huge.hdr")).unwrap_err().to_string().contains("limit"));
    std::fs::write(dir.join("bad.hdr"), &bad).unwrap();
    assert!(read_hdr(&dir.join("bad.hdr")).unwrap_err().to_string().contains("overflows"));
}

/// An equirect sky: the upper half one colour, the lower half another.
fn two_tone_sky(width: usize, height: usize, sky: [u8; 4], ground: [u8; 4]) -> Vec<u8> {
    let mut b = header(width, height);
    for y in 0..height {
        let p = if y < height / 2 { sky } else { ground };
        b.extend(rle_scanline(&vec![p; width]));
    }
    b
}

#[test]
fn environment_background_shows_where_nothing_is_drawn() {
    let dir = tmp_dir("background");
    let (sky, ground) = ([128, 64, 32, 129], [32, 64, 128, 129]);
    std::fs::write(dir.join("sky.hdr"), two_tone_sky(64, 32, sky, ground)).unwrap();
    let scene_text = |background: bool| {
        format!(
            r##"
[renderer]
width = 32
height = 32
background = "#00ff00"
[camera]
fov = 90
position = [0, 0, 0]
look_at = [0, 0, -1]
[environment]
source = "sky.hdr"
background = {background}
[[objects]]
geometry = {{ type = "sphere", radius = 0.5 }}
material = {{ type = "basic", color = "#ffffff" }}
position = [0, 0, -4]
"##
        )
    };
    let render = |background: bool| {
        let path = dir.join(format!("s{background}.toml"));
        std::fs::write(&path, scene_text(background)).unwrap();
        let scene = load_scene(&path).unwrap();
        chiaro::Renderer::builder()
            .build()
            .and_then(|r| r.render(&scene, &scene.camera, chiaro::PassSet::default()))
            .unwrap()
    };
    let frame = render(true);
    let at = |x: usize, y: usize| frame.color[y * 32 + x];
    let near = |a: Vec3, b: Vec3| (a - b).abs().max_element() < 0.02;
    // Above the horizon the sky, below it the ground; the object where it is drawn.
    for x in [1, 8, 24, 30] {
        assert!(near(at(x, 2), linear(sky)), "top row at {x}: {} vs sky {}", at(x, 2), linear(sky));
        assert!(near(at(x, 29), linear(ground)), "bottom row at {x}: {} vs ground {}", at(x, 29), linear(ground));
    }
    assert!(near(at(16, 16), Vec3::ONE), "the white sphere: {}", at(16, 16));
    // Without `background = true` the renderer's colour shows instead.
    let plain = render(false);
    assert!(near(plain.color[2 * 32 + 1], Vec3::new(0.0, 1.0, 0.0)), "{}", plain.color[2 * 32 + 1]);
    assert!(near(plain.color[16 * 32 + 16], Vec3::ONE));
}
