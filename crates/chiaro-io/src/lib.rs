//! Chiaro's file formats: scene files, images in and out.

pub mod image;
