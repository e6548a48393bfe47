//! The Python face of the core (`gaitrt._features`): argument conversion and error mapping
//! only. Arrays come in as read-only views (cast to float64 by NumPy where needed) and the
//! features go out as one newly allocated array.

use numpy::{AllowTypeChange, PyArray1, PyArray2, PyArrayLikeDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyType};

use crate::{extract_into, Config, Extractor, FeatureError, Frame, HeadingSource, Units, UpAxis};
use crate::{FEATURE_NAMES, FEATURE_VERSION, N_FEATURES};

/// `gaitrt.errors.FeatureError`, the package's own class (under `GaitrtError` and
/// `ValueError`), so that Python code catches one error tree; a plain `ValueError` if the
/// extension is loaded without its package.
static FEATURE_ERROR: PyOnceLock<Py<PyType>> = PyOnceLock::new();

fn feature_error(message: impl Into<String>) -> PyErr {
    let message: String = message.into();
    Python::attach(|py| match FEATURE_ERROR.import(py, "gaitrt.errors", "FeatureError") {
        Ok(class) => PyErr::from_type(class.clone(), message),
        Err(_) => PyValueError::new_err(message),
    })
}

fn to_py(e: FeatureError) -> PyErr {
    feature_error(e.to_string())
}

fn parse_up(up: &str) -> PyResult<UpAxis> {
    match up.to_ascii_lowercase().as_str() {
        "y" => Ok(UpAxis::Y),
        "z" => Ok(UpAxis::Z),
        other => Err(feature_error(format!("up must be 'y' or 'z', got {other:?}"))),
    }
}

fn parse_heading(heading: &str) -> PyResult<HeadingSource> {
    match heading {
        "orientation" => Ok(HeadingSource::Orientation),
        "feet" => Ok(HeadingSource::Feet),
        other => Err(feature_error(format!("heading must be 'orientation' or 'feet', got {other:?}"))),
    }
}

fn parse_units(units: &str) -> PyResult<Units> {
    match units {
        "si" => Ok(Units::Si),
        "body" => Ok(Units::Body),
        other => Err(feature_error(format!("units must be 'si' or 'body', got {other:?}"))),
    }
}

/// Extractor settings. Every argument is keyword-only; omitted ones take the documented
/// defaults of the Rust core (see the crate docs).
#[pyclass(name = "FeatureConfig", module = "gaitrt._features", frozen, eq)]
#[derive(Clone, PartialEq)]
pub struct PyFeatureConfig {
    inner: Config,
}

macro_rules! config_class {
    ($($field:ident),* $(,)?) => {
        #[pymethods]
        impl PyFeatureConfig {
            #[new]
            #[pyo3(signature = (*, up = "y", heading = "orientation", forward_axis = None, units = "si", $($field = None),*))]
            #[allow(clippy::too_many_arguments)]
            fn new(up: &str, heading: &str, forward_axis: Option<[f64; 3]>, units: &str, $($field: Option<f64>),*) -> PyResult<Self> {
                let d = Config::default();
                let inner = Config {
                    up: parse_up(up)?,
                    heading: parse_heading(heading)?,
                    forward_axis: forward_axis.unwrap_or(d.forward_axis),
                    units: parse_units(units)?,
                    $($field: $field.unwrap_or(d.$field)),*
                };
                inner.validate().map_err(to_py)?;
                Ok(PyFeatureConfig { inner })
            }

            $(
                #[getter]
                fn $field(&self) -> f64 {
                    self.inner.$field
                }
            )*

            #[getter]
            fn up(&self) -> &'static str {
                match self.inner.up {
                    UpAxis::Y => "y",
                    UpAxis::Z => "z",
                }
            }

            #[getter]
            fn heading(&self) -> &'static str {
                match self.inner.heading {
                    HeadingSource::Orientation => "orientation",
                    HeadingSource::Feet => "feet",
                }
            }

            #[getter]
            fn units(&self) -> &'static str {
                match self.inner.units {
                    Units::Si => "si",
                    Units::Body => "body",
                }
            }

            #[getter]
            fn forward_axis(&self) -> (f64, f64, f64) {
                let [x, y, z] = self.inner.forward_axis;
                (x, y, z)
            }

            fn __repr__(&self) -> String {
                format!("{:?}", self.inner).replacen("Config", "FeatureConfig", 1)
            }

            /// All settings as a plain dict (for metadata and logs).
            fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
                let d = PyDict::new(py);
                d.set_item("up", self.up())?;
                d.set_item("heading", self.heading())?;
                d.set_item("forward_axis", self.inner.forward_axis.to_vec())?;
                d.set_item("units", self.units())?;
                $(d.set_item(stringify!($field), self.inner.$field)?;)*
                Ok(d)
            }
        }
    };
}

