//! What a job asks for: the scene, the outputs and `chiaro render`'s options
//! under their long names (`"no-shadows"`; `"no_shadows"` is accepted too).
//! One JSON object per line of a jobs file is one [`JobSpec`].

use std::path::{Path, PathBuf};

use anyhow::{Result, bail};
use serde::Deserialize;

/// One render job. Paths: `scene` and `environment` relative to the jobs
/// file (the current folder for `chiaro render`), outputs relative to the
/// output folder (`-o OUT/` of `chiaro batch`).
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
pub struct JobSpec {
    /// A scene file (.toml, .json) or a model (.gltf, .glb, .obj).
    pub scene: PathBuf,
    /// The colour image; `%04d` (any `%0Nd` or `%d`) is the view number.
    /// With several views and no `%d`, `_0000`, `_0001`, ... go before the
    /// extension. Default: the scene's file name with `.png`.
    #[serde(default)]
    pub output: Option<PathBuf>,
    /// Image width in pixels [default: the scene's, else 960].
    #[serde(default)]
    pub width: Option<u32>,
    /// Image height in pixels [default: the scene's, else 540].
    #[serde(default)]
    pub height: Option<u32>,
    /// Samples per pixel: 1, 4, 8 or 16.
    #[serde(default)]
    pub samples: Option<u32>,
    /// Affine (screen-space) attribute interpolation.
    #[serde(default)]
    pub affine: bool,
    /// No shadows, whatever the scene says.
    #[serde(default, alias = "no_shadows")]
    pub no_shadows: bool,
    /// Shadow filter: basic, pcf, pcf-soft, vsm or pcss.
    #[serde(default, alias = "shadow_type")]
    pub shadow_type: Option<String>,
    /// Render passes: name (color, depth, uv, normal, object_id, albedo,
    /// shadow, light_depth.K) to a path pattern (.npy, .exr or .png), as
    /// `--aov NAME=PATH` gives them; views number the paths as `output`.
    #[serde(default, deserialize_with = "pass_map")]
    pub passes: Vec<(String, PathBuf)>,
    /// A JSON file describing the render and each view (`.json`), or one
    /// JSON line per view (`.jsonl`).
    #[serde(default)]
    pub metadata: Option<PathBuf>,
    /// Render the scene's camera of this name (`[[cameras]]`, a glTF camera).
    #[serde(default)]
    pub camera: Option<String>,
    /// Render every named camera, one view each.
    #[serde(default, alias = "all_cameras")]
    pub all_cameras: bool,
    /// Render N views evenly around the target (360°/N apart in azimuth).
    #[serde(default)]
    pub orbit: Option<u32>,
    /// Distance of the camera from its target.
    #[serde(default)]
    pub radius: Option<f32>,
    /// Bare model: named view (front, back, left, right, top, bottom).
    #[serde(default)]
    pub view: Option<String>,
    /// Degrees around the vertical axis, added to the view.
    #[serde(default)]
    pub azimuth: Option<f32>,
    /// Degrees above the horizon, in [-90, 90].
    #[serde(default)]
    pub elevation: Option<f32>,
    /// Bare model: vertical field of view in degrees.
    #[serde(default)]
    pub fov: Option<f32>,
    /// Bare model: a shadow-catching ground plane.
    #[serde(default)]
    pub ground: bool,
    /// RGBA PNG with alpha 0 where nothing was drawn.
    #[serde(default)]
    pub transparent: bool,
    /// Background colour, "#rrggbb" (sRGB).
    #[serde(default)]
    pub background: Option<String>,
    /// Let asset URIs point outside the asset's folder.
    #[serde(default, alias = "allow_outside_paths")]
    pub allow_outside_paths: bool,
    /// Memory budget: "4G", "512M" or bytes [default: 4G].
    #[serde(default, alias = "max_memory", deserialize_with = "memory")]
    pub max_memory: Option<u64>,
    /// Environment light: "neutral", "none" or an equirectangular .hdr path.
    #[serde(default)]
    pub environment: Option<String>,
    /// Tone mapping: none, aces, agx, neutral, reinhard.
    #[serde(default, alias = "tone_mapping")]
    pub tone_mapping: Option<String>,
    /// Exposure multiplier before tone mapping, ≥ 0.
    #[serde(default)]
    pub exposure: Option<f32>,
    /// glTF model: the animation to pose, by name (or by index where no
    /// animation has that name) [default with `time`: the first].
    #[serde(default, deserialize_with = "name_or_index")]
    pub animation: Option<String>,
    /// glTF model: seconds into the animation [default with `animation`: 0;
    /// without either, the rest pose].
    #[serde(default)]
    pub time: Option<f32>,
    /// glTF model: "START:END" seconds rendered as `frames` views, END included.
    #[serde(default, alias = "time_range")]
    pub time_range: Option<String>,
    /// How many frames `time_range` renders.
    #[serde(default)]
    pub frames: Option<u32>,
    /// glTF model: the KHR_materials_variants variant, by name.
    #[serde(default)]
    pub variant: Option<String>,
}

