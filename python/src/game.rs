//! The games the binding has built (cached by scenario data), how a
//! `scenario` argument finds its game, and `Game`: transitions, rewards and
//! observations, one at a time or batched over numpy arrays.

use std::sync::{Arc, Mutex, OnceLock};

use numpy::{
    AllowTypeChange, PyArray1, PyArray2, PyArrayDescrMethods, PyArrayLike1, PyArrayLike2,
    PyArrayMethods, PyUntypedArray, PyUntypedArrayMethods,
};
use pyo3::exceptions::{PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use uavcj::game::{Scenario, State};
use uavcj::referee::{LpForm, Referee};

use crate::args::{self, int_arg, type_name};
use crate::runner::{guarded, run, to_py};

/// How many games (with their referees) are kept.
const CACHE_SIZE: usize = 16;

/// A game, the text its errors start with, its scenario data as JSON (its
/// identity: what pickling stores) and, once asked for, its referee.
pub struct Cached {
    pub game: uavcj::game::Game,
    origin: String,
    key: String,
    referee: OnceLock<Referee>,
}

impl Cached {
    /// The referee (factored, or joint under a physics that is not a sum
    /// over jammers), solved on first use.
    pub fn referee(&self, py: Python<'_>) -> PyResult<&Referee> {
        if let Some(r) = self.referee.get() {
            return Ok(r);
        }
        let form = LpForm::for_game(&self.game);
        let solved = run(py, || Referee::solve(&self.game, form))?;
        Ok(self.referee.get_or_init(|| solved))
    }
}

static CACHE: Mutex<Vec<Arc<Cached>>> = Mutex::new(Vec::new());

fn lock_cache() -> std::sync::MutexGuard<'static, Vec<Arc<Cached>>> {
    // A panic while the lock was held leaves the list itself intact.
    CACHE.lock().unwrap_or_else(|p| p.into_inner())
}

/// The game of `scenario`, built once per scenario data (tracks and
/// parameters), so judging many policies of one game solves it once.
fn from_scenario(py: Python<'_>, scenario: Scenario, origin: String) -> PyResult<Arc<Cached>> {
    let key = serde_json::to_string(&scenario)
        .map_err(|e| PyRuntimeError::new_err(format!("scenario key: {e}")))?;
    if let Some(hit) = lock_cache().iter().find(|c| c.key == key) {
        return Ok(hit.clone());
    }
    let game = run(py, || uavcj::game::Game::with_origin(scenario, &origin))?;
    let entry = Arc::new(Cached {
        game,
        origin,
        key,
        referee: OnceLock::new(),
    });
    let mut cache = lock_cache();
    if cache.len() >= CACHE_SIZE {
        cache.remove(0);
    }
    cache.push(entry.clone());
    Ok(entry)
}

/// The game a `scenario` argument names: a Game, an env (its `game`), or
/// a name or path with the keyword parameters applied.
pub fn resolve(
    py: Python<'_>,
    function: &str,
    scenario: &Bound<'_, PyAny>,
    params: Option<&Bound<'_, PyDict>>,
) -> PyResult<Arc<Cached>> {
    if let Some(game) = game_of(scenario)? {
        if let Some(params) = params.filter(|p| !p.is_empty()) {
            let keys: Vec<String> = params.keys().iter().map(|k| k.to_string()).collect();
            return Err(PyTypeError::new_err(format!(
                "{function}(): a Game or env carries its parameters; {} would make this \
                 call's game differ from it (give them to the Game or env instead)",
                keys.join(", ")
            )));
        }
        return Ok(game);
    }
    let spec = args::spec(function, scenario)?;
    spec.check_exists()?;
    let values = args::game_params(function, params)?;
    let text = spec.text().to_string();
    let scenario = guarded(|| uavcj::game::scenario_with_values(&text, &values).map_err(to_py))?;
    from_scenario(py, scenario, uavcj::game::Game::spec_origin(&text))
}

