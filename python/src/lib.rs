//! `uavcj._core`: the game and its exact referee for Python (SPEC §6).
//!
//! - `solve(scenario, form=None, **params)`: the `uavcj solve --json` object,
//!   plus both sides' equilibrium strategies at every state as arrays;
//! - `judge(scenario, red, blue=None, **params)`: exploitability of Red's
//!   policy (and Blue's), by the referee a run uses ([`Referee`]: factored,
//!   joint under a physics that is not a sum over jammers);
//! - `evaluate(scenario, red, blue, **params)`: the exact J(π, μ) from s_0;
//! - `Game`: one transition and one observation, for the PettingZoo env.
//!
//! Red arrays are per-jammer marginals (T, N, M, N) [t, h, jammer, target]
//! or joint policies (T, N, N^M) (a = Σ_i a_i·N^i); Blue arrays (T, N, N).
//! Every entry point catches Rust panics (RuntimeError) and releases the GIL
//! while it solves or judges. Games and their referees are cached per
//! scenario data and parameters: judging many policies of one game solves
//! it once.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::Path;
use std::sync::{Arc, Mutex, OnceLock};

use numpy::{
    PyArray1, PyArrayDescrMethods, PyArrayDyn, PyArrayMethods, PyUntypedArray,
    PyUntypedArrayMethods,
};
use pyo3::exceptions::{PyFileNotFoundError, PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyString};

use uavcj::game::{Scenario, State, scenario::is_builtin_name};
use uavcj::referee::joint::PolicyTable;
use uavcj::referee::product::ProductPolicy;
use uavcj::referee::{self, LpForm, RedTable, Referee};

/// Tolerance on a row's sum when a policy array is checked.
const ROW_TOL: f64 = 1e-9;

/// How many games (with their referees) are kept.
const CACHE_SIZE: usize = 16;

fn to_py(err: uavcj::Error) -> PyErr {
    match err {
        uavcj::Error::Input { .. } | uavcj::Error::Model { .. } => {
            PyValueError::new_err(err.to_string())
        }
        other => PyRuntimeError::new_err(other.to_string()),
    }
}

/// Runs `f`, turning a Rust panic into a RuntimeError.
fn guarded<T>(f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(payload) => {
            let what = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            Err(PyRuntimeError::new_err(format!(
                "internal error in uavcj: {what}"
            )))
        }
    }
}

/// [`guarded`] with the GIL released (the closure sees no Python object).
fn detached<T: Send>(py: Python<'_>, f: impl FnOnce() -> uavcj::Result<T> + Send) -> PyResult<T> {
    py.detach(|| guarded(|| f().map_err(to_py)))
}

/// A Python keyword value as the TOML value `--set` would parse.
fn param_value(key: &str, v: &Bound<'_, PyAny>) -> PyResult<toml::Value> {
    if v.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        return v.extract::<i64>().map(toml::Value::Integer).map_err(|_| {
            PyValueError::new_err(format!("key `{key}`: integer {v} is out of range"))
        });
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(v.extract()?));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(v.extract()?));
    }
    // numpy scalars and other numbers.
    if let Ok(f) = v.call_method0("__float__").and_then(|f| f.extract::<f64>()) {
        return Ok(toml::Value::Float(f));
    }
    Err(PyTypeError::new_err(format!(
        "key `{key}` expects a number, got {}",
        v.get_type().name()?
    )))
}

/// The scenario (built-in name or TOML path) with `params` applied and
/// validated, by the library's own constructor.
fn load_scenario(spec: &str, params: Option<&Bound<'_, PyDict>>) -> PyResult<Scenario> {
    if !is_builtin_name(spec) && !Path::new(spec).exists() && looks_like_path(spec) {
        return Err(PyFileNotFoundError::new_err((
            2,
            format!("scenario file {spec}: no such file"),
            spec.to_string(),
        )));
    }
    let mut values = Vec::new();
    if let Some(params) = params {
        for (k, v) in params.iter() {
            let key: String = k.extract()?;
            let value = param_value(&key, &v)?;
            values.push((key, value));
        }
    }
    guarded(|| uavcj::game::scenario_with_values(spec, &values).map_err(to_py))
}

