//! A tiny deterministic generator (xorshift) for unit tests, so they need no crate.

/// Steps `state` and returns a value uniform in [0, 1).
pub(crate) fn unit(state: &mut u64) -> f32 {
    *state ^= *state << 13;
    *state ^= *state >> 7;
    *state ^= *state << 17;
    (*state >> 40) as f32 / (1u64 << 24) as f32
}