/// A Game, or the Game of an env (its `game`, or its `unwrapped.game`
/// under PettingZoo's wrappers).
fn game_of(v: &Bound<'_, PyAny>) -> PyResult<Option<Arc<Cached>>> {
    if let Ok(g) = v.cast::<PyGame>() {
        return Ok(Some(g.get().cached.clone()));
    }
    if v.is_instance_of::<pyo3::types::PyString>() {
        return Ok(None);
    }
    for path in [&["game"][..], &["unwrapped", "game"][..]] {
        let mut cur = v.clone();
        let mut found = true;
        for attr in path {
            match cur.getattr(*attr) {
                Ok(next) => cur = next,
                Err(_) => {
                    found = false;
                    break;
                }
            }
        }
        if found {
            if let Ok(g) = cur.cast::<PyGame>() {
                return Ok(Some(g.get().cached.clone()));
            }
        }
    }
    Ok(None)
}

/// `Game` rebuilt from its pickled scenario data.
#[pyfunction]
pub fn _game_from_scenario(py: Python<'_>, data: &str, origin: String) -> PyResult<PyGame> {
    guarded(|| {
        let scenario: Scenario = serde_json::from_str(data)
            .map_err(|e| PyValueError::new_err(format!("a pickled uavcj.Game: {e}")))?;
        Ok(PyGame {
            cached: from_scenario(py, scenario, origin)?,
        })
    })
}

/// One game: transitions, rewards and observations.
///
/// ``Game(scenario, **params)``: ``scenario`` is a built-in name or a
/// scenario TOML file (str or os.PathLike), ``params`` the game's keys.
/// A Game is immutable; it pickles as its scenario data and parameters.
#[pyclass(frozen, module = "uavcj._core", name = "Game")]
pub struct PyGame {
    pub cached: Arc<Cached>,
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

/// An integer array argument as int64 (any integer dtype; floats refused).
fn int_array<'py>(name: &str, v: &Bound<'py, PyAny>) -> PyResult<()> {
    let kind = match v.cast::<PyUntypedArray>() {
        Ok(a) => a.dtype().kind(),
        Err(_) => {
            let a = v.py().import("numpy")?.call_method1("asarray", (v,))?;
            let a = a.cast::<PyUntypedArray>()?;
            a.dtype().kind()
        }
    };
    if kind != b'i' && kind != b'u' {
        return Err(PyTypeError::new_err(format!(
            "Game.step_batch(): `{name}` must be an integer array, got dtype kind '{}'",
            kind as char
        )));
    }
    Ok(())
}