/// The default memory budget (`--max-memory`).
pub const DEFAULT_MAX_MEMORY: u64 = 4 << 30;

/// The most views one job may ask for (an orbit's N).
pub const MAX_VIEWS: u32 = 100_000;

impl JobSpec {
    /// Parses one line of a jobs file.
    pub fn from_json(line: &str) -> Result<JobSpec> {
        let spec: JobSpec = serde_json::from_str(line).map_err(|e| {
            // The caller names the line; serde_json's "line 1" would mislead.
            let text = e.to_string();
            let message = text.rsplit_once(" at line ").map_or(text.as_str(), |(m, _)| m);
            anyhow::anyhow!("{message} (column {})", e.column())
        })?;
        if spec.scene.as_os_str().is_empty() {
            bail!("\"scene\" must name a scene file or a model");
        }
        Ok(spec)
    }

    /// How many views the job renders, when that is known without loading
    /// the scene (all but `--all-cameras`).
    pub fn view_count(&self) -> Option<usize> {
        match (self.all_cameras, self.orbit, self.frames) {
            (true, _, _) => None,
            (false, Some(n), _) | (false, None, Some(n)) => Some(n as usize),
            (false, None, None) => Some(1),
        }
    }

    /// The times of `time_range`'s frames: START + (END - START)·i/(N - 1),
    /// END included (START alone for one frame); None without a range.
    pub fn frame_times(&self) -> Result<Option<Vec<f32>>> {
        let Some(range) = &self.time_range else { return Ok(None) };
        let bad = || anyhow::anyhow!("--time-range {range}: expected START:END in seconds, e.g. 0:2.5");
        let (a, b) = range.split_once(':').ok_or_else(bad)?;
        let (start, end): (f32, f32) = (a.trim().parse().map_err(|_| bad())?, b.trim().parse().map_err(|_| bad())?);
        if !(start.is_finite() && end.is_finite() && start >= 0.0 && end >= start) {
            bail!("--time-range {range}: need finite seconds with 0 <= START <= END");
        }
        let Some(n) = self.frames else { bail!("--time-range {range} needs --frames N, the number of frames") };
        if !(1..=MAX_VIEWS).contains(&n) {
            bail!("--frames {n}: the number of frames must be in 1..={MAX_VIEWS}");
        }
        let (s, e) = (f64::from(start), f64::from(end));
        Ok(Some(
            (0..n)
                .map(|i| if n == 1 { start } else { (s + (e - s) * f64::from(i) / f64::from(n - 1)) as f32 })
                .collect(),
        ))
    }

    /// Whether the job poses a glTF (an animation, a time, a range or a variant).
    pub fn poses(&self) -> bool {
        self.animation.is_some() || self.time.is_some() || self.time_range.is_some() || self.variant.is_some()
    }

    /// The glTF pose of the job at `time` (its `time` when None).
    pub fn pose_request(&self, time: Option<f32>) -> crate::gltf::PoseRequest {
        crate::gltf::PoseRequest {
            animation: self.animation.clone().map(crate::gltf::AnimationRef::Name),
            time: time.or(self.time),
            variant: self.variant.clone(),
        }
    }

    /// The memory budget.
    pub fn memory_limit(&self) -> u64 {
        self.max_memory.unwrap_or(DEFAULT_MAX_MEMORY)
    }