fn looks_like_path(spec: &str) -> bool {
    spec.ends_with(".toml") || spec.contains('/') || spec.contains(std::path::MAIN_SEPARATOR)
}

/// A game and, once asked for, its referee (factored, or joint under a
/// physics that is not a sum over jammers).
struct Cached {
    game: uavcj::game::Game,
    referee: OnceLock<Referee>,
}

impl Cached {
    /// The referee, solved on first use with the GIL released.
    fn referee(&self, py: Python<'_>) -> PyResult<&Referee> {
        if let Some(r) = self.referee.get() {
            return Ok(r);
        }
        let form = LpForm::for_game(&self.game);
        let solved = detached(py, || Referee::solve(&self.game, form))?;
        Ok(self.referee.get_or_init(|| solved))
    }
}

static CACHE: Mutex<Vec<(String, Arc<Cached>)>> = Mutex::new(Vec::new());

/// The game of (spec, params), built once per scenario data (tracks and
/// parameters), so judging many policies of one game solves it once.
fn cached(py: Python<'_>, spec: &str, params: Option<&Bound<'_, PyDict>>) -> PyResult<Arc<Cached>> {
    let scenario = load_scenario(spec, params)?;
    let key = serde_json::to_string(&scenario)
        .map_err(|e| PyRuntimeError::new_err(format!("scenario key: {e}")))?;
    if let Some(hit) = lock_cache().iter().find(|(k, _)| *k == key) {
        return Ok(hit.1.clone());
    }
    let origin = uavcj::game::Game::spec_origin(spec);
    let game = detached(py, move || {
        uavcj::game::Game::with_origin(scenario, &origin)
    })?;
    let entry = Arc::new(Cached {
        game,
        referee: OnceLock::new(),
    });
    let mut cache = lock_cache();
    if cache.len() >= CACHE_SIZE {
        cache.remove(0);
    }
    cache.push((key, entry.clone()));
    Ok(entry)
}

fn lock_cache() -> std::sync::MutexGuard<'static, Vec<(String, Arc<Cached>)>> {
    // A panic while the lock was held leaves the list itself intact.
    CACHE.lock().unwrap_or_else(|p| p.into_inner())
}

