//! `solve`, `judge` and `evaluate`: the referee's numbers, and the policy
//! arrays they take (converted by `numpy.asarray(..., dtype=float64)`,
//! every row checked to be a distribution, or normalised when asked).

use numpy::{AllowTypeChange, PyArray1, PyArrayLikeDyn, PyArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyList, PyTuple};

use uavcj::referee::joint::PolicyTable;
use uavcj::referee::product::ProductPolicy;
use uavcj::referee::{self, LpForm, RedTable};

use crate::args::{bool_arg, float_arg, type_name};
use crate::game::resolve;
use crate::runner::{guarded, python_wording, run, to_py};

/// The default tolerance on a row's sum.
pub const DEFAULT_TOL: f64 = 1e-9;

/// How rows are checked: within `tol` of summing to 1, or normalised.
#[derive(Clone, Copy)]
struct Rows {
    normalize: bool,
    tol: f64,
}

impl Rows {
    fn new(function: &str, normalize: &Bound<'_, PyAny>, tol: &Bound<'_, PyAny>) -> PyResult<Rows> {
        let normalize = bool_arg(function, "normalize", normalize)?;
        let tol = float_arg(function, "tol", tol)?;
        if !(tol.is_finite() && tol >= 0.0) {
            return Err(PyValueError::new_err(format!(
                "{function}(): `tol` = {tol}: expected a finite tolerance ≥ 0"
            )));
        }
        Ok(Rows { normalize, tol })
    }
}

/// `obj` as float64 (numpy.asarray): its shape and entries in C order.
fn float_array(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<(Vec<usize>, Vec<f64>)> {
    let array: PyArrayLikeDyn<'_, f64, AllowTypeChange> = obj.extract().map_err(|e| {
        PyTypeError::new_err(format!(
            "`{name}` must be an array of probabilities (anything numpy.asarray(..., \
             dtype=float64) takes), got {}: {e}",
            type_name(obj)
        ))
    })?;
    let view = array.as_array();
    Ok((view.shape().to_vec(), view.iter().copied().collect()))
}

fn shape_text(shape: &[usize]) -> String {
    let parts: Vec<String> = shape.iter().map(usize::to_string).collect();
    format!("({})", parts.join(", "))
}

/// The index of row `k` of an array of `shape`, as "i, j, ...".
fn row_index(shape: &[usize], k: usize) -> String {
    let mut index = Vec::with_capacity(shape.len().saturating_sub(1));
    let mut rest = k;
    for &d in shape[..shape.len().saturating_sub(1)].iter().rev() {
        index.push(rest % d.max(1));
        rest /= d.max(1);
    }
    index.reverse();
    let at: Vec<String> = index.iter().map(usize::to_string).collect();
    at.join(", ")
}

/// Checks that every row (the last axis) of `data` is a distribution within
/// `rows.tol` (any positive sum when `rows.normalize`), and divides each row
/// by its sum.
fn check_rows(name: &str, shape: &[usize], data: &mut [f64], rows: Rows) -> PyResult<()> {
    let width = *shape.last().unwrap_or(&1);
    if width == 0 {
        return Err(PyValueError::new_err(format!("`{name}` has empty rows")));
    }
    let tol = rows.tol;
    for (k, row) in data.chunks_mut(width).enumerate() {
        let sum: f64 = row.iter().sum();
        let bad = row.iter().position(|p| !(p.is_finite() && *p >= 0.0));
        let why = match bad {
            Some(j) => Some(format!("entry {j} is {}", row[j])),
            None if rows.normalize && sum <= 0.0 => Some("it sums to 0".to_string()),
            None if !rows.normalize && (sum - 1.0).abs() > tol => Some(format!("it sums to {sum}")),
            None => None,
        };
        if let Some(why) = why {
            let rule = if rows.normalize {
                "with normalize=True, rows must be non-negative and finite with a positive sum"
                    .to_string()
            } else {
                format!(
                    "rows must be non-negative, finite and sum to 1 within tol = {tol:e}; pass \
                     normalize=True to divide each row by its sum"
                )
            };
            return Err(PyValueError::new_err(format!(
                "`{name}`[{}, :] is not a probability distribution: {why} ({rule})",
                row_index(shape, k)
            )));
        }
        // Within `tol` of 1 (or any positive sum, normalising): the row the
        // library gets sums to 1 to rounding.
        if sum != 1.0 {
            row.iter_mut().for_each(|p| *p /= sum);
        }
    }
    Ok(())
}

/// True for the list form of `red_support`: lists over t and h of lists of
/// dicts.
fn is_support(obj: &Bound<'_, PyAny>) -> PyResult<bool> {
    let mut cur = obj.clone();
    for _ in 0..3 {
        if !(cur.is_instance_of::<PyList>() || cur.is_instance_of::<PyTuple>()) || cur.len()? == 0 {
            return Ok(false);
        }
        cur = cur.get_item(0)?;
    }
    Ok(cur.is_instance_of::<PyDict>())
}