    /// Checks the options that need no scene: values in range, combinations
    /// that mean something, output extensions.
    pub fn validate(&self) -> Result<()> {
        if let Some(n) = self.orbit
            && !(1..=MAX_VIEWS).contains(&n)
        {
            bail!("--orbit {n}: the number of views must be in 1..={MAX_VIEWS}");
        }
        if let Some(r) = self.radius
            && !(r.is_finite() && r > 0.0)
        {
            bail!("--radius {r}: must be a positive distance");
        }
        if let Some(t) = self.time
            && !(t.is_finite() && t >= 0.0)
        {
            bail!("--time {t}: must be a finite number of seconds, >= 0");
        }
        if self.frames.is_some() && self.time_range.is_none() {
            bail!("--frames needs --time-range START:END");
        }
        self.frame_times()?;
        if self.time_range.is_some() && self.time.is_some() {
            bail!("--time and --time-range both set the time: give one of them");
        }
        let chosen = [
            ("--orbit", self.orbit.is_some()),
            ("--camera", self.camera.is_some()),
            ("--all-cameras", self.all_cameras),
        ];
        if let Some(r) = &self.time_range
            && let Some(other) = chosen.iter().find(|c| c.1 && c.0 != "--camera")
        {
            bail!("--time-range {r} and {} both make several views: give one of them", other.0);
        }
        let given: Vec<_> = chosen.iter().filter(|c| c.1).map(|c| c.0).collect();
        if given.len() > 1 {
            bail!("{} choose the views in different ways: give one of them", given.join(" and "));
        }
        if let Some(a) = self.azimuth
            && !a.is_finite()
        {
            bail!("--azimuth {a}: must be a finite number of degrees");
        }
        if let Some(e) = self.elevation
            && !(-90.0..=90.0).contains(&e)
        {
            bail!("--elevation {e}: must be in [-90, 90] degrees (90 looks straight down)");
        }
        if let Some(f) = self.fov
            && !(f > 0.0 && f < 180.0)
        {
            bail!("--fov {f}: the vertical field of view must be in (0, 180) degrees");
        }
        if let Some(s) = self.samples
            && ![1, 4, 8, 16].contains(&s)
        {
            bail!("--samples {s}: must be 1, 4, 8 or 16");
        }
        for (name, side) in [("--width", self.width), ("--height", self.height)] {
            if let Some(v) = side
                && !(1..=chiaro::MAX_IMAGE_SIDE).contains(&v)
            {
                bail!("{name} {v}: must be a whole number of pixels in 1..={}", chiaro::MAX_IMAGE_SIDE);
            }
        }
        if let Some(m) = &self.metadata {
            let ext = m.extension().and_then(|e| e.to_str());
            if !matches!(ext, Some("json" | "jsonl")) {
                bail!("--metadata '{}': must end in .json (one document) or .jsonl (a line per view)", m.display());
            }
        }
        for (name, pattern) in &self.passes {
            super::run::parse_pass(name, pattern)?;
        }
        let output = self.output_pattern();
        super::OutputFormat::of(&output, "output")?;
        if self.transparent && !output.extension().is_some_and(|e| e.eq_ignore_ascii_case("png")) {
            bail!("--transparent needs a .png output (RGBA), not '{}'", output.display());
        }
        Ok(())
    }

    /// The colour output's path pattern.
    pub fn output_pattern(&self) -> PathBuf {
        self.output
            .clone()
            .unwrap_or_else(|| PathBuf::from(self.scene.file_stem().unwrap_or_default()).with_extension("png"))
    }
}

/// The path of view `i` of `n` for a pattern: `%0Nd` / `%d` replaced by `i`;
/// without one and with several views, `_{i:04}` before the extension.
pub fn view_path(pattern: &Path, i: usize, n: usize) -> PathBuf {
    let text = pattern.to_string_lossy();
    if let Some(start) = text.find('%') {
        let rest = &text[start + 1..];
        let digits: String = rest.chars().take_while(|c| c.is_ascii_digit()).collect();
        if rest[digits.len()..].starts_with('d') {
            let width: usize = digits.trim_start_matches('0').parse().unwrap_or(0);
            let number = format!("{i:0width$}");
            return PathBuf::from(format!("{}{number}{}", &text[..start], &rest[digits.len() + 1..]));
        }
    }
    if n <= 1 {
        return pattern.to_path_buf();
    }
    let stem = pattern.file_stem().unwrap_or_default().to_string_lossy();
    let name = match pattern.extension() {
        Some(ext) => format!("{stem}_{i:04}.{}", ext.to_string_lossy()),
        None => format!("{stem}_{i:04}"),
    };
    pattern.with_file_name(name)
}

/// `"passes": {"depth": "d_%04d.npy", ...}` in name order.
fn pass_map<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Vec<(String, PathBuf)>, D::Error> {
    let map = std::collections::BTreeMap::<String, PathBuf>::deserialize(d)?;
    Ok(map.into_iter().collect())
}

/// `"animation": "Walk"` or an index, `"animation": 2`.
fn name_or_index<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<String>, D::Error> {
    #[derive(Deserialize)]
    #[serde(untagged)]
    enum Which {
        Index(u64),
        Name(String),
    }
    Ok(Some(match Which::deserialize(d)? {
        Which::Index(i) => i.to_string(),
        Which::Name(n) => n,
    }))
}