/// `obj` as a float64 array: its shape and its entries in C order.
fn float_array(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<(Vec<usize>, Vec<f64>)> {
    let untyped = obj.cast::<PyUntypedArray>().map_err(|_| {
        PyTypeError::new_err(format!(
            "`{name}` must be a numpy float64 array, got {}",
            obj.get_type()
                .name()
                .map(|n| n.to_string())
                .unwrap_or_default()
        ))
    })?;
    let want = numpy::dtype::<f64>(obj.py());
    if !untyped.dtype().is_equiv_to(&want) {
        return Err(PyTypeError::new_err(format!(
            "`{name}` must have dtype float64, got {}",
            untyped.dtype()
        )));
    }
    let typed = obj
        .cast::<PyArrayDyn<f64>>()
        .map_err(|_| PyTypeError::new_err(format!("`{name}` must be a numpy float64 array")))?;
    let view = typed.readonly();
    let view = view.as_array();
    Ok((view.shape().to_vec(), view.iter().copied().collect()))
}

fn shape_text(shape: &[usize]) -> String {
    let parts: Vec<String> = shape.iter().map(usize::to_string).collect();
    format!("({})", parts.join(", "))
}

/// Checks that every row (the last axis) of `data` is a distribution.
fn check_rows(name: &str, shape: &[usize], data: &[f64]) -> PyResult<()> {
    let width = *shape.last().unwrap_or(&1);
    if width == 0 {
        return Err(PyValueError::new_err(format!("`{name}` has empty rows")));
    }
    for (k, row) in data.chunks(width).enumerate() {
        let sum: f64 = row.iter().sum();
        let bad = row.iter().position(|p| !(p.is_finite() && *p >= 0.0));
        if bad.is_some() || (sum - 1.0).abs() > ROW_TOL {
            let mut index = Vec::with_capacity(shape.len() - 1);
            let mut rest = k;
            for &d in shape[..shape.len() - 1].iter().rev() {
                index.push(rest % d);
                rest /= d;
            }
            index.reverse();
            let at: Vec<String> = index.iter().map(usize::to_string).collect();
            let why = match bad {
                Some(j) => format!("entry {j} is {}", row[j]),
                None => format!("it sums to {sum}"),
            };
            return Err(PyValueError::new_err(format!(
                "`{name}`[{}, :] is not a probability distribution: {why} \
                 (rows must be non-negative, finite and sum to 1 within {ROW_TOL:e})",
                at.join(", ")
            )));
        }
    }
    Ok(())
}

/// Red's array as a policy table: per-jammer marginals or a joint policy.
fn red_table(game: &uavcj::game::Game, obj: &Bound<'_, PyAny>) -> PyResult<RedTable> {
    if obj.is_instance_of::<pyo3::types::PyList>() {
        return support_table(game, obj);
    }
    let (t, m, n) = (game.steps(), game.red_count(), game.blue_count());
    let (shape, data) = float_array("red", obj)?;
    let product = [t, n, m, n];
    let joint_width = n.checked_pow(m as u32);
    let joint_shape = match joint_width {
        Some(a) => shape_text(&[t, n, a]),
        None => format!("({t}, {n}, {n}^{m})"),
    };
    let expected = format!(
        "expected per-jammer marginals of shape {} [t, h, jammer, target] or a joint policy \
         of shape {joint_shape} [t, h, a]",
        shape_text(&product)
    );
    if shape == product {
        check_rows("red", &shape, &data)?;
        let width = m * n;
        let table = ProductPolicy::from_fn(game, |s| {
            let k = (s.t * n + s.head) * width;
            data[k..k + width].to_vec()
        })
        .map_err(to_py)?;
        return Ok(RedTable::Product(table));
    }
    if shape.len() == 3 && shape[..2] == [t, n] && Some(shape[2]) == joint_width {
        game.check_joint("a joint Red policy (T, N, N^M)")
            .and_then(|()| uavcj::referee::joint::check_size(game))
            .map_err(|e| PyValueError::new_err(format!("`red`: {e}")))?;
        check_rows("red", &shape, &data)?;
        let a = shape[2];
        let table = PolicyTable::red_from_fn(game, |s| {
            let k = (s.t * n + s.head) * a;
            data[k..k + a].to_vec()
        })
        .map_err(to_py)?;
        return Ok(RedTable::Joint(table));
    }
    Err(PyValueError::new_err(format!(
        "`red` has shape {}; {expected}",
        shape_text(&shape)
    )))
}

/// Red as a support at every state, the form `solve` returns in
/// `red_support`: a T-long list of N-long lists of joint actions, each a
/// dict with `targets` (one per jammer) and `probability`.
fn support_table(game: &uavcj::game::Game, obj: &Bound<'_, PyAny>) -> PyResult<RedTable> {
    let (t, n) = (game.steps(), game.blue_count());
    let bad = |what: String| {
        PyValueError::new_err(format!(
            "`red` as a support: {what}; expected a list over t of lists over h of \
             [{{'targets': [...], 'probability': p}}, ...] as `solve` returns in `red_support`"
        ))
    };
    let steps: Vec<Bound<'_, PyAny>> = obj.try_iter()?.collect::<PyResult<_>>()?;
    if steps.len() != t {
        return Err(bad(format!("{} steps, the game has T = {t}", steps.len())));
    }
    let mut rows: Vec<Vec<(Vec<usize>, f64)>> = Vec::with_capacity(t * n);
    for (ti, step) in steps.iter().enumerate() {
        let heads: Vec<Bound<'_, PyAny>> = step.try_iter()?.collect::<PyResult<_>>()?;
        if heads.len() != n {
            return Err(bad(format!("step {ti} has {} heads, the game has N = {n}", heads.len())));
        }
        for (h, head) in heads.iter().enumerate() {
            let mut state = Vec::new();
            for action in head.try_iter()? {
                let action = action?;
                let at = |key: &str| {
                    action
                        .get_item(key)
                        .map_err(|_| bad(format!("a joint action at (t={ti}, h={h}) has no `{key}`")))
                };
                let targets: Vec<usize> = at("targets")?
                    .extract()
                    .map_err(|_| bad(format!("`targets` at (t={ti}, h={h}) is not a list of node indices")))?;
                let p: f64 = at("probability")?
                    .extract()
                    .map_err(|_| bad(format!("`probability` at (t={ti}, h={h}) is not a number")))?;
                state.push((targets, p));
            }
            rows.push(state);
        }
    }
    let table = uavcj::referee::support::SupportPolicy::from_fn(game, |s| rows[s.t * n + s.head].clone())
        .map_err(to_py)?;
    Ok(RedTable::Support(table))
}

/// Blue's array (T, N, N) as a policy table.
fn blue_table(game: &uavcj::game::Game, obj: &Bound<'_, PyAny>) -> PyResult<PolicyTable> {
    let (t, n) = (game.steps(), game.blue_count());
    let (shape, data) = float_array("blue", obj)?;
    if shape != [t, n, n] {
        return Err(PyValueError::new_err(format!(
            "`blue` has shape {}; expected {} [t, h, b]",
            shape_text(&shape),
            shape_text(&[t, n, n])
        )));
    }
    check_rows("blue", &shape, &data)?;
    PolicyTable::blue_from_fn(game, |s| {
        let k = (s.t * n + s.head) * n;
        data[k..k + n].to_vec()
    })
    .map_err(to_py)
}

/// A JSON value as a Python object (dicts, lists, floats, ints, strings, None).
fn json_to_py<'py>(py: Python<'py>, v: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    use serde_json::Value;
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => PyBool::new(py, *b).to_owned().into_any(),
        Value::Number(x) => match (x.as_i64(), x.as_u64(), x.as_f64()) {
            (Some(i), _, _) => i.into_pyobject(py)?.into_any(),
            (None, Some(u), _) => u.into_pyobject(py)?.into_any(),
            (_, _, Some(f)) => f.into_pyobject(py)?.into_any(),
            _ => py.None().into_bound(py),
        },
        Value::String(s) => s.into_pyobject(py)?.into_any(),
        Value::Array(items) => {
            let list = pyo3::types::PyList::empty(py);
            for item in items {
                list.append(json_to_py(py, item)?)?;
            }
            list.into_any()
        }
        Value::Object(map) => {
            let dict = PyDict::new(py);
            for (k, item) in map {
                dict.set_item(k, json_to_py(py, item)?)?;
            }
            dict.into_any()
        }
    })
}

