//! Saving and loading a network (and optionally its Adam state) as JSON.
//!
//! The file records the float type, activation and layer sizes, then every
//! array as its shape plus a space-separated list of numbers in shortest
//! round-trip exponent form (`{:e}`), parsed back with Rust's correctly
//! rounded `str::parse` — so a reload is bit-identical (JSON numbers would go
//! through serde_json's approximate float parser). Scalar hyper-parameters are
//! stored the same way. Files are written atomically: a temporary file in the
//! same directory, flushed, then renamed over the target.
//!
//! Any mismatch (unknown format, other float type, shapes that do not chain,
//! value counts, a template of another architecture) is an `Error::Model`;
//! an unreadable file is an `Error::Io`.

use std::fs;

use std::path::Path;

use ndarray::{Array1, Array2};
use serde::{Deserialize, Serialize};

use super::adam::AdamHyper;
use super::{Activation, Adam, Mlp, Params, Scalar, model_err};
use crate::{Error, Result};

const FORMAT: &str = "uavcj-nn-checkpoint/1";

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileRec {
    format: String,
    float: String,
    activation: Activation,
    sizes: Vec<usize>,
    /// w_0, b_0, w_1, b_1, …
    params: Vec<ArrayRec>,
    adam: Option<AdamRec>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ArrayRec {
    shape: Vec<usize>,
    data: String,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct AdamRec {
    lr: String,
    beta1: String,
    beta2: String,
    eps: String,
    clip_norm: Option<String>,
    t: u64,
    m: Vec<ArrayRec>,
    v: Vec<ArrayRec>,
}

fn num_str<T: std::fmt::LowerExp>(x: T) -> String {
    format!("{x:e}")
}

fn arrays_out<T: Scalar>(p: &Params<T>) -> Vec<ArrayRec> {
    let rec = |shape: &[usize], it: &mut dyn Iterator<Item = &T>| {
        let data = it.map(|&v| num_str(v)).collect::<Vec<_>>().join(" ");
        ArrayRec {
            shape: shape.to_vec(),
            data,
        }
    };
    let mut out = Vec::with_capacity(2 * p.n_layers());
    for (w, b) in p.w.iter().zip(&p.b) {
        out.push(rec(w.shape(), &mut w.iter()));
        out.push(rec(b.shape(), &mut b.iter()));
    }
    out
}

/// Writes `net` (and `adam`, if given) to `path` atomically.
pub fn save<T: Scalar>(path: &Path, net: &Mlp<T>, adam: Option<&Adam<T>>) -> Result<()> {
    let adam = adam.map(|a| AdamRec {
        lr: num_str(a.hyper.lr),
        beta1: num_str(a.hyper.beta1),
        beta2: num_str(a.hyper.beta2),
        eps: num_str(a.hyper.eps),
        clip_norm: a.hyper.clip_norm.map(num_str),
        t: a.steps(),
        m: arrays_out(a.first_moment()),
        v: arrays_out(a.second_moment()),
    });
    let rec = FileRec {
        format: FORMAT.to_string(),
        float: T::NAME.to_string(),
        activation: net.activation(),
        sizes: net.sizes().to_vec(),
        params: arrays_out(net.params()),
        adam,
    };
    let text = serde_json::to_string(&rec).map_err(|e| model_err(what(path), e.to_string()))?;
    crate::fsio::write_atomic(path, text.as_bytes())
}

fn what(path: &Path) -> String {
    format!("model file {}", path.display())
}

/// Reads a network and its optimiser state (if saved) from `path`.
pub fn load<T: Scalar>(path: &Path) -> Result<(Mlp<T>, Option<Adam<T>>)> {
    let text = fs::read_to_string(path).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let w = what(path);
    let err = |m: String| model_err(w.clone(), m);
    let rec: FileRec =
        serde_json::from_str(&text).map_err(|e| err(format!("not a checkpoint: {e}")))?;
    if rec.format != FORMAT {
        return Err(err(format!("format `{}`, expected `{FORMAT}`", rec.format)));
    }
    if rec.float != T::NAME {
        return Err(err(format!(
            "saved as {}, loading as {}",
            rec.float,
            T::NAME
        )));
    }
    if rec.sizes.len() < 2 {
        return Err(err(format!(
            "layer sizes {:?}: need input and output",
            rec.sizes
        )));
    }
    let params =
        arrays_in::<T>(&rec.params, &rec.sizes).map_err(|m| err(format!("weights: {m}")))?;
    let net = Mlp::from_params(rec.activation, params).map_err(|e| err(e.to_string()))?;
    let adam = match rec.adam {
        None => None,
        Some(a) => {
            let f = |s: &str, key: &str| {
                s.parse::<f64>()
                    .map_err(|e| err(format!("adam {key} `{s}`: {e}")))
            };
            let hyper = AdamHyper {
                lr: f(&a.lr, "lr")?,
                beta1: f(&a.beta1, "beta1")?,
                beta2: f(&a.beta2, "beta2")?,
                eps: f(&a.eps, "eps")?,
                clip_norm: a
                    .clip_norm
                    .as_deref()
                    .map(|c| f(c, "clip_norm"))
                    .transpose()?,
            };
            let m = arrays_in::<T>(&a.m, &rec.sizes).map_err(|m| err(format!("adam m: {m}")))?;
            let v = arrays_in::<T>(&a.v, &rec.sizes).map_err(|m| err(format!("adam v: {m}")))?;
            Some(Adam::from_state(hyper, a.t, m, v).map_err(|e| err(e.to_string()))?)
        }
    };
    Ok((net, adam))
}

/// Like [`load`], but the saved network must have `template`'s layer sizes
/// and activation (e.g. the network a learner was configured to build).
pub fn load_matching<T: Scalar>(
    path: &Path,
    template: &Mlp<T>,
) -> Result<(Mlp<T>, Option<Adam<T>>)> {
    let (net, adam) = load::<T>(path)?;
    if net.sizes() != template.sizes() || net.activation() != template.activation() {
        return Err(model_err(
            what(path),
            format!(
                "saved network {:?} {} does not match expected {:?} {}",
                net.sizes(),
                net.activation().name(),
                template.sizes(),
                template.activation().name()
            ),
        ));
    }
    Ok((net, adam))
}

fn arrays_in<T: Scalar>(
    recs: &[ArrayRec],
    sizes: &[usize],
) -> std::result::Result<Params<T>, String> {
    let n_layers = sizes.len() - 1;
    if recs.len() != 2 * n_layers {
        return Err(format!(
            "{} arrays for {} layers (expected {})",
            recs.len(),
            n_layers,
            2 * n_layers
        ));
    }
    let values = |r: &ArrayRec, expect: &[usize]| -> std::result::Result<Vec<T>, String> {
        if r.shape != expect {
            return Err(format!(
                "array of shape {:?}, expected {:?}",
                r.shape, expect
            ));
        }
        let v = r
            .data
            .split_ascii_whitespace()
            .map(|s| s.parse::<T>().map_err(|_| format!("`{s}` is not a number")))
            .collect::<std::result::Result<Vec<T>, String>>()?;
        let n: usize = expect.iter().product();
        if v.len() != n {
            return Err(format!(
                "array of shape {expect:?} has {} values, expected {n}",
                v.len()
            ));
        }
        Ok(v)
    };
    let mut p = Params {
        w: Vec::with_capacity(n_layers),
        b: Vec::with_capacity(n_layers),
    };
    for l in 0..n_layers {
        let (din, dout) = (sizes[l], sizes[l + 1]);
        let w = values(&recs[2 * l], &[din, dout])?;
        let b = values(&recs[2 * l + 1], &[dout])?;
        p.w.push(Array2::from_shape_vec((din, dout), w).map_err(|e| e.to_string())?);
        p.b.push(Array1::from(b));
    }
    Ok(p)
}