/// `"max-memory": "4G"` or a number of bytes.
fn memory<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<u64>, D::Error> {
    #[derive(Deserialize)]
    #[serde(untagged)]
    enum Size {
        Bytes(u64),
        Text(String),
    }
    match Size::deserialize(d)? {
        Size::Bytes(b) => Ok(Some(b)),
        Size::Text(t) => crate::memory_budget::parse_size(&t).map(Some).map_err(serde::de::Error::custom),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn view_paths_number_views() {
        let p = |s: &str, i, n| view_path(Path::new(s), i, n).display().to_string();
        assert_eq!(p("out/v_%04d.png", 7, 10), "out/v_0007.png");
        assert_eq!(p("v%d.npy", 12, 20), "v12.npy");
        assert_eq!(p("v%3d.npy", 5, 20), "v005.npy");
        assert_eq!(p("a/out.png", 3, 4), "a/out_0003.png");
        assert_eq!(p("a/out.png", 0, 1), "a/out.png");
        assert_eq!(p("a/out_%04d.png", 0, 1), "a/out_0000.png");
        // A % that is not a number pattern is kept.
        assert_eq!(p("100%.png", 1, 2), "100%_0001.png");
    }

    #[test]
    fn jobs_parse_with_long_names_and_refuse_unknown_keys() {
        let j = JobSpec::from_json(
            r#"{"scene": "m.glb", "output": "a_%04d.png", "orbit": 8, "no-shadows": true, "shadow_type": "vsm",
                "passes": {"depth": "d_%04d.npy"}, "max-memory": "1G"}"#,
        )
        .unwrap();
        assert_eq!(j.orbit, Some(8));
        assert!(j.no_shadows);
        assert_eq!(j.shadow_type.as_deref(), Some("vsm"));
        assert_eq!(j.passes, vec![("depth".to_string(), PathBuf::from("d_%04d.npy"))]);
        assert_eq!(j.memory_limit(), 1 << 30);
        let e = JobSpec::from_json(r#"{"scene": "m.glb", "orbits": 8}"#).unwrap_err().to_string();
        assert!(e.contains("unknown field `orbits`"), "{e}");
        let e = JobSpec::from_json(r#"{"output": "a.png"}"#).unwrap_err().to_string();
        assert!(e.contains("missing field `scene`"), "{e}");
    }

    #[test]
    fn animation_keys_parse_and_frames_include_both_ends() {
        let j =
            JobSpec::from_json(r#"{"scene": "m.glb", "time-range": "0:1.5", "frames": 4, "animation": 2}"#).unwrap();
        assert_eq!(j.animation.as_deref(), Some("2"));
        assert_eq!(j.view_count(), Some(4));
        assert_eq!(j.frame_times().unwrap(), Some(vec![0.0, 0.5, 1.0, 1.5]));
        j.validate().unwrap();
        let one = JobSpec { frames: Some(1), time_range: Some("2:3".into()), ..j.clone() };
        assert_eq!(one.frame_times().unwrap(), Some(vec![2.0]));
        let j = JobSpec::from_json(r#"{"scene": "m.glb", "animation": "Walk", "time": 0.5}"#).unwrap();
        assert_eq!(j.pose_request(None).time, Some(0.5));
        assert_eq!(j.pose_request(Some(2.0)).time, Some(2.0));
        for (range, frames, message) in [
            ("1", Some(2), "expected START:END"),
            ("a:b", Some(2), "expected START:END"),
            ("-1:2", Some(2), "0 <= START <= END"),
            ("0:inf", Some(2), "0 <= START <= END"),
            ("0:1", Some(0), "--frames 0"),
            ("0:1", None, "needs --frames"),
        ] {
            let j = JobSpec { scene: "m.glb".into(), time_range: Some(range.into()), frames, ..JobSpec::default() };
            let e = j.validate().unwrap_err().to_string();
            assert!(e.contains(message), "{range} {frames:?}: {e}");
        }
    }

    #[test]
    fn conflicting_view_choices_are_refused() {
        let j = JobSpec { scene: "s.toml".into(), orbit: Some(4), all_cameras: true, ..JobSpec::default() };
        let e = j.validate().unwrap_err().to_string();
        assert!(e.contains("--orbit and --all-cameras"), "{e}");
        let j = JobSpec { scene: "s.toml".into(), orbit: Some(0), ..JobSpec::default() };
        assert!(j.validate().unwrap_err().to_string().contains("--orbit 0"));
    }
}