config_class!(
    position_cutoff_hz,
    derivative_cutoff_hz,
    feet_heading_cutoff_hz,
    contact_speed,
    contact_speed_width,
    still_speed,
    still_acceleration,
    still_acceleration_width,
    contact_height,
    contact_height_width,
    ground_time_constant_s,
    max_height_horizon_s,
    step_rest_s,
    max_gap_s,
    settle_s,
    leg_rise_s,
    leg_fall_s,
    upright_fraction,
    leg_min_m,
    leg_max_m,
    posture_s,
    leg_m,
);

fn config_or_default(config: Option<PyRef<'_, PyFeatureConfig>>) -> Config {
    config.map(|c| c.inner.clone()).unwrap_or_default()
}

/// The stateful extractor: `push` one frame, get its 34 features and validity.
#[pyclass(name = "FeatureExtractor", module = "gaitrt._features")]
pub struct PyExtractor {
    inner: Extractor,
}

#[pymethods]
impl PyExtractor {
    #[new]
    #[pyo3(signature = (config = None))]
    fn new(config: Option<PyRef<'_, PyFeatureConfig>>) -> PyResult<Self> {
        Ok(PyExtractor { inner: Extractor::new(config_or_default(config)).map_err(to_py)? })
    }

    /// Features of one frame: `(float32 array of 34, valid)`. Positions in metres; a
    /// missing orientation is `None`; `valid` is the tracking flag of base, left, right
    /// (all tracked when omitted).
    #[pyo3(signature = (t, base, left, right, base_quat = None, valid = None))]
    #[allow(clippy::too_many_arguments)]
    fn push<'py>(
        &mut self,
        py: Python<'py>,
        t: &Bound<'py, PyAny>,
        base: &Bound<'py, PyAny>,
        left: &Bound<'py, PyAny>,
        right: &Bound<'py, PyAny>,
        base_quat: Option<&Bound<'py, PyAny>>,
        valid: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<(Bound<'py, PyArray1<f32>>, bool)> {
        let t: f64 = fixed(t, "t", "a time in seconds")?;
        let base = fixed(base, "base", "3 numbers (x, y, z) in metres")?;
        let left = fixed(left, "left", "3 numbers (x, y, z) in metres")?;
        let right = fixed(right, "right", "3 numbers (x, y, z) in metres")?;
        let base_quat = base_quat.map(|q| fixed(q, "base_quat", "4 numbers (x, y, z, w) or None")).transpose()?;
        let valid: [bool; 3] = valid.map(|v| fixed(v, "valid", "3 flags (base, left, right)")).transpose()?.unwrap_or([true; 3]);
        let frame = Frame { t, base, base_quat, left, right, valid };
        let out = self.inner.push(&frame).map_err(to_py)?;
        Ok((PyArray1::from_slice(py, &out.features), out.valid))
    }

    /// Forget the stream: the next frame starts a new one.
    fn reset(&mut self) {
        self.inner.reset();
    }

    #[getter]
    fn config(&self) -> PyFeatureConfig {
        PyFeatureConfig { inner: self.inner.config().clone() }
    }
}

/// A fixed-size argument, with an error that says what was expected.
fn fixed<'py, T: pyo3::conversion::FromPyObjectOwned<'py>>(obj: &Bound<'py, PyAny>, name: &str, expected: &str) -> PyResult<T> {
    obj.extract::<T>().map_err(|_| {
        let message = format!("{name}: expected {expected}, got {}", obj.repr().map(|r| r.to_string()).unwrap_or_default());
        // Numbers, but not as many as expected: a bad value; anything else: a wrong type.
        if obj.extract::<Vec<f64>>().is_ok() {
            feature_error(message)
        } else {
            PyTypeError::new_err(message)
        }
    })
}