/// The exact equilibrium: the `uavcj solve --json` object (`value_s0`,
/// `values` T×N, `steps`, `red_support` — Red's equilibrium at every state
/// as joint actions with probabilities —, …) plus `red_marginals`
/// (T, N, M, N), the per-jammer marginals of that equilibrium (an
/// equilibrium themselves only when `red_marginals_are_equilibrium`, i.e.
/// under `physics = "jsr"`), and `blue_strategy` (T, N, N).
#[pyfunction]
#[pyo3(signature = (scenario, form = None, **params))]
fn solve<'py>(
    py: Python<'py>,
    scenario: &str,
    form: Option<&str>,
    params: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    let cached = cached(py, scenario, params)?;
    let game = &cached.game;
    let form = form
        .map(|f| {
            f.parse::<LpForm>().map_err(|_| {
                PyValueError::new_err(format!(
                    "form {f:?}: expected 'factored', 'joint' or 'partition' (or None: the \
                     form the physics and size call for)"
                ))
            })
        })
        .transpose()?;
    let (solution, json) = detached(py, || {
        let solution = referee::solve(game, form, None)?;
        let json = solution.to_json(game);
        Ok((solution, json))
    })?;
    let out = json_to_py(py, &json)?.cast_into::<PyDict>()?;
    let (t, m, n) = (game.steps(), game.red_count(), game.blue_count());
    let red = PyArray1::from_vec(py, solution.red_marginals).reshape([t, n, m, n])?;
    let blue = PyArray1::from_vec(py, solution.blue).reshape([t, n, n])?;
    out.set_item("red_marginals", red)?;
    out.set_item("blue_strategy", blue)?;
    Ok(out)
}

