//! `import chiaro`: Chiaro's scenes, cameras and renderer for Python, with
//! render passes returned as numpy arrays that own Rust's buffers.

mod arrays;
mod camera;
mod jobs;
mod objects;
mod render;
mod scene;

use pyo3::prelude::*;

pyo3::create_exception!(
    chiaro,
    ChiaroError,
    pyo3::exceptions::PyException,
    "An error from Chiaro (loading, rendering), with its message."
);

/// Any Rust error as a `ChiaroError` carrying its message.
pub(crate) fn chiaro_error(e: impl std::fmt::Display) -> PyErr {
    ChiaroError::new_err(e.to_string())
}

#[pymodule]
fn _chiaro(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("ChiaroError", m.py().get_type::<ChiaroError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    scene::register(m)?;
    objects::register(m)?;
    camera::register(m)?;
    render::register(m)?;
    jobs::register(m)?;
    Ok(())
}
