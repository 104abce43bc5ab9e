//! Value types of the scene file that need their own parsing: colours, vectors,
//! and numbers with ranges. Checks run while deserializing, so the TOML/JSON
//! parser attaches the line and column of the offending value to the message.

use std::fmt;

use glam::{Vec2, Vec3};
use serde::Deserialize;
use serde::de::{self, Deserializer, SeqAccess, Visitor};

/// A colour: `"#rrggbb"` (sRGB, as three.js `Color.setHex`), an integer
/// `0xrrggbb` (sRGB), or `[r, g, b]` in linear RGB (three.js `setRGB`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Color(pub Vec3);

impl<'de> Deserialize<'de> for Color {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Color;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a colour: \"#rrggbb\", 0xrrggbb, or [r, g, b] in linear 0..1")
            }
            fn visit_str<E: de::Error>(self, s: &str) -> Result<Color, E> {
                let hex = s.strip_prefix('#').or_else(|| s.strip_prefix("0x")).unwrap_or(s);
                if hex.len() != 6 || !hex.chars().all(|c| c.is_ascii_hexdigit()) {
                    return Err(E::custom(format!("colour \"{s}\" is not of the form \"#rrggbb\"")));
                }
                let v = u32::from_str_radix(hex, 16).map_err(E::custom)?;
                Ok(Color(chiaro::color::hex_to_linear(v)))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Color, E> {
                if !(0..=0xFF_FFFF).contains(&v) {
                    return Err(E::custom(format!("colour {v:#x} is outside 0x000000..=0xffffff")));
                }
                Ok(Color(chiaro::color::hex_to_linear(v as u32)))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Color, E> {
                self.visit_i64(v.min(i64::MAX as u64) as i64)
            }
            fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<Color, A::Error> {
                let [r, g, b] = finite_array::<A, 3>(seq, "colour")?;
                if [r, g, b].iter().any(|&c| c < 0.0) {
                    return Err(de::Error::custom("colour components must not be negative"));
                }
                Ok(Color(Vec3::new(r, g, b)))
            }
        }
        d.deserialize_any(V)
    }
}

fn finite_array<'de, A: SeqAccess<'de>, const N: usize>(mut seq: A, what: &str) -> Result<[f32; N], A::Error> {
    let mut out = [0f32; N];
    for (i, slot) in out.iter_mut().enumerate() {
        let v: f64 =
            seq.next_element()?.ok_or_else(|| de::Error::custom(format!("{what} needs {N} numbers, got {i}")))?;
        if !(v as f32).is_finite() {
            return Err(de::Error::custom(format!("{what} component {v} is not finite")));
        }
        *slot = v as f32;
    }
    if seq.next_element::<de::IgnoredAny>()?.is_some() {
        return Err(de::Error::custom(format!("{what} needs exactly {N} numbers")));
    }
    Ok(out)
}

/// `[x, y, z]` of finite numbers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct V3(pub Vec3);

impl<'de> Deserialize<'de> for V3 {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = V3;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("an array of 3 numbers [x, y, z]")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<V3, A::Error> {
                finite_array::<A, 3>(seq, "vector").map(|a| V3(Vec3::from_array(a)))
            }
        }
        d.deserialize_seq(V)
    }
}

/// A scale: `[x, y, z]` of finite numbers, or one number for all three
/// (uniform, as `repeat` takes one number for both axes).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Scale(pub Vec3);

