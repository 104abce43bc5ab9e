//! Replays the fuzz corpus (`fuzz/corpus/TARGET/`) and every input a fuzzer
//! found (`fuzz/regressions/TARGET/`) through the same entry functions the
//! fuzz targets call (`chiaro_io::fuzz_entry`), on stable, in seconds: an
//! entry panics on a loader panic, so a returning call is a pass whether the
//! input loads or is refused.

use std::path::{Path, PathBuf};
use std::time::Instant;

use chiaro_io::SceneFormat;
use chiaro_io::fuzz_entry::{self, Outcome};

fn fuzz_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz")
}

fn entry(target: &str) -> fn(&[u8]) -> Outcome {
    match target {
        "scene_toml" => |b| fuzz_entry::scene(b, SceneFormat::Toml),
        "scene_json" => |b| fuzz_entry::scene(b, SceneFormat::Json),
        "gltf" => fuzz_entry::gltf,
        "obj_mtl" => fuzz_entry::obj_mtl,
        "image" => fuzz_entry::image,
        "hdr" => fuzz_entry::hdr,
        "render" => fuzz_entry::render,
        other => panic!("fuzz/{other}: no entry function for this target"),
    }
}

/// Every file under `fuzz/KIND/TARGET/`, by target, sorted.
fn inputs(kind: &str) -> Vec<(String, PathBuf)> {
    let mut out = Vec::new();
    let Ok(targets) = std::fs::read_dir(fuzz_dir().join(kind)) else { return out };
    for t in targets.flatten() {
        let target = t.file_name().to_string_lossy().into_owned();
        for f in std::fs::read_dir(t.path()).unwrap().flatten() {
            if f.file_type().unwrap().is_file() {
                out.push((target.clone(), f.path()));
            }
        }
    }
    out.sort();
    out
}

fn replay(kind: &str) -> usize {
    let all = inputs(kind);
    for (target, path) in &all {
        let bytes = std::fs::read(path).unwrap();
        let start = Instant::now();
        let run = std::panic::catch_unwind(|| entry(target)(&bytes));
        assert!(run.is_ok(), "{}: the {target} entry panicked", path.display());
        // The fuzzers' timeout is 20 s; a replayed input must stay far below it.
        let took = start.elapsed().as_secs_f64();
        assert!(took < 5.0, "{}: took {took:.1} s", path.display());
    }
    all.len()
}

#[test]
fn the_seed_corpus_replays_without_a_panic() {
    let n = replay("corpus");
    // Every target has seeds (fuzz/make_seeds.py writes them).
    assert!(n >= 40, "only {n} corpus files under {}", fuzz_dir().display());
    for target in ["scene_toml", "scene_json", "gltf", "obj_mtl", "image", "hdr", "render"] {
        assert!(fuzz_dir().join("corpus").join(target).is_dir(), "no seeds for {target}");
    }
}

#[test]
fn every_fuzz_finding_replays_without_a_panic() {
    assert!(replay("regressions") >= 1);
}

#[test]
fn the_seeds_mostly_load() {
    // The seeds are real files: nearly all must load, or the corpus exercises
    // only the refusals (a render seed may still be refused for its paths).
    for target in ["gltf", "obj_mtl", "image", "hdr"] {
        let files: Vec<_> = inputs("corpus").into_iter().filter(|(t, _)| t == target).collect();
        // One pass, so the count and the errors describe the same loads.
        let results: Vec<_> = files.iter().map(|(_, p)| entry(target)(&std::fs::read(p).unwrap())).collect();
        let loaded = results.iter().filter(|r| r.is_ok()).count();
        let errors: Vec<String> = results.into_iter().filter_map(|r| r.err()).collect();
        assert_eq!(loaded, files.len(), "{target}: only {loaded} of {} seeds load: {errors:?}", files.len());
    }
}