/// An array argument as float64 (or bool) with its shape checked: `(n,)` or `(n, cols)`.
fn array_arg<'py, T>(obj: &Bound<'py, PyAny>, name: &str, n: Option<usize>, cols: Option<usize>) -> PyResult<PyArrayLikeDyn<'py, T, AllowTypeChange>>
where
    T: numpy::Element + pyo3::conversion::FromPyObjectOwned<'py> + 'py,
{
    let expected = match cols {
        None => "(N,)".to_string(),
        Some(c) => format!("(N, {c})"),
    };
    let kind = if std::any::type_name::<T>() == "bool" { "boolean" } else { "real-valued" };
    let array =
        obj.extract::<PyArrayLikeDyn<'py, T, AllowTypeChange>>().map_err(|e| PyTypeError::new_err(format!("{name}: expected a {kind} array of shape {expected}; {e}")))?;
    let shape = array.shape().to_vec();
    let ok = match cols {
        None => shape.len() == 1,
        Some(c) => shape.len() == 2 && shape[1] == c,
    } && n.is_none_or(|n| shape[0] == n);
    if !ok {
        let with_n = n.map(|n| format!(" with N = len(t) = {n}")).unwrap_or_default();
        return Err(feature_error(format!("{name}: expected shape {expected}{with_n}, got {shape:?}")));
    }
    Ok(array)
}

/// Rows of a C-order (n, K) array as fixed-size arrays.
fn rows<T: Copy, const K: usize>(a: &[T]) -> impl ExactSizeIterator<Item = [T; K]> + '_ {
    a.chunks_exact(K).map(|r| r.try_into().expect("chunks of K"))
}

fn frames<'a>(t: &'a [f64], base: &'a [f64], left: &'a [f64], right: &'a [f64], quat: Option<&'a [f64]>, valid: Option<&'a [bool]>) -> impl ExactSizeIterator<Item = Frame> + 'a {
    let mut quat = quat.map(rows::<f64, 4>);
    let mut valid = valid.map(rows::<bool, 3>);
    t.iter().zip(rows::<f64, 3>(base)).zip(rows::<f64, 3>(left)).zip(rows::<f64, 3>(right)).map(move |(((&t, base), left), right)| Frame {
        t,
        base,
        base_quat: quat.as_mut().and_then(Iterator::next),
        left,
        right,
        valid: valid.as_mut().and_then(Iterator::next).unwrap_or([true; 3]),
    })
}

/// The batch call's output: features `(n, 34)` and validity `(n,)`.
type Outputs<'py> = (Bound<'py, PyArray2<f32>>, Bound<'py, PyArray1<bool>>);

/// `out` as `(features, valid)`: a writeable C-order float32 array of shape `(n, 34)` and a
/// bool array of shape `(n,)`, neither of them an input.
fn out_arrays<'py>(out: &Bound<'py, PyAny>, n: usize) -> PyResult<Outputs<'py>> {
    let expected = format!("out: expected (features, valid), a C-contiguous writeable float32 array of shape ({n}, {N_FEATURES}) and a bool array of shape ({n},)");
    let bad = |got: String| feature_error(format!("{expected}; {got}"));
    let bad_type = |got: String| PyTypeError::new_err(format!("{expected}; {got}"));
    let described = |o: &Bound<'py, PyAny>| match (o.getattr("dtype"), o.getattr("shape")) {
        (Ok(dtype), Ok(shape)) => format!("a {dtype} array of shape {shape}"),
        _ => o.repr().map(|r| r.to_string()).unwrap_or_default(),
    };
    let (features, valid): (Bound<'py, PyAny>, Bound<'py, PyAny>) = out.extract().map_err(|_| bad_type(format!("got {}", described(out))))?;
    let features: Bound<'py, PyArray2<f32>> = features.extract().map_err(|_| bad_type(format!("features is {}", described(&features))))?;
    let valid: Bound<'py, PyArray1<bool>> = valid.extract().map_err(|_| bad_type(format!("valid is {}", described(&valid))))?;
    if features.shape() != [n, N_FEATURES] || valid.shape() != [n] {
        return Err(bad(format!("got shapes {:?} and {:?}", features.shape(), valid.shape())));
    }
    if !features.is_c_contiguous() || !valid.is_c_contiguous() {
        return Err(bad("got an array that is not C-contiguous".to_string()));
    }
    Ok((features, valid))
}