impl<'de> Deserialize<'de> for Scale {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Scale;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("one number (uniform scale) or an array of 3 numbers [x, y, z]")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<Scale, A::Error> {
                finite_array::<A, 3>(seq, "scale").map(|a| Scale(Vec3::from_array(a)))
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Scale, E> {
                if !(v as f32).is_finite() {
                    return Err(E::custom(format!("{v} is not finite")));
                }
                Ok(Scale(Vec3::splat(v as f32)))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Scale, E> {
                self.visit_f64(v as f64)
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Scale, E> {
                self.visit_f64(v as f64)
            }
        }
        d.deserialize_any(V)
    }
}

/// `[x, y]` of finite numbers, or one number for both.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct V2(pub Vec2);

impl<'de> Deserialize<'de> for V2 {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = V2;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("an array of 2 numbers [x, y] or one number")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<V2, A::Error> {
                finite_array::<A, 2>(seq, "vector").map(|a| V2(Vec2::from_array(a)))
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<V2, E> {
                if !(v as f32).is_finite() {
                    return Err(E::custom(format!("{v} is not finite")));
                }
                Ok(V2(Vec2::splat(v as f32)))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<V2, E> {
                self.visit_f64(v as f64)
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<V2, E> {
                self.visit_f64(v as f64)
            }
        }
        d.deserialize_any(V)
    }
}

/// A number (TOML integer or float), refused in words when it is something else.
fn number<'de, D: Deserializer<'de>>(d: D, expecting: &'static str) -> Result<f64, D::Error> {
    struct V(&'static str);
    impl<'de> Visitor<'de> for V {
        type Value = f64;
        fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
            f.write_str(self.0)
        }
        fn visit_f64<E: de::Error>(self, v: f64) -> Result<f64, E> {
            Ok(v)
        }
        fn visit_i64<E: de::Error>(self, v: i64) -> Result<f64, E> {
            Ok(v as f64)
        }
        fn visit_u64<E: de::Error>(self, v: u64) -> Result<f64, E> {
            Ok(v as f64)
        }
    }
    d.deserialize_any(V(expecting))
}

/// A whole number in `lo..=hi`; `rule` says so in words.
pub fn whole_number<'de, D: Deserializer<'de>>(d: D, lo: i64, hi: i64, rule: &'static str) -> Result<u32, D::Error> {
    struct V(&'static str);
    impl<'de> Visitor<'de> for V {
        type Value = i64;
        fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
            f.write_str(self.0)
        }
        fn visit_i64<E: de::Error>(self, v: i64) -> Result<i64, E> {
            Ok(v)
        }
        fn visit_u64<E: de::Error>(self, v: u64) -> Result<i64, E> {
            Ok(v.min(i64::MAX as u64) as i64)
        }
    }
    let v = d.deserialize_any(V(rule))?;
    if !(lo..=hi).contains(&v) {
        return Err(de::Error::custom(format!("must be {rule} (got {v})")));
    }
    Ok(v as u32)
}

/// `true` or `false`, refused in words when it is something else.
pub fn boolean<'de, D: Deserializer<'de>>(d: D) -> Result<bool, D::Error> {
    struct V;
    impl<'de> Visitor<'de> for V {
        type Value = bool;
        fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
            f.write_str("true or false")
        }
        fn visit_bool<E: de::Error>(self, v: bool) -> Result<bool, E> {
            Ok(v)
        }
    }
    d.deserialize_any(V)
}

/// Defines a deserialize function for a number that must lie in a range; the
/// parser adds where it is and the key (`locate_value_error` in `mod.rs`).
macro_rules! ranged_f32 {
    ($name:ident, $lo:expr, $hi:expr, $rule:literal) => {
        pub fn $name<'de, D: Deserializer<'de>>(d: D) -> Result<f32, D::Error> {
            let v = number(d, concat!("a number (", $rule, ")"))?;
            if !(v as f32).is_finite() || !($lo..=$hi).contains(&v) {
                return Err(de::Error::custom(format!(concat!($rule, " (got {})"), v)));
            }
            Ok(v as f32)
        }
    };
}

macro_rules! ranged_u32 {
    ($name:ident, $lo:expr, $hi:expr, $rule:literal) => {
        pub fn $name<'de, D: Deserializer<'de>>(d: D) -> Result<u32, D::Error> {
            whole_number(d, $lo, $hi, $rule)
        }
    };
}

ranged_u32!(image_side, 1, 16384, "a whole number of pixels in 1..=16384");
ranged_u32!(segments, 0, 1_000_000, "a whole number of segments in 0..=1000000");
ranged_u32!(knot_winding, 0, 1000, "a whole number of windings in 0..=1000");
ranged_u32!(anisotropy, 1, 16, "a whole number in 1..=16");
ranged_u32!(map_size, 1, 8192, "a whole number of texels in 1..=8192");
ranged_u32!(blur_samples, 1, 64, "a whole number in 1..=64");
ranged_f32!(fov, 1e-3, 179.0, "vertical field of view must be in (0, 179] degrees");
ranged_f32!(non_negative, 0.0, f64::MAX, "must not be negative");
ranged_f32!(finite, f64::MIN, f64::MAX, "must be a finite number");
ranged_f32!(fraction, 0.0, 1.0, "must be in 0..=1");
ranged_f32!(unit_interval, 0.0, 1.0, "must be in 0..=1");
ranged_f32!(spot_angle, 0.0, 90.0, "spot cone half-angle must be in 0..=90 degrees");
ranged_f32!(resolution_scale, 1e-3, 1.0, "must be in 0.001..=1");

/// `samples`: 1, 4, 8 or 16.
pub fn samples<'de, D: Deserializer<'de>>(d: D) -> Result<Option<u32>, D::Error> {
    let v = whole_number(d, 0, i64::MAX, "1, 4, 8 or 16")?;
    if ![1, 4, 8, 16].contains(&v) {
        return Err(de::Error::custom(format!("must be 1, 4, 8 or 16 (got {v})")));
    }
    Ok(Some(v))
}

/// An optional finite number (`fx`, `cx`, ...).
pub fn finite_opt<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f32>, D::Error> {
    finite(d).map(Some)
}
