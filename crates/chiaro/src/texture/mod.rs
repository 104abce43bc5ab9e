//! Textures: mip chains and sampling (filled in).
