//! The SIMD layer of the shade stage: a small lane type ([`vector`]), vector
//! maths from polynomials ([`math`]) and the choice of instruction set.
//!
//! The packet kernels are written once, generic over the lane count, and
//! compiled three times: for the build's baseline target (`Scalar`, 4 lanes;
//! SSE on x86-64), for AVX2 (8 lanes) and for AVX-512 (16 lanes), chosen at run
//! time from what the CPU supports (`is_x86_feature_detected!`), so the
//! release binary stays portable. No path uses FMA contraction and all use the
//! same polynomials, so every path, packet width and thread count produces the
//! same bytes (tests: `tests/simd_paths.rs`).

pub mod math;
pub mod vector;

use std::fmt;
use std::str::FromStr;

/// Which instruction set the packet kernels run on.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum SimdPath {
    /// AVX2 where the CPU has it, else scalar ([`Isa::best`]), unless the
    /// `CHIARO_SIMD` environment variable names a path.
    #[default]
    Auto,
    /// The build's baseline target (4 lanes).
    Scalar,
    /// AVX2 (8 lanes).
    Avx2,
    /// AVX-512 F/BW/DQ/VL (16 lanes).
    Avx512,
}

/// A resolved path: one the running CPU can execute.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Isa {
    /// Portable code for the build's baseline target, 4 lanes.
    Scalar,
    /// AVX2 kernels, 8 lanes (the CPU must also have FMA, BMI1/2, LZCNT, POPCNT).
    Avx2,
    /// AVX-512 F/BW/DQ/VL kernels, 16 lanes.
    Avx512,
}

impl Isa {
    /// Lanes per packet on this path.
    pub fn lanes(self) -> usize {
        match self {
            Isa::Scalar => 4,
            Isa::Avx2 => 8,
            Isa::Avx512 => 16,
        }
    }

    /// Whether the running CPU can execute this path. Asked per texture
    /// packet and per shadow gather, so the answer is cached in one relaxed
    /// atomic load.
    #[inline]
    pub fn supported(self) -> bool {
        use std::sync::atomic::{AtomicU8, Ordering};
        // Bit 0: known; bit 1: AVX2 family; bit 2: AVX-512 family.
        static FEATURES: AtomicU8 = AtomicU8::new(0);
        let mut f = FEATURES.load(Ordering::Relaxed);
        if f == 0 {
            f = detect_features();
            FEATURES.store(f, Ordering::Relaxed);
        }
        match self {
            Isa::Scalar => true,
            Isa::Avx2 => f & 2 != 0,
            Isa::Avx512 => f & 4 != 0,
        }
    }

    /// Every path the running CPU supports, scalar first.
    pub fn available() -> Vec<Isa> {
        [Isa::Scalar, Isa::Avx2, Isa::Avx512].into_iter().filter(|i| i.supported()).collect()
    }

    /// The path `auto` takes: AVX2 where the CPU has it, else scalar. AVX-512
    /// is chosen only when asked for: on the machines measured
    /// (docs/benchmarks.md) its 16-lane packets were slower than AVX2's 8,
    /// since more packets are partial on small triangles and the per-lane
    /// texel fetches do not get wider.
    pub fn best() -> Isa {
        if Isa::Avx2.supported() { Isa::Avx2 } else { Isa::Scalar }
    }
}

/// The feature bits of [`Isa::supported`]: every feature the kernels are
/// compiled with (`#[target_feature]` in shade/packet.rs, texture/sample_simd.rs
/// and color.rs) must be present.
#[cold]
fn detect_features() -> u8 {
    #[cfg(target_arch = "x86_64")]
    {
        let avx2 = detect_avx2_family();
        let avx512 = avx2
            && std::arch::is_x86_feature_detected!("avx512f")
            && std::arch::is_x86_feature_detected!("avx512bw")
            && std::arch::is_x86_feature_detected!("avx512dq")
            && std::arch::is_x86_feature_detected!("avx512vl");
        1 | if avx2 { 2 } else { 0 } | if avx512 { 4 } else { 0 }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        1
    }
}