#[pymethods]
impl PyGame {
    #[new]
    #[pyo3(signature = (scenario, **params))]
    fn new(
        py: Python<'_>,
        scenario: &Bound<'_, PyAny>,
        params: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        guarded(|| {
            Ok(PyGame {
                cached: resolve(py, "Game", scenario, params)?,
            })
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
    /// The discount factor.
    #[getter]
    fn gamma(&self) -> f64 {
        self.game().gamma()
    }
    /// The head at s_0.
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
        guarded(|| {
            let json = serde_json::to_value(self.game().params())
                .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
            crate::referee::json_to_py(py, &json)
        })
    }

    /// The features of state (t, head), t ≤ T, as float32 (length
    /// `obs_dim`): Red's and Blue's positions, Blue's star around the head,
    /// Red's star, t/T.
    fn observe<'py>(
        &self,
        py: Python<'py>,
        t: &Bound<'py, PyAny>,
        head: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f32>>> {
        guarded(|| {
            let s = self.state(
                int_arg("Game.observe", "t", t)?,
                int_arg("Game.observe", "head", head)?,
            )?;
            let mut out = vec![0.0f32; self.game().obs_dim()];
            self.game().observe_into(s, &mut out);
            Ok(PyArray1::from_vec(py, out))
        })
    }

    /// One transition from (t, head), t < T: Red's targets (one per jammer)
    /// and Blue's new head b → (reward, next t, next head, done).
    fn step(
        &self,
        t: &Bound<'_, PyAny>,
        head: &Bound<'_, PyAny>,
        targets: &Bound<'_, PyAny>,
        b: &Bound<'_, PyAny>,
    ) -> PyResult<(f64, usize, usize, bool)> {
        guarded(|| {
            let f = "Game.step";
            let s = self.state(int_arg(f, "t", t)?, int_arg(f, "head", head)?)?;
            let b = int_arg(f, "b", b)?;
            let (m, n) = (self.game().red_count(), self.game().blue_count());
            if s.t == self.game().steps() {
                return Err(PyValueError::new_err(
                    "the episode has ended: t = T is terminal",
                ));
            }
            // A list of ints converts at once; anything else entry by entry.
            let given: Vec<i64> = match targets.extract::<Vec<i64>>() {
                Ok(v) if targets.is_instance_of::<pyo3::types::PyList>() => v,
                _ => targets
                    .try_iter()?
                    .map(|k| int_arg(f, "targets", &k?))
                    .collect::<PyResult<_>>()?,
            };
            let mut picked = Vec::with_capacity(m);
            for (i, &k) in given.iter().enumerate() {
                if !(0..n as i64).contains(&k) {
                    return Err(PyValueError::new_err(format!(
                        "red_{i}'s target {k}: expected 0 ≤ target < N = {n}"
                    )));
                }
                picked.push(k as usize);
            }
            if picked.len() != m {
                return Err(PyValueError::new_err(format!(
                    "targets: {} given, expected one per jammer (M = {m})",
                    picked.len()
                )));
            }
            if !(0..n as i64).contains(&b) {
                return Err(PyValueError::new_err(format!(
                    "blue's head {b}: expected 0 ≤ b < N = {n}"
                )));
            }
            let step = self.game().step_targets(s, &picked, b as usize);
            Ok((step.reward, step.next.t, step.next.head, step.done))
        })
    }

    /// `step` for a batch of B states at once: `t`, `head` and `b` of shape
    /// (B,), `targets` of shape (B, M), integer arrays → (reward float64,
    /// next t int64, next head int64, done bool), each of shape (B,).
    /// Every entry is checked before any is stepped.
    fn step_batch<'py>(
        &self,
        py: Python<'py>,
        t: &Bound<'py, PyAny>,
        head: &Bound<'py, PyAny>,
        targets: &Bound<'py, PyAny>,
        b: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        guarded(|| {
            for (name, v) in [("t", t), ("head", head), ("targets", targets), ("b", b)] {
                int_array(name, v)?;
            }
            let one = |name: &str,
                       v: &Bound<'py, PyAny>|
             -> PyResult<PyArrayLike1<'py, i64, AllowTypeChange>> {
                v.extract().map_err(|_| {
                    PyValueError::new_err(format!(
                        "Game.step_batch(): `{name}` must be one-dimensional, got {}",
                        type_name(v)
                    ))
                })
            };
            let (t, head, b) = (one("t", t)?, one("head", head)?, one("b", b)?);
            let targets: PyArrayLike2<'py, i64, AllowTypeChange> =
                targets.extract().map_err(|_| {
                    PyValueError::new_err("Game.step_batch(): `targets` must have shape (B, M)")
                })?;
            let (t, head, b, targets) = (
                t.as_array(),
                head.as_array(),
                b.as_array(),
                targets.as_array(),
            );
            let game = self.game();
            let (steps, m, n) = (
                game.steps() as i64,
                game.red_count(),
                game.blue_count() as i64,
            );
            let batch = t.len();
            if head.len() != batch || b.len() != batch || targets.shape() != [batch, m] {
                return Err(PyValueError::new_err(format!(
                    "Game.step_batch(): shapes t {:?}, head {:?}, targets {:?}, b {:?}; expected \
                     (B,), (B,), (B, M = {m}), (B,)",
                    t.shape(),
                    head.shape(),
                    targets.shape(),
                    b.shape()
                )));
            }
            let bad = |name: &str, k: usize, v: i64, range: String| {
                PyValueError::new_err(format!(
                    "Game.step_batch(): `{name}`[{k}] = {v}: expected {range}"
                ))
            };
            for k in 0..batch {
                if !(0..steps).contains(&t[k]) {
                    return Err(bad("t", k, t[k], format!("0 ≤ t < T = {steps}")));
                }
                if !(0..n).contains(&head[k]) {
                    return Err(bad("head", k, head[k], format!("0 ≤ head < N = {n}")));
                }
                if !(0..n).contains(&b[k]) {
                    return Err(bad("b", k, b[k], format!("0 ≤ b < N = {n}")));
                }
                if let Some(&x) = targets.row(k).iter().find(|x| !(0..n).contains(*x)) {
                    return Err(bad(
                        "targets",
                        k,
                        x,
                        format!("every target in 0 ≤ target < N = {n}"),
                    ));
                }
            }
            let mut reward = Vec::with_capacity(batch);
            let mut next_t = Vec::with_capacity(batch);
            let mut next_head = Vec::with_capacity(batch);
            let mut done = Vec::with_capacity(batch);
            let mut picked = vec![0usize; m];
            for k in 0..batch {
                for (p, &x) in picked.iter_mut().zip(targets.row(k)) {
                    *p = x as usize;
                }
                let s = State {
                    t: t[k] as usize,
                    head: head[k] as usize,
                };
                let step = game.step_targets(s, &picked, b[k] as usize);
                reward.push(step.reward);
                next_t.push(step.next.t as i64);
                next_head.push(step.next.head as i64);
                done.push(step.done);
            }
            PyTuple::new(
                py,
                [
                    PyArray1::from_vec(py, reward).into_any(),
                    PyArray1::from_vec(py, next_t).into_any(),
                    PyArray1::from_vec(py, next_head).into_any(),
                    PyArray1::from_vec(py, done).into_any(),
                ],
            )
        })
    }