/// Exploitability of Red's policy (and Blue's, when given) against the
/// exact referee (SPEC §1.6). `red` is per-jammer marginals (T, N, M, N), a
/// joint policy (T, N, N^M), or a support — the list `solve` returns in
/// `red_support` — judged as the joint mixture it is. Returns `value_s0`,
/// `exploitability`, `j_vs_mpe`, `form` (`product`, `joint` or `support`)
/// and, with `blue`, `blue_exploitability`, `nash_conv` and `j`.
#[pyfunction]
#[pyo3(signature = (scenario, red, blue = None, **params))]
fn judge<'py>(
    py: Python<'py>,
    scenario: &str,
    red: &Bound<'py, PyAny>,
    blue: Option<&Bound<'py, PyAny>>,
    params: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    let cached = cached(py, scenario, params)?;
    let game = &cached.game;
    let red = red_table(game, red)?;
    let blue = blue.map(|b| blue_table(game, b)).transpose()?;
    let referee = cached.referee(py)?;
    let (exploitability, j_vs_mpe, blue_side) = detached(py, || {
        let s0 = game.initial_state();
        let exploitability = referee::red_exploitability(game, referee, &red)?;
        let j_vs_mpe = referee::evaluate(game, &red, &referee.blue)?[[s0.t, s0.head]];
        let blue_side = match &blue {
            Some(b) => Some((
                referee::blue_exploitability(game, referee, b)?,
                referee::evaluate(game, &red, b)?[[s0.t, s0.head]],
            )),
            None => None,
        };
        Ok((exploitability, j_vs_mpe, blue_side))
    })?;
    let out = PyDict::new(py);
    let value_s0 = referee.value(game.initial_state());
    out.set_item("value_s0", value_s0)?;
    out.set_item("exploitability", exploitability)?;
    out.set_item("j_vs_mpe", j_vs_mpe)?;
    if let Some((blue_exploitability, j)) = blue_side {
        out.set_item("blue_exploitability", blue_exploitability)?;
        out.set_item("nash_conv", exploitability + blue_exploitability)?;
        out.set_item("j", j)?;
    }
    out.set_item(
        "form",
        match red {
            RedTable::Product(_) => "product",
            RedTable::Joint(_) => "joint",
            RedTable::Support(_) => "support",
        },
    )?;
    Ok(out)
}

/// The exact J(π, μ) from s_0.
#[pyfunction]
#[pyo3(signature = (scenario, red, blue, **params))]
fn evaluate<'py>(
    py: Python<'py>,
    scenario: &str,
    red: &Bound<'py, PyAny>,
    blue: &Bound<'py, PyAny>,
    params: Option<&Bound<'py, PyDict>>,
) -> PyResult<f64> {
    let cached = cached(py, scenario, params)?;
    let game = &cached.game;
    let red = red_table(game, red)?;
    let blue = blue_table(game, blue)?;
    detached(py, || {
        let s0 = game.initial_state();
        Ok(referee::evaluate(game, &red, &blue)?[[s0.t, s0.head]])
    })
}

/// One game: transitions, rewards and observations (SPEC §1.3–1.4).
#[pyclass(frozen, module = "uavcj._core", name = "Game")]
struct PyGame {
    cached: Arc<Cached>,
}

impl PyGame {
    fn game(&self) -> &uavcj::game::Game {
        &self.cached.game
    }

