//! Python arguments into the library's types, with Python's exceptions:
//! TypeError for an unexpected keyword or a value of the wrong type (naming
//! the argument and the type expected), ValueError for a value out of
//! range, FileNotFoundError for a scenario file that does not exist.

use std::path::Path;

use pyo3::exceptions::{PyFileNotFoundError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyBytes, PyDict, PyInt, PyString};

use uavcj::game::params::GAME_PARAM_KEYS;
use uavcj::game::scenario::is_builtin_name;

/// What a `scenario` argument names.
pub enum Spec {
    /// A built-in name, or a TOML path given as a str.
    Text(String),
    /// An `os.PathLike`: always a file.
    Path(String),
}

impl Spec {
    pub fn text(&self) -> &str {
        match self {
            Spec::Text(s) | Spec::Path(s) => s,
        }
    }

    /// FileNotFoundError for a path that does not exist.
    pub fn check_exists(&self) -> PyResult<()> {
        let (text, is_path) = match self {
            Spec::Text(s) => (s, looks_like_path(s)),
            Spec::Path(s) => (s, true),
        };
        if is_path && !is_builtin_name(text) && !Path::new(text).exists() {
            return Err(PyFileNotFoundError::new_err((
                2,
                format!("scenario file {text}: no such file"),
                text.to_string(),
            )));
        }
        Ok(())
    }
}

fn looks_like_path(spec: &str) -> bool {
    spec.ends_with(".toml") || spec.contains('/') || spec.contains(std::path::MAIN_SEPARATOR)
}

pub fn type_name(v: &Bound<'_, PyAny>) -> String {
    v.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "?".into())
}

/// A `scenario` that is a name or a path (a Game or an env is handled by
/// the caller first).
pub fn spec(function: &str, v: &Bound<'_, PyAny>) -> PyResult<Spec> {
    if let Ok(s) = v.cast::<PyString>() {
        return Ok(Spec::Text(s.to_cow()?.into_owned()));
    }
    if v.hasattr("__fspath__")? {
        let path = v.py().import("os")?.call_method1("fspath", (v,))?;
        if path.is_instance_of::<PyBytes>() {
            return Err(PyTypeError::new_err(format!(
                "{function}(): `scenario` as a path must be a str path, got bytes"
            )));
        }
        return Ok(Spec::Path(path.extract()?));
    }
    Err(PyTypeError::new_err(format!(
        "{function}(): `scenario` must be a scenario name (str), a TOML path (str or \
         os.PathLike), a Game or an env, got {}",
        type_name(v)
    )))
}

/// The game's keyword parameters as the values the library sets, each
/// checked for its type.
pub fn game_params(
    function: &str,
    params: Option<&Bound<'_, PyDict>>,
) -> PyResult<Vec<(String, toml::Value)>> {
    let mut values = Vec::new();
    let Some(params) = params else {
        return Ok(values);
    };
    for (k, v) in params.iter() {
        let key: String = k.extract()?;
        if !GAME_PARAM_KEYS.iter().any(|(known, _)| *known == key) {
            let keys: Vec<&str> = GAME_PARAM_KEYS.iter().map(|(k, _)| *k).collect();
            return Err(PyTypeError::new_err(format!(
                "{function}() got an unexpected keyword argument '{key}'; the game's \
                 parameters are {}",
                keys.join(", ")
            )));
        }
        let value = match key.as_str() {
            "physics" => match v.cast::<PyString>() {
                Ok(s) => toml::Value::String(s.to_cow()?.into_owned()),
                Err(_) => {
                    return Err(PyTypeError::new_err(format!(
                        "{function}(): `physics` must be a str ('jsr', 'outage' or 'rate'), \
                         got {}",
                        type_name(&v)
                    )));
                }
            },
            "initial_head" => toml::Value::Integer(int_arg(function, &key, &v)?),
            _ => toml::Value::Float(float_arg(function, &key, &v)?),
        };
        values.push((key, value));
    }
    Ok(values)
}

/// An integer argument: a Python int or anything with `__index__` (numpy
/// integers), never a bool or a float.
pub fn int_arg(function: &str, name: &str, v: &Bound<'_, PyAny>) -> PyResult<i64> {
    // The common case first: a Python int that fits.
    if v.is_exact_instance_of::<PyInt>() {
        if let Ok(i) = v.extract::<i64>() {
            return Ok(i);
        }
    }
    if v.is_instance_of::<PyBool>() || !v.hasattr("__index__")? {
        return Err(PyTypeError::new_err(format!(
            "{function}(): `{name}` must be an int, got {}",
            type_name(v)
        )));
    }
    let index = v.py().import("operator")?.call_method1("index", (v,))?;
    index.extract::<i64>().map_err(|_| {
        PyValueError::new_err(format!("{function}(): `{name}` = {index} is out of range"))
    })
}

/// A real-number argument: int, float or a numpy number, never a bool or
/// a string.
pub fn float_arg(function: &str, name: &str, v: &Bound<'_, PyAny>) -> PyResult<f64> {
    let wrong = || {
        PyTypeError::new_err(format!(
            "{function}(): `{name}` must be a float, got {}",
            type_name(v)
        ))
    };
    if v.is_instance_of::<PyBool>()
        || v.is_instance_of::<PyString>()
        || v.is_instance_of::<PyBytes>()
    {
        return Err(wrong());
    }
    if !v.hasattr("__float__")? && !v.hasattr("__index__")? {
        return Err(wrong());
    }
    let f = v.py().import("builtins")?.getattr("float")?.call1((v,));
    match f {
        Ok(f) => f.extract::<f64>(),
        Err(e) if e.is_instance_of::<pyo3::exceptions::PyOverflowError>(v.py()) => Err(
            PyValueError::new_err(format!("{function}(): `{name}` = {v} is out of range")),
        ),
        Err(e) => Err(e),
    }
}

/// A bool argument (Python or numpy bool).
pub fn bool_arg(function: &str, name: &str, v: &Bound<'_, PyAny>) -> PyResult<bool> {
    if v.is_instance_of::<PyBool>() {
        return v.extract();
    }
    let numpy_bool = v.py().import("numpy")?.getattr("bool_")?;
    if v.is_instance(&numpy_bool)? {
        return v.is_truthy();
    }
    Err(PyTypeError::new_err(format!(
        "{function}(): `{name}` must be a bool, got {}",
        type_name(v)
    )))
}
