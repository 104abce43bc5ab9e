//! Same bytes on every instruction-set path: each demo scene (and the race
//! benchmark scene) rendered by the binary on every path this CPU supports,
//! chosen by `--simd` and by `CHIARO_SIMD`, with 1 and 2 threads, gives the
//! same PNG, colour pass, depth and uv; an unsupported or unknown path is refused.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

use chiaro::Isa;

fn chiaro() -> Command {
    Command::new(env!("CARGO_BIN_EXE_chiaro"))
}

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().unwrap()
}

fn out_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("chiaro-simd-{name}-{}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    dir
}

/// Renders `scene` small and returns the bytes of the image and its passes.
fn render(scene: &Path, dir: &Path, tag: &str, simd: &str, by_env: bool, threads: usize) -> Vec<Vec<u8>> {
    let png = dir.join(format!("{tag}.png"));
    let color = dir.join(format!("{tag}-color.npy"));
    let depth = dir.join(format!("{tag}-depth.npy"));
    let uv = dir.join(format!("{tag}-uv.npy"));
    let mut cmd = chiaro();
    cmd.arg("render").arg(scene).arg("-o").arg(&png);
    cmd.args(["--width", "240", "--height", "136", "--threads", &threads.to_string()]);
    for (name, path) in [("color", &color), ("depth", &depth), ("uv", &uv)] {
        cmd.arg("--aov").arg(format!("{name}={}", path.display()));
    }
    if by_env {
        cmd.env("CHIARO_SIMD", simd);
    } else {
        cmd.env_remove("CHIARO_SIMD").args(["--simd", simd]);
    }
    let out = cmd.output().unwrap();
    assert!(out.status.success(), "{tag}: {}", String::from_utf8_lossy(&out.stderr));
    [png, color, depth, uv].iter().map(|p| fs::read(p).unwrap()).collect()
}

#[test]
fn every_path_and_thread_count_gives_the_same_bytes() {
    let root = repo();
    let mut scenes: Vec<PathBuf> = ["checker-floor", "primitives", "shadows", "stone-wall", "glass"]
        .iter()
        .map(|n| root.join("examples").join(format!("{n}.toml")))
        .collect();
    let race = root.join("bench/race.toml");
    if race.exists() {
        scenes.push(race);
    }
    let paths = Isa::available();
    assert!(paths.contains(&Isa::Scalar));
    for scene in &scenes {
        let name = scene.file_stem().unwrap().to_string_lossy().into_owned();
        let dir = out_dir(&name);
        let reference = render(scene, &dir, "scalar-1", "scalar", false, 1);
        for isa in &paths {
            for threads in [1, 2] {
                for by_env in [false, true] {
                    let tag = format!("{isa}-{threads}-{by_env}");
                    let got = render(scene, &dir, &tag, &isa.to_string(), by_env, threads);
                    for (k, (a, b)) in got.iter().zip(&reference).enumerate() {
                        assert!(a == b, "{name}: output {k} on {tag} differs from scalar with 1 thread");
                    }
                }
            }
        }
        let _ = fs::remove_dir_all(&dir);
    }
}

#[test]
fn unknown_and_unsupported_paths_are_refused_and_write_nothing() {
    let root = repo();
    let scene = root.join("examples/stone-wall.toml");
    let dir = out_dir("refuse");
    let png = dir.join("x.png");
    let out = chiaro().arg("render").arg(&scene).arg("-o").arg(&png).args(["--simd", "sse9"]).output().unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("unknown SIMD path 'sse9'"));
    let out = chiaro().arg("render").arg(&scene).arg("-o").arg(&png).env("CHIARO_SIMD", "neon9").output().unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("CHIARO_SIMD=neon9"));
    for isa in [Isa::Avx2, Isa::Avx512] {
        if isa.supported() {
            continue;
        }
        let out =
            chiaro().arg("render").arg(&scene).arg("-o").arg(&png).args(["--simd", &isa.to_string()]).output().unwrap();
        assert!(!out.status.success());
        assert!(String::from_utf8_lossy(&out.stderr).contains("does not support"));
    }
    assert!(!png.exists());
    let _ = fs::remove_dir_all(&dir);
}