    fn state(&self, t: i64, head: i64) -> PyResult<State> {
        let (steps, n) = (self.game().steps() as i64, self.game().blue_count() as i64);
        if !(0..=steps).contains(&t) {
            return Err(PyValueError::new_err(format!(
                "t = {t}: expected 0 ≤ t ≤ T = {steps}"
            )));
        }
        if !(0..n).contains(&head) {
            return Err(PyValueError::new_err(format!(
                "head = {head}: expected 0 ≤ head < N = {n}"
            )));
        }
        Ok(State {
            t: t as usize,
            head: head as usize,
        })
    }
}

#[pymethods]
impl PyGame {
    #[new]
    #[pyo3(signature = (scenario, **params))]
    fn new(py: Python<'_>, scenario: &str, params: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        Ok(PyGame {
            cached: cached(py, scenario, params)?,
        })
    }

    /// The scenario's name.
    #[getter]
    fn name(&self) -> String {
        self.game().name().to_string()
    }
    /// M, the number of jammers.
    #[getter]
    fn red_count(&self) -> usize {
        self.game().red_count()
    }
    /// N, the number of Blue nodes.
    #[getter]
    fn blue_count(&self) -> usize {
        self.game().blue_count()
    }
    /// The horizon T.
    #[getter]
    fn steps(&self) -> usize {
        self.game().steps()
    }
    #[getter]
    fn gamma(&self) -> f64 {
        self.game().gamma()
    }
    #[getter]
    fn initial_head(&self) -> usize {
        self.game().initial_state().head
    }
    /// Length of an observation.
    #[getter]
    fn obs_dim(&self) -> usize {
        self.game().obs_dim()
    }
    /// The game parameters as a dict.
    #[getter]
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let json = serde_json::to_value(self.game().params())
            .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        json_to_py(py, &json)
    }

    /// The §1.3 features of state (t, head), t ≤ T, as float32.
    fn observe<'py>(
        &self,
        py: Python<'py>,
        t: i64,
        head: i64,
    ) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let s = self.state(t, head)?;
        let mut out = vec![0.0f32; self.game().obs_dim()];
        guarded(|| {
            self.game().observe_into(s, &mut out);
            Ok(())
        })?;
        Ok(PyArray1::from_vec(py, out))
    }

    /// One transition from (t, head), t < T: Red's targets (one per jammer)
    /// and Blue's new head b → (reward, next t, next head, done).
    fn step(
        &self,
        t: i64,
        head: i64,
        targets: Vec<i64>,
        b: i64,
    ) -> PyResult<(f64, usize, usize, bool)> {
        let s = self.state(t, head)?;
        let (m, n) = (self.game().red_count(), self.game().blue_count());
        if s.t == self.game().steps() {
            return Err(PyValueError::new_err(
                "the episode has ended: t = T is terminal",
            ));
        }
        if targets.len() != m {
            return Err(PyValueError::new_err(format!(
                "targets: {} given, expected one per jammer (M = {m})",
                targets.len()
            )));
        }
        let mut picked = Vec::with_capacity(m);
        for (i, &k) in targets.iter().enumerate() {
            if !(0..n as i64).contains(&k) {
                return Err(PyValueError::new_err(format!(
                    "red_{i}'s target {k}: expected 0 ≤ target < N = {n}"
                )));
            }
            picked.push(k as usize);
        }
        if !(0..n as i64).contains(&b) {
            return Err(PyValueError::new_err(format!(
                "blue's head {b}: expected 0 ≤ b < N = {n}"
            )));
        }
        let step = guarded(|| Ok(self.game().step_targets(s, &picked, b as usize)))?;
        Ok((step.reward, step.next.t, step.next.head, step.done))
    }

    fn __repr__(&self) -> String {
        format!(
            "Game('{}', M={}, N={}, T={})",
            self.game().name(),
            self.game().red_count(),
            self.game().blue_count(),
            self.game().steps()
        )
    }
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(solve, m)?)?;
    m.add_function(wrap_pyfunction!(judge, m)?)?;
    m.add_function(wrap_pyfunction!(evaluate, m)?)?;
    m.add_class::<PyGame>()?;
    Ok(())
}