    /// `observe` for a batch: `t` and `head` integer arrays of shape (B,)
    /// → float32 (B, obs_dim).
    fn observe_batch<'py>(
        &self,
        py: Python<'py>,
        t: &Bound<'py, PyAny>,
        head: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f32>>> {
        guarded(|| {
            int_array("t", t)?;
            int_array("head", head)?;
            let t: PyArrayLike1<'py, i64, AllowTypeChange> = t.extract()?;
            let head: PyArrayLike1<'py, i64, AllowTypeChange> = head.extract()?;
            let (t, head) = (t.as_array(), head.as_array());
            if t.len() != head.len() {
                return Err(PyValueError::new_err(
                    "Game.observe_batch(): `t` and `head` differ in length",
                ));
            }
            let d = self.game().obs_dim();
            let mut out = vec![0.0f32; t.len() * d];
            for (k, row) in out.chunks_mut(d).enumerate() {
                let s = self.state(t[k], head[k])?;
                self.game().observe_into(s, row);
            }
            PyArray1::from_vec(py, out).reshape([t.len(), d])
        })
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
        guarded(|| {
            let py = slf.py();
            let rebuild = py.import("uavcj._core")?.getattr("_game_from_scenario")?;
            let c = &slf.get().cached;
            PyTuple::new(
                py,
                [
                    rebuild,
                    PyTuple::new(py, [c.key.clone(), c.origin.clone()])?.into_any(),
                ],
            )
        })
    }

    /// A Game is immutable: copies are the Game itself.
    fn __copy__(slf: Bound<'_, Self>) -> Bound<'_, Self> {
        slf
    }
    fn __deepcopy__<'py>(slf: Bound<'py, Self>, _memo: &Bound<'py, PyAny>) -> Bound<'py, Self> {
        slf
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .cast::<PyGame>()
            .is_ok_and(|o| o.get().cached.key == self.cached.key)
    }

    fn __hash__(&self) -> u64 {
        use std::hash::{Hash, Hasher};
        let mut h = std::collections::hash_map::DefaultHasher::new();
        self.cached.key.hash(&mut h);
        h.finish()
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