/// Red's array as a policy table: per-jammer marginals, a joint policy or
/// a support.
fn red_table(game: &uavcj::game::Game, obj: &Bound<'_, PyAny>, rows: Rows) -> PyResult<RedTable> {
    if is_support(obj)? {
        return support_table(game, obj);
    }
    let (t, m, n) = (game.steps(), game.red_count(), game.blue_count());
    let (shape, mut data) = float_array("red", obj)?;
    let product = [t, n, m, n];
    let joint_width = n.checked_pow(m as u32);
    let joint_shape = match joint_width {
        Some(a) => shape_text(&[t, n, a]),
        None => format!("({t}, {n}, {n}^{m})"),
    };
    if shape == product {
        check_rows("red", &shape, &mut data, rows)?;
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
            .map_err(|e| PyValueError::new_err(python_wording(&format!("`red`: {e}"))))?;
        check_rows("red", &shape, &mut data, rows)?;
        let a = shape[2];
        let table = PolicyTable::red_from_fn(game, |s| {
            let k = (s.t * n + s.head) * a;
            data[k..k + a].to_vec()
        })
        .map_err(to_py)?;
        return Ok(RedTable::Joint(table));
    }
    Err(PyValueError::new_err(format!(
        "`red` has shape {}; expected per-jammer marginals of shape {} [t, h, jammer, target] \
         or a joint policy of shape {joint_shape} [t, h, a]",
        shape_text(&shape),
        shape_text(&product)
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
            return Err(bad(format!(
                "step {ti} has {} heads, the game has N = {n}",
                heads.len()
            )));
        }
        for (h, head) in heads.iter().enumerate() {
            let mut state = Vec::new();
            for action in head.try_iter()? {
                let action = action?;
                let at = |key: &str| {
                    action.get_item(key).map_err(|_| {
                        bad(format!("a joint action at (t={ti}, h={h}) has no `{key}`"))
                    })
                };
                let targets: Vec<usize> = at("targets")?.extract().map_err(|_| {
                    bad(format!(
                        "`targets` at (t={ti}, h={h}) is not a list of node indices"
                    ))
                })?;
                let p: f64 = at("probability")?.extract().map_err(|_| {
                    bad(format!("`probability` at (t={ti}, h={h}) is not a number"))
                })?;
                state.push((targets, p));
            }
            rows.push(state);
        }
    }
    let table =
        uavcj::referee::support::SupportPolicy::from_fn(game, |s| rows[s.t * n + s.head].clone())
            .map_err(to_py)?;
    Ok(RedTable::Support(table))
}

/// Blue's array (T, N, N) as a policy table.
fn blue_table(
    game: &uavcj::game::Game,
    obj: &Bound<'_, PyAny>,
    rows: Rows,
) -> PyResult<PolicyTable> {
    let (t, n) = (game.steps(), game.blue_count());
    let (shape, mut data) = float_array("blue", obj)?;
    if shape != [t, n, n] {
        return Err(PyValueError::new_err(format!(
            "`blue` has shape {}; expected {} [t, h, b]",
            shape_text(&shape),
            shape_text(&[t, n, n])
        )));
    }
    check_rows("blue", &shape, &mut data, rows)?;
    PolicyTable::blue_from_fn(game, |s| {
        let k = (s.t * n + s.head) * n;
        data[k..k + n].to_vec()
    })
    .map_err(to_py)
}

/// A JSON value as a Python object (dicts, lists, floats, ints, strings, None).
pub fn json_to_py<'py>(py: Python<'py>, v: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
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
            let list = PyList::empty(py);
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

/// The exact Markov perfect equilibrium of the game.
///
/// ``scenario`` is a built-in name (3v3, 4v4, 5v5, 2v2-toy, line-MvN), a
/// scenario TOML file (str or os.PathLike), a ``Game`` or an env (then no
/// ``params``); ``params`` are the game's keys. ``form`` is 'factored',
/// 'joint', 'partition' or None (the form the physics and size call for).
///
/// Returns a dict: ``scenario``, ``red_jammers`` (M), ``blue_nodes`` (N),
/// ``steps`` (T), ``actions`` (N^M, or None beyond the joint form),
/// ``initial_head``, ``physics``, ``value_s0`` (V*_0(s_0)), ``values``
/// (T×N list: V*_t(h)), ``blue_strategy_s0``, ``red_marginals_s0``,
/// ``red_marginals_are_equilibrium``, ``red_top_actions_s0``,
/// ``red_support`` (Red's equilibrium at every state: a T×N list of lists
/// of ``{'action', 'targets', 'probability'}``), ``lp_form``, ``lp_method``,
/// ``lp_solver``, ``lp_solves``, ``row_generation_rounds``,
/// ``value_error_bound``, ``solve_seconds``, ``params``, and two arrays:
/// ``red_marginals`` (T, N, M, N) [t, h, jammer, target], the per-jammer
/// marginals of Red's equilibrium, and ``blue_strategy`` (T, N, N)
/// [t, h, b], Blue's equilibrium.
///
/// The marginals are an equilibrium themselves only under
/// ``physics='jsr'`` (``red_marginals_are_equilibrium`` says when): under
/// 'outage' and 'rate' Red's equilibrium is the joint mixture in
/// ``red_support``, which ``judge`` takes as it is.
///
/// Ctrl-C stops the solve at its next stage (KeyboardInterrupt).
#[pyfunction]
#[pyo3(signature = (scenario, form = None, **params))]
pub fn solve<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    form: Option<&Bound<'py, PyAny>>,
    params: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    guarded(|| {
        let form = match form.filter(|f| !f.is_none()) {
            None => None,
            Some(f) => {
                let text: String = f.extract().map_err(|_| {
                    PyTypeError::new_err(format!(
                        "solve(): `form` must be a str or None, got {}",
                        type_name(f)
                    ))
                })?;
                Some(text.parse::<LpForm>().map_err(|_| {
                    PyValueError::new_err(format!(
                        "solve(): form {text:?}: expected 'factored', 'joint' or 'partition' (or \
                         None: the form the physics and size call for)"
                    ))
                })?)
            }
        };
        let cached = resolve(py, "solve", scenario, params)?;
        let game = &cached.game;
        let (solution, json) = run(py, || {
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
    })
}

/// Exploitability of Red's policy (and Blue's, when given) against the
/// exact referee.
///
/// ``scenario`` is as for ``solve``: a name or path with ``params``, or a
/// ``Game`` or env, so that the judged game is the trained one.
///
/// ``red`` is per-jammer marginals (T, N, M, N) [t, h, jammer, target], a
/// joint policy (T, N, N^M) [t, h, a] with a = sum_i a_i N^i, or a support
/// (the list ``solve`` returns in ``red_support``), judged as the joint
/// mixture it is. ``blue`` is (T, N, N) [t, h, b]. Arrays are converted
/// with ``numpy.asarray(..., dtype=float64)`` (float32, lists), and every
/// row must be a distribution: non-negative, finite, summing to 1 within
/// ``tol`` (default ``DEFAULT_TOL`` = 1e-9; a float32 softmax is off by
/// ~1e-7, so pass ``tol=1e-6`` or ``normalize=True`` for one); with
/// ``normalize=True`` any positive sum is accepted. Every row is then
/// divided by its sum.
///
/// Returns a dict: ``value_s0`` (V*_0(s_0)), ``exploitability`` (of Red:
/// V*_0 − min_mu J(pi, mu)), ``j_vs_mpe`` (J(pi, mu*)), ``form`` ('product',
/// 'joint' or 'support': how Red was read) and, with ``blue``,
/// ``blue_exploitability``, ``nash_conv`` (their sum) and ``j``
/// (J(pi, mu)).
#[pyfunction]
#[pyo3(signature = (scenario, red, blue = None, *, normalize = None, tol = None, **params))]
#[allow(clippy::too_many_arguments)]
pub fn judge<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    red: &Bound<'py, PyAny>,
    blue: Option<&Bound<'py, PyAny>>,
    normalize: Option<&Bound<'py, PyAny>>,
    tol: Option<&Bound<'py, PyAny>>,
    params: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    guarded(|| {
        let rows = rows_arg(py, "judge", normalize, tol)?;
        let cached = resolve(py, "judge", scenario, params)?;
        let game = &cached.game;
        let red = red_table(game, red, rows)?;
        let blue = blue
            .filter(|b| !b.is_none())
            .map(|b| blue_table(game, b, rows))
            .transpose()?;
        let referee = cached.referee(py)?;
        let (exploitability, j_vs_mpe, blue_side) = run(py, || {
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
        out.set_item("value_s0", referee.value(game.initial_state()))?;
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
    })
}

fn rows_arg<'py>(
    py: Python<'py>,
    function: &str,
    normalize: Option<&Bound<'py, PyAny>>,
    tol: Option<&Bound<'py, PyAny>>,
) -> PyResult<Rows> {
    let no = PyBool::new(py, false).to_owned().into_any();
    let default_tol = DEFAULT_TOL.into_pyobject(py)?.into_any();
    Rows::new(
        function,
        normalize.filter(|v| !v.is_none()).unwrap_or(&no),
        tol.filter(|v| !v.is_none()).unwrap_or(&default_tol),
    )
}

/// The exact J(pi, mu) from s_0 (a float); ``scenario``, ``red``, ``blue``,
/// ``normalize`` and ``tol`` as for ``judge``.
#[pyfunction]
#[pyo3(signature = (scenario, red, blue, *, normalize = None, tol = None, **params))]
pub fn evaluate<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    red: &Bound<'py, PyAny>,
    blue: &Bound<'py, PyAny>,
    normalize: Option<&Bound<'py, PyAny>>,
    tol: Option<&Bound<'py, PyAny>>,
    params: Option<&Bound<'py, PyDict>>,
) -> PyResult<f64> {
    guarded(|| {
        let rows = rows_arg(py, "evaluate", normalize, tol)?;
        let cached = resolve(py, "evaluate", scenario, params)?;
        let game = &cached.game;
        let red = red_table(game, red, rows)?;
        let blue = blue_table(game, blue, rows)?;
        run(py, || {
            let s0 = game.initial_state();
            Ok(referee::evaluate(game, &red, &blue)?[[s0.t, s0.head]])
        })
    })
}