/// Features of a whole recording: `(float32 array (N, 34), bool array (N,))`. The same
/// computation as pushing every frame through a new `FeatureExtractor`. With `out`, the
/// features and validity are written into those arrays (no allocation), which are returned.
#[pyfunction]
#[pyo3(signature = (t, base, left, right, base_quat = None, valid = None, config = None, out = None))]
#[allow(clippy::too_many_arguments)]
fn extract<'py>(
    py: Python<'py>,
    t: &Bound<'py, PyAny>,
    base: &Bound<'py, PyAny>,
    left: &Bound<'py, PyAny>,
    right: &Bound<'py, PyAny>,
    base_quat: Option<&Bound<'py, PyAny>>,
    valid: Option<&Bound<'py, PyAny>>,
    config: Option<PyRef<'py, PyFeatureConfig>>,
    out: Option<&Bound<'py, PyAny>>,
) -> PyResult<Outputs<'py>> {
    let config = config_or_default(config);
    let t = array_arg::<f64>(t, "t", None, None)?;
    let n = t.shape()[0];
    let base = array_arg::<f64>(base, "base", Some(n), Some(3))?;
    let left = array_arg::<f64>(left, "left", Some(n), Some(3))?;
    let right = array_arg::<f64>(right, "right", Some(n), Some(3))?;
    let quat = base_quat.map(|q| array_arg::<f64>(q, "base_quat", Some(n), Some(4))).transpose()?;
    let valid = valid.map(|v| array_arg::<bool>(v, "valid", Some(n), Some(3))).transpose()?;
    // In C order: the array itself when it already is (the usual case), else a copy.
    let views = ([&t, &base, &left, &right].map(|a| a.as_array()), quat.as_ref().map(|q| q.as_array()), valid.as_ref().map(|v| v.as_array()));
    let c_order = (views.0.each_ref().map(|v| v.as_standard_layout()), views.1.as_ref().map(|q| q.as_standard_layout()), views.2.as_ref().map(|v| v.as_standard_layout()));
    let [t, base, left, right] = c_order.0.each_ref().map(|a| a.as_slice().expect("C order"));
    let quat = c_order.1.as_ref().map(|q| q.as_slice().expect("C order"));
    let valid = c_order.2.as_ref().map(|v| v.as_slice().expect("C order"));
    // A new output is NumPy's: it asks the kernel for huge pages for large arrays, and
    // first-touch page faults of 4 KiB pages were a quarter of the batch call's time.
    let (features, flags) = match out {
        Some(out) => out_arrays(out, n)?,
        None => (PyArray2::<f32>::zeros(py, [n, N_FEATURES], false), PyArray1::<bool>::zeros(py, n, false)),
    };
    {
        let overlap = |_| feature_error("out: the arrays must be writeable and must not share memory with an input or each other");
        let (mut features, mut flags) = (features.try_readwrite().map_err(overlap)?, flags.try_readwrite().map_err(overlap)?);
        let rows = features.as_slice_mut().expect("new C-order array").as_chunks_mut::<N_FEATURES>().0;
        let flags = flags.as_slice_mut().expect("new C-order array");
        py.detach(|| extract_into(&config, frames(t, base, left, right, quat, valid), rows, flags)).map_err(to_py)?;
    }
    Ok((features, flags))
}

#[pymodule]
fn _features(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyFeatureConfig>()?;
    m.add_class::<PyExtractor>()?;
    m.add_function(wrap_pyfunction!(extract, m)?)?;
    m.add("FEATURE_NAMES", FEATURE_NAMES.to_vec())?;
    m.add("FEATURE_VERSION", FEATURE_VERSION)?;
    m.add("N_FEATURES", N_FEATURES)?;
    Ok(())
}
