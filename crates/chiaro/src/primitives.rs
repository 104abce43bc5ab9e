//! three.js primitive geometries (filled in).