#[cfg(target_arch = "x86_64")]
fn detect_avx2_family() -> bool {
    std::arch::is_x86_feature_detected!("avx2")
        && std::arch::is_x86_feature_detected!("fma")
        && std::arch::is_x86_feature_detected!("bmi1")
        && std::arch::is_x86_feature_detected!("bmi2")
        && std::arch::is_x86_feature_detected!("lzcnt")
        && std::arch::is_x86_feature_detected!("popcnt")
}

impl fmt::Display for SimdPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            SimdPath::Auto => "auto",
            SimdPath::Scalar => "scalar",
            SimdPath::Avx2 => "avx2",
            SimdPath::Avx512 => "avx512",
        })
    }
}

impl fmt::Display for Isa {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        SimdPath::from(*self).fmt(f)
    }
}

impl From<Isa> for SimdPath {
    fn from(i: Isa) -> SimdPath {
        match i {
            Isa::Scalar => SimdPath::Scalar,
            Isa::Avx2 => SimdPath::Avx2,
            Isa::Avx512 => SimdPath::Avx512,
        }
    }
}

/// Why a path cannot be used.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SimdError {
    /// A path name that is not `auto`, `scalar`, `avx2` or `avx512` (the name given).
    #[error("unknown SIMD path '{0}' (expected auto, scalar, avx2 or avx512)")]
    Unknown(String),
    /// The `CHIARO_SIMD` environment variable holds an unknown path name (its value).
    #[error("CHIARO_SIMD={0}: unknown SIMD path (expected auto, scalar, avx2 or avx512)")]
    Environment(String),
    /// The path asked for, and the paths this CPU supports, comma-separated.
    #[error("this CPU does not support the {0} path (available: {1})")]
    Unsupported(SimdPath, String),
}

impl FromStr for SimdPath {
    type Err = SimdError;
    fn from_str(s: &str) -> Result<Self, SimdError> {
        match s.trim().to_ascii_lowercase().as_str() {
            "auto" | "" => Ok(SimdPath::Auto),
            "scalar" => Ok(SimdPath::Scalar),
            "avx2" => Ok(SimdPath::Avx2),
            "avx512" | "avx-512" => Ok(SimdPath::Avx512),
            _ => Err(SimdError::Unknown(s.to_string())),
        }
    }
}

impl SimdPath {
    /// The path to run: an explicit request must be supported; `Auto` reads
    /// `CHIARO_SIMD` (same names) and otherwise takes the best path.
    pub fn resolve(self) -> Result<Isa, SimdError> {
        let requested = match self {
            SimdPath::Auto => match std::env::var("CHIARO_SIMD") {
                Ok(v) => v.parse::<SimdPath>().map_err(|_| SimdError::Environment(v))?,
                Err(_) => SimdPath::Auto,
            },
            p => p,
        };
        let isa = match requested {
            SimdPath::Auto => return Ok(Isa::best()),
            SimdPath::Scalar => Isa::Scalar,
            SimdPath::Avx2 => Isa::Avx2,
            SimdPath::Avx512 => Isa::Avx512,
        };
        if !isa.supported() {
            let names: Vec<String> = Isa::available().iter().map(|i| i.to_string()).collect();
            return Err(SimdError::Unsupported(requested, names.join(", ")));
        }
        Ok(isa)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_scalar_is_always_there() {
        for p in [SimdPath::Auto, SimdPath::Scalar, SimdPath::Avx2, SimdPath::Avx512] {
            assert_eq!(p.to_string().parse::<SimdPath>(), Ok(p));
        }
        assert!(matches!("sse9".parse::<SimdPath>(), Err(SimdError::Unknown(_))));
        assert_eq!(SimdPath::Scalar.resolve(), Ok(Isa::Scalar));
        assert_eq!(Isa::available()[0], Isa::Scalar);
    }
}
