//! Image reading and writing (filled in).
