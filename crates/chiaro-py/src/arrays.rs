//! numpy in and out: validated copies of input arrays, and output arrays that
//! take ownership of a Rust `Vec` (no copy).

use glam::{Vec2, Vec3};
use numpy::ndarray::{ArrayD, IxDyn};
use numpy::{Element, PyArray, PyReadonlyArrayDyn};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;

/// The numpy array for `obj` (lists are converted), its dtype kind and shape.
fn as_array<'py>(obj: &Bound<'py, PyAny>) -> PyResult<(Bound<'py, PyAny>, char, Vec<usize>)> {
    let np = obj.py().import("numpy")?;
    let arr = np.call_method1("asarray", (obj,))?;
    let kind: String = arr.getattr("dtype")?.getattr("kind")?.extract()?;
    let shape: Vec<usize> = arr.getattr("shape")?.extract()?;
    Ok((arr, kind.chars().next().unwrap_or('?'), shape))
}

fn dtype_name(arr: &Bound<'_, PyAny>) -> String {
    arr.getattr("dtype").and_then(|d| d.str()).map(|s| s.to_string()).unwrap_or_else(|_| "?".into())
}

/// Checks a shape against `(rows?, cols...)`; `None` entries are free.
fn check_shape(what: &str, shape: &[usize], want: &[Option<usize>], hint: &str) -> PyResult<()> {
    let ok = shape.len() == want.len() && shape.iter().zip(want).all(|(s, w)| w.is_none_or(|w| *s == w));
    if !ok {
        return Err(PyValueError::new_err(format!("{what}: shape {shape:?} is not {hint}")));
    }
    Ok(())
}

/// `obj` as float64 values, checked: a floating dtype (or integers, which are
/// exact), the shape `want`, every value finite. Returns the shape and values.
pub fn floats(
    obj: &Bound<'_, PyAny>,
    what: &str,
    want: &[Option<usize>],
    hint: &str,
) -> PyResult<(Vec<usize>, Vec<f64>)> {
    let (arr, kind, shape) = as_array(obj)?;
    if !matches!(kind, 'f' | 'i' | 'u') {
        return Err(PyTypeError::new_err(format!(
            "{what}: dtype {} is not a number type; pass float32 or float64",
            dtype_name(&arr)
        )));
    }
    check_shape(what, &shape, want, hint)?;
    let np = obj.py().import("numpy")?;
    let arr = np.call_method1("ascontiguousarray", (arr, "float64"))?;
    let arr: PyReadonlyArrayDyn<'_, f64> = arr.extract()?;
    let values = arr.as_slice().map_err(|e| PyValueError::new_err(format!("{what}: {e}")))?.to_vec();
    let row = shape.iter().skip(1).product::<usize>().max(1);
    if let Some(bad) = values.iter().position(|v| !v.is_finite()) {
        let at = if shape.len() > 1 { format!("{what}[{}]", bad / row) } else { format!("{what}[{bad}]") };
        return Err(PyValueError::new_err(format!("{at} is not finite ({}): every value must be finite", values[bad])));
    }
    Ok((shape, values))
}

/// `obj` as integer rows of `cols` values, each in `0..limit`.
pub fn indices(obj: &Bound<'_, PyAny>, what: &str, cols: usize, limit: usize, of: &str) -> PyResult<Vec<u32>> {
    let (arr, kind, shape) = as_array(obj)?;
    if !matches!(kind, 'i' | 'u') {
        return Err(PyTypeError::new_err(format!(
            "{what}: dtype {} is not an integer type; pass int32, int64, uint32 ...",
            dtype_name(&arr)
        )));
    }
    check_shape(what, &shape, &[None, Some(cols)], &format!("(M, {cols})"))?;
    let np = obj.py().import("numpy")?;
    let arr = np.call_method1("ascontiguousarray", (arr, "int64"))?;
    let arr: PyReadonlyArrayDyn<'_, i64> = arr.extract()?;
    let values = arr.as_slice().map_err(|e| PyValueError::new_err(format!("{what}: {e}")))?;
    let mut out = Vec::with_capacity(values.len());
    for (i, &v) in values.iter().enumerate() {
        if v < 0 || v as u64 >= limit as u64 {
            return Err(PyValueError::new_err(format!(
                "{what}[{}] has index {v}, out of range: there are {limit} {of} (valid 0..{limit})",
                i / cols
            )));
        }
        out.push(v as u32);
    }
    Ok(out)
}

/// `obj` as exactly `N` finite floats (a tuple, list or array).
pub fn fixed<const N: usize>(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<[f32; N]> {
    let (_, v) = floats(obj, what, &[Some(N)], &format!("({N},)"))?;
    let mut out = [0f32; N];
    for (o, x) in out.iter_mut().zip(v) {
        *o = x as f32;
    }
    Ok(out)
}

pub fn vec3(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec3> {
    Ok(Vec3::from_array(fixed::<3>(obj, what)?))
}

/// A numpy array that owns `data` (moved, not copied), with `shape`.
pub fn owned<'py, T: Element>(py: Python<'py>, data: Vec<T>, shape: &[usize]) -> PyResult<Bound<'py, PyAny>> {
    let array = ArrayD::from_shape_vec(IxDyn(shape), data)
        .map_err(|e| PyValueError::new_err(format!("internal: array of shape {shape:?}: {e}")))?;
    Ok(PyArray::from_owned_array(py, array).into_any())
}

/// Reinterprets a `Vec` of `N`-float vectors as a `Vec<f32>` without copying.
fn flatten<V: Copy, const N: usize>(v: Vec<V>) -> Vec<f32> {
    // Vec2/Vec3 are #[repr(C)] structs of N f32 (alignment 4), so the
    // allocation's layout is that of N times as many f32.
    assert!(size_of::<V>() == N * 4 && align_of::<V>() == align_of::<f32>());
    let mut v = std::mem::ManuallyDrop::new(v);
    let (ptr, len, cap) = (v.as_mut_ptr(), v.len(), v.capacity());
    // SAFETY: same allocation, same alignment, byte size len*size_of::<V>() = len*N*4.
    unsafe { Vec::from_raw_parts(ptr.cast::<f32>(), len * N, cap * N) }
}

pub fn flatten3(v: Vec<Vec3>) -> Vec<f32> {
    flatten::<Vec3, 3>(v)
}

pub fn flatten2(v: Vec<Vec2>) -> Vec<f32> {
    flatten::<Vec2, 2>(v)
}
