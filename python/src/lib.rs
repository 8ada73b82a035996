//! `uavcj._core`: the game and its exact referee for Python.
//!
//! - [`referee`]: `solve`, `judge`, `evaluate` and the policy arrays they
//!   take;
//! - [`game`]: `Game` (transitions and observations, single or batched)
//!   and the cache of built games with their referees;
//! - [`args`]: Python arguments into the library's types, with Python's
//!   exceptions;
//! - [`runner`]: every library call, on the binding's own rayon pool
//!   (fork-safe), interruptible by Ctrl-C, panics caught.
//!
//! This crate parses, calls one library function and converts: every
//! choice about the game and its judging is the library's.

mod args;
mod game;
mod referee;
mod runner;

use pyo3::prelude::*;

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    // Load numpy's C API now: loading it lazily runs Python code, which a
    // pending KeyboardInterrupt would abort inside a conversion.
    numpy::PyArray1::<f64>::zeros(m.py(), [0], false);
    m.add_function(wrap_pyfunction!(referee::solve, m)?)?;
    m.add_function(wrap_pyfunction!(referee::judge, m)?)?;
    m.add_function(wrap_pyfunction!(referee::evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(game::_game_from_scenario, m)?)?;
    m.add_class::<game::PyGame>()?;
    m.add("DEFAULT_TOL", referee::DEFAULT_TOL)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
