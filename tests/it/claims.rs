//! Every number in paper.md and README.md that comes from a committed table
//! carries its source, and this test recomputes each one from the committed
//! files under `results/` and compares it with the printed digits.
//!
//! A source is an HTML comment right after the number (and its unit), on the
//! same line; it renders as nothing:
//!
//! ```text
//! 48.5 %<!-- claim: results/table4/quality.csv; size=3v3, algorithm=m2ac; one(100*exploitability_mean/exact_value_s0) -->
//! ```
//!
//! `<!-- claim: FILE; FILTER; EXPR -->`, three fields separated by `;`:
//!
//! - FILE: a `.csv` or `.parquet` file, relative to the repository root; or
//!   `GRID/curves.parquet#reach`, the per-run table the sustained rule
//!   derives from a grid's committed tables (`uavcj::report::quality`, as
//!   `uavcj report` does): one row per run and quality level, with columns
//!   run_id, scenario, key (the report's algorithm key, e.g. `maql-native`),
//!   seed, axes, q_label (`uniform`, `10 %`, `5 %`, `3 %`, `1 %`), q,
//!   reached (1 or 0), and where reached episode, env_steps, wall_seconds,
//!   cpu_seconds at the first checkpoint of the sustained stretch.
//! - FILTER: `*` (every row) or conditions joined by `,`, all of which must
//!   hold: `col=v`, `col!=v`, `col<v`, `col<=v`, `col>v`, `col>=v`, and
//!   `col~v` (the text contains v). A value that parses as a number is
//!   compared as a number where the cell is one, otherwise as text;
//!   `col=null` / `col!=null` test for a null cell, `col=@other` /
//!   `col!=@other` compare with another column of the row; `'…'` quotes a value
//!   holding `,` `;` or spaces.
//! - EXPR: arithmetic (`+ - * /`, parentheses, numbers such as `100` or
//!   `1e6`) over aggregates `AGG(ROWEXPR)` or `AGG(ROWEXPR where FILTER)`.
//!   ROWEXPR is arithmetic over column names (and `abs(…)`), evaluated on
//!   every selected row; a `where` narrows the rows of that aggregate only.
//!   `AGG(ROWEXPR from FILE2 where FILTER2)` reads another file, with its
//!   own filter only (a ratio across two tables). AGG is `one` (the
//!   value of the only selected row: more or fewer is an error), `first`,
//!   `mean`, `median` (linear interpolation between order statistics),
//!   `iqm` (`uavcj::stats::iqm`: the mean after dropping ⌊n/4⌋ values at
//!   each end, so the middle 3 of 5 seeds), `min`, `max`, `sum`, `count`
//!   and `std` (sample, n − 1). `iqm_lo`/`iqm_hi` (and `mean_lo`/`mean_hi`)
//!   are the ends of the report's 95 % bootstrap interval of that
//!   statistic, `AGG(ROWEXPR … named 'NAME')`, NAME the report's seed for
//!   that cell (e.g. `ttq/3v3/maql-native/1 %/cpu`); rows in the report's
//!   order (seed, then run id).
//!
//! The printed number is the last number before the comment on its line
//! (after the previous comment, if any): digits with an optional sign (`−`
//! or `-`, `+`), thousands grouped by spaces (`13 323.1`) and decimals. Its
//! decimals set the rounding: the value is formatted with Rust's `{:.N}`,
//! i.e. the exact binary value rounded to the nearest N-decimal number, ties
//! to even (the rounding `uavcj report` prints with), and must equal the
//! printed digits exactly. A malformed comment, a missing file or column,
//! an empty selection, a null or text cell inside an expression, or a
//! comment with no number before it is a failure, as is a wrong digit.

use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use polars::prelude::{DataType, ParquetReader, SerReader};

/// The documents whose numbers are checked.
const DOCUMENTS: &[&str] = &["paper.md", "README.md"];

/// Fewer checked numbers than this means sources were lost, not fixed.
const MIN_CLAIMS: usize = 1200;

// ---------------------------------------------------------------- tables

/// One cell: its text, and its value where it is a number.
#[derive(Debug, Clone)]
struct Cell {
    text: String,
    num: Option<f64>,
    null: bool,
}

#[derive(Debug)]
struct Table {
    columns: Vec<String>,
    rows: Vec<Vec<Cell>>,
}

impl Table {
    fn column(&self, name: &str, file: &str) -> Result<usize, String> {
        self.columns.iter().position(|c| c == name).ok_or_else(|| {
            format!("{file} has no column `{name}` (columns: {})", self.columns.join(", "))
        })
    }
}

fn text_cell(text: &str) -> Cell {
    Cell {
        text: text.to_string(),
        num: text.trim().parse::<f64>().ok(),
        null: text.is_empty(),
    }
}

/// A CSV with a header line; fields may be double-quoted (`""` escapes a
/// quote), as the report writes them.
fn parse_csv(text: &str) -> Result<Table, String> {
    let mut records: Vec<Vec<String>> = Vec::new();
    let mut field = String::new();
    let mut record = Vec::new();
    let mut quoted = false;
    let mut chars = text.chars().peekable();
    while let Some(c) = chars.next() {
        match (quoted, c) {
            (true, '"') if chars.peek() == Some(&'"') => {
                chars.next();
                field.push('"');
            }
            (true, '"') => quoted = false,
            (true, c) => field.push(c),
            (false, '"') => quoted = true,
            (false, ',') => record.push(std::mem::take(&mut field)),
            (false, '\r') => {}
            (false, '\n') => {
                record.push(std::mem::take(&mut field));
                records.push(std::mem::take(&mut record));
            }
            (false, c) => field.push(c),
        }
    }
    if quoted {
        return Err("unterminated quoted field".into());
    }
    if !field.is_empty() || !record.is_empty() {
        record.push(field);
        records.push(record);
    }
    let mut records = records.into_iter();
    let columns = records.next().ok_or("empty file")?;
    let mut rows = Vec::new();
    for (i, r) in records.enumerate() {
        if r.len() != columns.len() {
            return Err(format!("line {}: {} fields, header has {}", i + 2, r.len(), columns.len()));
        }
        rows.push(r.iter().map(|t| text_cell(t)).collect());
    }
    Ok(Table { columns, rows })
}

fn read_parquet(path: &Path) -> Result<Table, String> {
    let file = std::fs::File::open(path).map_err(|e| e.to_string())?;
    let df = ParquetReader::new(file).finish().map_err(|e| e.to_string())?;
    let mut columns = Vec::new();
    let mut cols: Vec<Vec<Cell>> = Vec::new();
    for column in df.columns() {
        columns.push(column.name().to_string());
        let cells: Vec<Cell> = if column.dtype() == &DataType::String {
            let ca = column.str().map_err(|e| e.to_string())?;
            ca.iter()
                .map(|v| match v {
                    Some(s) => text_cell(s),
                    None => Cell { text: String::new(), num: None, null: true },
                })
                .collect()
        } else {
            let cast = column.cast(&DataType::Float64).map_err(|e| e.to_string())?;
            let ca = cast.f64().map_err(|e| e.to_string())?;
            ca.iter()
                .map(|v| match v {
                    Some(x) => Cell { text: format!("{x}"), num: Some(x), null: false },
                    None => Cell { text: String::new(), num: None, null: true },
                })
                .collect()
        };
        cols.push(cells);
    }
    let height = df.height();
    let rows = (0..height).map(|i| cols.iter().map(|c| c[i].clone()).collect()).collect();
    Ok(Table { columns, rows })
}

/// The per-run time-to-quality table of a grid (see the module doc), from
/// its committed Parquet tables by the report's own sustained rule.
fn reach_table(grid: &Path) -> Result<Table, String> {
    use uavcj::report::quality::{checkpoints, time_to_quality};
    let results = uavcj::store::Results::load(grid).map_err(|e| e.to_string())?;
    let columns: Vec<String> = [
        "run_id", "scenario", "key", "seed", "axes", "q_label", "q", "reached", "episode", "env_steps",
        "wall_seconds", "cpu_seconds",
    ]
    .iter()
    .map(|c| c.to_string())
    .collect();
    let mut runs: Vec<_> = results.runs.iter().collect();
    let key = |r: &uavcj::store::RunRecord| uavcj::report::algorithm_key(r);
    runs.sort_by(|a, b| (&a.scenario, key(a), a.seed, &a.run_id).cmp(&(&b.scenario, key(b), b.seed, &b.run_id)));
    let num = |x: f64| Cell { text: format!("{x}"), num: Some(x), null: false };
    let null = || Cell { text: String::new(), num: None, null: true };
    let mut rows = Vec::new();
    for r in &runs {
        let cps = checkpoints(&results, r);
        if cps.is_empty() {
            continue;
        }
        let mut levels: Vec<(String, f64)> = Vec::new();
        if let Some(u) = results
            .runs
            .iter()
            .find(|u| u.scenario == r.scenario && u.algorithm == "uniform" && u.axes == r.axes)
        {
            levels.push(("uniform".into(), u.exploitability / u.exact_value_s0.abs().max(f64::MIN_POSITIVE)));
        }
        for (label, q) in [("10 %", 0.10), ("5 %", 0.05), ("3 %", 0.03), ("1 %", 0.01)] {
            levels.push((label.into(), q));
        }
        for (label, q) in levels {
            let hit = time_to_quality(&cps, q);
            let mut row = vec![
                text_cell(&r.run_id),
                text_cell(&r.scenario),
                text_cell(&key(r)),
                num(r.seed as f64),
                text_cell(&r.axes),
                text_cell(&label),
                num(q),
                num(if hit.is_some() { 1.0 } else { 0.0 }),
            ];
            match hit {
                Some(c) => row.extend([num(c.episode), num(c.env_steps), num(c.train_seconds), num(c.train_cpu_seconds)]),
                None => row.extend([null(), null(), null(), null()]),
            }
            rows.push(row);
        }
    }
    Ok(Table { columns, rows })
}

/// Tables by path, each read once per check.
struct Tables {
    root: PathBuf,
    cache: HashMap<String, Table>,
}

impl Tables {
    fn new(root: &Path) -> Tables {
        Tables { root: root.to_path_buf(), cache: HashMap::new() }
    }

    fn get(&mut self, file: &str) -> Result<&Table, String> {
        if !self.cache.contains_key(file) {
            let path = self.root.join(file);
            if !file.ends_with("#reach") && !path.is_file() {
                return Err(format!("no file {file}"));
            }
            let table = if let Some(grid) = file.strip_suffix("/curves.parquet#reach") {
                reach_table(&self.root.join(grid)).map_err(|e| format!("{file}: {e}"))?
            } else if file.ends_with(".csv") {
                let text = std::fs::read_to_string(&path).map_err(|e| format!("{file}: {e}"))?;
                parse_csv(&text).map_err(|e| format!("{file}: {e}"))?
            } else if file.ends_with(".parquet") {
                read_parquet(&path).map_err(|e| format!("{file}: {e}"))?
            } else {
                return Err(format!("{file}: a source is a .csv or .parquet file"));
            };
            self.cache.insert(file.to_string(), table);
        }
        Ok(&self.cache[file])
    }
}

// ---------------------------------------------------------------- grammar

#[derive(Debug, Clone, Copy, PartialEq)]
enum Op {
    Eq,
    Ne,
    Lt,
    Le,
    Gt,
    Ge,
    Contains,
}

#[derive(Debug, Clone)]
struct Cond {
    column: String,
    op: Op,
    value: String,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Agg {
    One,
    First,
    Mean,
    Median,
    Iqm,
    Min,
    Max,
    Sum,
    Count,
    Std,
    IqmLo,
    IqmHi,
    MeanLo,
    MeanHi,
}

impl Agg {
    fn parse(name: &str) -> Option<Agg> {
        Some(match name {
            "one" => Agg::One,
            "first" => Agg::First,
            "mean" => Agg::Mean,
            "median" => Agg::Median,
            "iqm" => Agg::Iqm,
            "min" => Agg::Min,
            "max" => Agg::Max,
            "sum" => Agg::Sum,
            "count" => Agg::Count,
            "std" => Agg::Std,
            "iqm_lo" => Agg::IqmLo,
            "iqm_hi" => Agg::IqmHi,
            "mean_lo" => Agg::MeanLo,
            "mean_hi" => Agg::MeanHi,
            _ => return None,
        })
    }
}

#[derive(Debug, Clone)]
enum Expr {
    Num(f64),
    Col(String),
    Neg(Box<Expr>),
    Bin(char, Box<Expr>, Box<Expr>),
    /// An aggregate over the claim's rows, narrowed by its own `where`; with
    /// `from FILE` over that file's rows and its own `where` only.
    Agg(Agg, Box<Expr>, Option<String>, Vec<Cond>, Option<String>),
    Abs(Box<Expr>),
}

#[derive(Debug)]
struct Claim {
    file: String,
    filter: Vec<Cond>,
    expr: Expr,
}

/// Splits `s` at `sep` outside single quotes and parentheses.
fn split_top(s: &str, sep: char) -> Vec<String> {
    let (mut parts, mut cur, mut depth, mut quoted) = (Vec::new(), String::new(), 0i32, false);
    for c in s.chars() {
        match c {
            '\'' => quoted = !quoted,
            '(' if !quoted => depth += 1,
            ')' if !quoted => depth -= 1,
            _ => {}
        }
        if c == sep && !quoted && depth == 0 {
            parts.push(std::mem::take(&mut cur));
        } else {
            cur.push(c);
        }
    }
    parts.push(cur);
    parts
}

fn parse_filter(s: &str) -> Result<Vec<Cond>, String> {
    let s = s.trim();
    if s == "*" {
        return Ok(Vec::new());
    }
    if s.is_empty() {
        return Err("empty filter (write `*` for every row)".into());
    }
    let mut conds = Vec::new();
    for part in split_top(s, ',') {
        let part = part.trim();
        let (pos, op, len) = ["!=", "<=", ">=", "=", "<", ">", "~"]
            .iter()
            .filter_map(|o| part.find(o).map(|p| (p, *o)))
            .min_by_key(|(p, o)| (*p, std::cmp::Reverse(o.len())))
            .map(|(p, o)| {
                let op = match o {
                    "!=" => Op::Ne,
                    "<=" => Op::Le,
                    ">=" => Op::Ge,
                    "=" => Op::Eq,
                    "<" => Op::Lt,
                    "~" => Op::Contains,
                    _ => Op::Gt,
                };
                (p, op, o.len())
            })
            .ok_or_else(|| format!("condition `{part}` has no operator (= != < <= > >=)"))?;
        let column = part[..pos].trim();
        let mut value = part[pos + len..].trim();
        if !is_ident(column) {
            return Err(format!("condition `{part}`: `{column}` is not a column name"));
        }
        if value.len() >= 2 && value.starts_with('\'') && value.ends_with('\'') {
            value = &value[1..value.len() - 1];
        } else if value.is_empty() || value.contains('\'') {
            return Err(format!("condition `{part}`: bad value"));
        }
        conds.push(Cond { column: column.to_string(), op, value: value.to_string() });
    }
    Ok(conds)
}

fn is_ident(s: &str) -> bool {
    let mut chars = s.chars();
    matches!(chars.next(), Some(c) if c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

/// A recursive-descent parser of EXPR over its characters.
struct Parser<'a> {
    s: &'a [u8],
    pos: usize,
    in_agg: bool,
}

impl Parser<'_> {
    fn ws(&mut self) {
        while self.pos < self.s.len() && self.s[self.pos].is_ascii_whitespace() {
            self.pos += 1;
        }
    }

    fn peek(&mut self) -> Option<u8> {
        self.ws();
        self.s.get(self.pos).copied()
    }

    fn expr(&mut self) -> Result<Expr, String> {
        let mut left = self.term()?;
        while let Some(c @ (b'+' | b'-')) = self.peek() {
            self.pos += 1;
            left = Expr::Bin(c as char, Box::new(left), Box::new(self.term()?));
        }
        Ok(left)
    }

    fn term(&mut self) -> Result<Expr, String> {
        let mut left = self.factor()?;
        while let Some(c @ (b'*' | b'/')) = self.peek() {
            self.pos += 1;
            left = Expr::Bin(c as char, Box::new(left), Box::new(self.factor()?));
        }
        Ok(left)
    }

    fn factor(&mut self) -> Result<Expr, String> {
        match self.peek() {
            Some(b'-') => {
                self.pos += 1;
                Ok(Expr::Neg(Box::new(self.factor()?)))
            }
            Some(b'(') => {
                self.pos += 1;
                let e = self.expr()?;
                if self.peek() != Some(b')') {
                    return Err("missing `)`".into());
                }
                self.pos += 1;
                Ok(e)
            }
            Some(c) if c.is_ascii_digit() || c == b'.' => {
                let start = self.pos;
                while self.pos < self.s.len() {
                    let c = self.s[self.pos];
                    let exp_sign = (c == b'-' || c == b'+')
                        && matches!(self.s[self.pos - 1], b'e' | b'E');
                    if c.is_ascii_digit() || c == b'.' || c == b'e' || c == b'E' || exp_sign {
                        self.pos += 1;
                    } else {
                        break;
                    }
                }
                let text = std::str::from_utf8(&self.s[start..self.pos]).unwrap_or("");
                text.parse().map(Expr::Num).map_err(|_| format!("bad number `{text}`"))
            }
            Some(c) if c.is_ascii_alphabetic() || c == b'_' => {
                let start = self.pos;
                while self.pos < self.s.len()
                    && (self.s[self.pos].is_ascii_alphanumeric() || self.s[self.pos] == b'_')
                {
                    self.pos += 1;
                }
                let name = std::str::from_utf8(&self.s[start..self.pos]).unwrap_or("").to_string();
                if name == "abs" && self.peek() == Some(b'(') {
                    self.pos += 1;
                    let e = self.expr()?;
                    if self.peek() != Some(b')') {
                        return Err("missing `)` after abs(".into());
                    }
                    self.pos += 1;
                    Ok(Expr::Abs(Box::new(e)))
                } else if self.peek() == Some(b'(') {
                    let agg = Agg::parse(&name).ok_or_else(|| {
                        format!(
                            "unknown aggregate `{name}` (one, first, mean, median, iqm, min, max, sum, count, std)"
                        )
                    })?;
                    if self.in_agg {
                        return Err(format!("aggregate `{name}` inside an aggregate"));
                    }
                    self.pos += 1;
                    let close = self.matching_paren()?;
                    let inner = std::str::from_utf8(&self.s[self.pos..close]).unwrap_or("");
                    let (inner, named) = match inner.find(" named '") {
                        Some(n) => {
                            let rest = &inner[n + 8..];
                            match rest.strip_suffix('\'') {
                                Some(name) if !name.contains('\'') => (&inner[..n], Some(name.to_string())),
                                _ => return Err(format!("`named` needs one quoted name at the end of `{inner}`")),
                            }
                        }
                        None => (inner, None),
                    };
                    if matches!(agg, Agg::IqmLo | Agg::IqmHi | Agg::MeanLo | Agg::MeanHi) != named.is_some() {
                        return Err(format!("`{name}`: `named '…'` goes with the interval aggregates (iqm_lo, iqm_hi, mean_lo, mean_hi) only"));
                    }
                    let (inner, filter) = match inner.find(" where ") {
                        Some(w) => (&inner[..w], parse_filter(&inner[w + 7..])?),
                        None => (inner, Vec::new()),
                    };
                    let (row, from) = match inner.find(" from ") {
                        Some(f) => {
                            let file = inner[f + 6..].trim();
                            if file.is_empty() || file.contains(' ') {
                                return Err(format!("bad file after `from` in `{inner}`"));
                            }
                            (&inner[..f], Some(file.to_string()))
                        }
                        None => (inner, None),
                    };
                    let mut sub = Parser { s: row.as_bytes(), pos: 0, in_agg: true };
                    let e = sub.expr()?;
                    if sub.peek().is_some() {
                        return Err(format!("unexpected text in `{row}`"));
                    }
                    self.pos = close + 1;
                    Ok(Expr::Agg(agg, Box::new(e), from, filter, named))
                } else if self.in_agg {
                    Ok(Expr::Col(name))
                } else {
                    Err(format!("column `{name}` outside an aggregate (e.g. one({name}))"))
                }
            }
            Some(c) => Err(format!("unexpected `{}`", c as char)),
            None => Err("expression ends early".into()),
        }
    }

    /// The index of the `)` closing the `(` just consumed, outside quotes.
    fn matching_paren(&self) -> Result<usize, String> {
        let (mut depth, mut quoted) = (1, false);
        for (i, &c) in self.s.iter().enumerate().skip(self.pos) {
            match c {
                b'\'' => quoted = !quoted,
                b'(' if !quoted => depth += 1,
                b')' if !quoted => {
                    depth -= 1;
                    if depth == 0 {
                        return Ok(i);
                    }
                }
                _ => {}
            }
        }
        Err("missing `)`".into())
    }
}

fn parse_claim(body: &str) -> Result<Claim, String> {
    let fields = split_top(body, ';');
    if fields.len() != 3 {
        return Err(format!("expected `FILE; FILTER; EXPR`, found {} field(s)", fields.len()));
    }
    let file = fields[0].trim().to_string();
    if file.is_empty() || file.contains(' ') {
        return Err(format!("bad file `{file}`"));
    }
    let filter = parse_filter(&fields[1])?;
    let mut p = Parser { s: fields[2].trim().as_bytes(), pos: 0, in_agg: false };
    let expr = p.expr()?;
    if p.peek().is_some() {
        return Err(format!("unexpected text after the expression `{}`", fields[2].trim()));
    }
    Ok(Claim { file, filter, expr })
}

// ---------------------------------------------------------------- evaluation

fn matches(row: &[Cell], conds: &[Resolved]) -> bool {
    conds.iter().all(|(i, other, c)| {
        let cell = &row[*i];
        if let Some(j) = other {
            let o = &row[*j];
            let equal = !cell.null && !o.null && cell.text == o.text;
            return match c.op {
                Op::Eq => equal,
                Op::Ne => !equal,
                _ => false,
            };
        }
        let want: Option<f64> = c.value.parse().ok();
        if c.value == "null" && matches!(c.op, Op::Eq | Op::Ne) {
            return cell.null == (c.op == Op::Eq);
        }
        match c.op {
            Op::Contains => !cell.null && cell.text.contains(&c.value),
            Op::Eq | Op::Ne => {
                let equal = match (cell.num, want) {
                    (Some(a), Some(b)) => a == b,
                    _ => !cell.null && cell.text == c.value,
                };
                equal == (c.op == Op::Eq)
            }
            _ => match (cell.num, want) {
                (Some(a), Some(b)) => match c.op {
                    Op::Lt => a < b,
                    Op::Le => a <= b,
                    Op::Gt => a > b,
                    _ => a >= b,
                },
                _ => false,
            },
        }
    })
}

/// Each condition with the index of its column and, for `col=@other`, of
/// the column it is compared with.
type Resolved<'a> = (usize, Option<usize>, &'a Cond);

fn resolve<'a>(table: &Table, conds: &'a [Cond], file: &str) -> Result<Vec<Resolved<'a>>, String> {
    conds
        .iter()
        .map(|c| {
            let other = match c.value.strip_prefix('@') {
                Some(name) => Some(table.column(name, file)?),
                None => None,
            };
            Ok((table.column(&c.column, file)?, other, c))
        })
        .collect()
}

fn eval_row(e: &Expr, table: &Table, row: &[Cell], file: &str) -> Result<f64, String> {
    Ok(match e {
        Expr::Num(x) => *x,
        Expr::Col(name) => {
            let cell = &row[table.column(name, file)?];
            match cell.num {
                Some(x) if !cell.null => x,
                _ if cell.null => return Err(format!("`{name}` is null in a selected row of {file}")),
                _ => return Err(format!("`{name}` = `{}` is not a number in {file}", cell.text)),
            }
        }
        Expr::Neg(a) => -eval_row(a, table, row, file)?,
        Expr::Abs(a) => eval_row(a, table, row, file)?.abs(),
        Expr::Bin(op, a, b) => arith(*op, eval_row(a, table, row, file)?, eval_row(b, table, row, file)?),
        Expr::Agg(..) => return Err("aggregate inside an aggregate".into()),
    })
}

fn arith(op: char, a: f64, b: f64) -> f64 {
    match op {
        '+' => a + b,
        '-' => a - b,
        '*' => a * b,
        _ => a / b,
    }
}

fn eval(e: &Expr, claim: &Claim, tables: &mut Tables) -> Result<f64, String> {
    Ok(match e {
        Expr::Num(x) => *x,
        Expr::Col(name) => return Err(format!("column `{name}` outside an aggregate")),
        Expr::Neg(a) => -eval(a, claim, tables)?,
        Expr::Abs(a) => eval(a, claim, tables)?.abs(),
        Expr::Bin(op, a, b) => arith(*op, eval(a, claim, tables)?, eval(b, claim, tables)?),
        Expr::Agg(agg, inner, from, extra, named) => {
            // A condition's value in parentheses is an expression of its own
            // (`value<(one(x from F where …))`): a threshold taken from the
            // tables, never typed in.
            let mut evaluated = Vec::with_capacity(extra.len());
            for c in extra {
                let mut c = c.clone();
                if let Some(text) = c.value.strip_prefix('(').and_then(|v| v.strip_suffix(')')) {
                    let mut p = Parser { s: text.trim().as_bytes(), pos: 0, in_agg: false };
                    let e = p.expr()?;
                    if p.peek().is_some() {
                        return Err(format!("unexpected text in the threshold `{text}`"));
                    }
                    c.value = format!("{}", eval(&e, claim, tables)?);
                }
                evaluated.push(c);
            }
            let extra = &evaluated;
            let file = from.as_deref().unwrap_or(&claim.file);
            let table = tables.get(file)?;
            let mut conds = if from.is_some() { Vec::new() } else { resolve(table, &claim.filter, file)? };
            conds.extend(resolve(table, extra, file)?);
            // An aggregate of a column its own filter fixes (`episode=5;
            // first(episode)`) proves only that a row exists, not a number.
            if let Expr::Col(c) = inner.as_ref() {
                let fixed = |cs: &[Cond]| cs.iter().any(|k| k.column == *c && k.op == Op::Eq);
                if fixed(extra) || (from.is_none() && fixed(&claim.filter)) {
                    return Err(format!("`{c}` is fixed by the filter: the annotation restates it"));
                }
            }
            let rows: Vec<&Vec<Cell>> = table.rows.iter().filter(|r| matches(r, &conds)).collect();
            if *agg == Agg::Count {
                // A count may be 0 within a selection (`count(x where …)`),
                // but a selection that matches nothing is a wrong filter.
                if from.is_none() && !extra.is_empty() {
                    let base = resolve(table, &claim.filter, file)?;
                    if !table.rows.iter().any(|r| matches(r, &base)) {
                        return Err(format!("no row of {file} matches the claim's filter"));
                    }
                } else if rows.is_empty() {
                    return Err(format!("no row of {file} matches the filter"));
                }
                return Ok(rows.len() as f64);
            }
            if rows.is_empty() {
                return Err(format!("no row of {file} matches the filter"));
            }
            if *agg == Agg::One && rows.len() != 1 {
                return Err(format!("`one` needs exactly one row; {} rows of {file} match", rows.len()));
            }
            let v: Vec<f64> = rows
                .iter()
                .map(|r| eval_row(inner, table, r, file))
                .collect::<Result<_, _>>()?;
            let sorted = || {
                let mut s = v.clone();
                s.sort_by(f64::total_cmp);
                s
            };
            match agg {
                Agg::One | Agg::First => v[0],
                Agg::Mean => uavcj::stats::mean(&v),
                Agg::Median => uavcj::stats::quantile(&v, 0.5),
                Agg::Iqm => uavcj::stats::iqm(&v),
                Agg::Min => sorted()[0],
                Agg::Max => sorted()[v.len() - 1],
                Agg::Sum => v.iter().sum(),
                Agg::Std => uavcj::stats::std(&v),
                Agg::IqmLo | Agg::IqmHi | Agg::MeanLo | Agg::MeanHi => {
                    let stat: fn(&[f64]) -> f64 =
                        if matches!(agg, Agg::IqmLo | Agg::IqmHi) { uavcj::stats::iqm } else { uavcj::stats::mean };
                    let name = named.as_deref().unwrap_or("");
                    let (lo, hi) = uavcj::stats::bootstrap_ci_of(&[&v], name, stat)
                        .ok_or_else(|| format!("no bootstrap interval from {} rows of {file}", v.len()))?;
                    if matches!(agg, Agg::IqmLo | Agg::MeanLo) { lo } else { hi }
                }
                Agg::Count => unreachable!(),
            }
        }
    })
}

// ---------------------------------------------------------------- documents

/// A number as printed: its normalised digits (`-1234.5`) and decimals.
#[derive(Debug, PartialEq)]
struct Printed {
    digits: String,
    decimals: usize,
}

const GROUP_SEPARATORS: &[char] = &[' ', '\u{202f}', '\u{2009}', '\u{a0}'];

/// The last number in `text`: a maximal digit run not glued to a letter,
/// with an optional sign, thousands groups separated by spaces, decimals.
fn last_number(text: &str) -> Option<Printed> {
    let chars: Vec<char> = text.chars().collect();
    let word = |c: char| c.is_alphanumeric() || c == '_';
    let mut found = None;
    let mut i = 0;
    while i < chars.len() {
        let glued = i > 0
            && (word(chars[i - 1])
                || chars[i - 1] == '.'
                || chars[i - 1] == '^'
                || (chars[i - 1] == '-' && i > 1 && word(chars[i - 2])));
        if !chars[i].is_ascii_digit() || glued {
            i += 1;
            continue;
        }
        let negative = i > 0
            && (chars[i - 1] == '−' || chars[i - 1] == '-')
            && (i == 1 || !word(chars[i - 2]));
        let mut digits = String::new();
        let mut j = i;
        while j < chars.len() && chars[j].is_ascii_digit() {
            digits.push(chars[j]);
            j += 1;
        }
        if digits.len() <= 3 {
            // thousands groups: a separator and exactly three digits
            while j + 3 < chars.len()
                && GROUP_SEPARATORS.contains(&chars[j])
                && chars[j + 1..j + 4].iter().all(|c| c.is_ascii_digit())
                && chars.get(j + 4).is_none_or(|c| !word(*c))
            {
                digits.extend(&chars[j + 1..j + 4]);
                j += 4;
            }
        }
        let mut decimals = 0;
        if j + 1 < chars.len() && chars[j] == '.' && chars[j + 1].is_ascii_digit() {
            digits.push('.');
            j += 1;
            while j < chars.len() && chars[j].is_ascii_digit() {
                digits.push(chars[j]);
                decimals += 1;
                j += 1;
            }
        }
        if j < chars.len() && (word(chars[j]) || chars[j] == '.' && chars.get(j + 1).is_some_and(|c| c.is_ascii_digit())) {
            // glued to a word (3v3, 5e-3) or a version: not a number
            while j < chars.len() && (word(chars[j]) || chars[j] == '.') {
                j += 1;
            }
            i = j;
            continue;
        }
        if negative && digits.chars().any(|c| c.is_ascii_digit() && c != '0') {
            digits.insert(0, '-');
        }
        found = Some(Printed { digits, decimals });
        i = j;
    }
    found
}

/// The value as it prints with `decimals` digits; `-0.0` prints as `0.0`.
fn format_value(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
        s[1..].to_string()
    } else {
        s
    }
}

/// A claim as found in a document.
#[derive(Debug)]
struct Found {
    line: usize,
    body: String,
    printed: Option<Printed>,
}

const OPEN: &str = "<!-- claim:";

/// Every claim comment of `doc`, with the number printed before it. An HTML
/// comment that starts `<!-- claim` but not `<!-- claim:` is malformed.
fn find_claims(doc: &str) -> Result<Vec<Found>, Vec<String>> {
    let (mut found, mut errors) = (Vec::new(), Vec::new());
    for (n, line) in doc.lines().enumerate() {
        let mut rest = line;
        let mut offset = 0;
        while let Some(start) = rest.find("<!--") {
            let after = &rest[start + 4..];
            let Some(end) = after.find("-->") else {
                if after.trim_start().starts_with("claim") {
                    errors.push(format!("line {}: claim comment not closed on its line", n + 1));
                }
                break;
            };
            let comment = &rest[start..start + 4 + end + 3];
            let before = &line[offset..offset + start];
            if comment.starts_with(OPEN) {
                let body = comment[OPEN.len()..comment.len() - 3].trim().to_string();
                found.push(Found { line: n + 1, body, printed: last_number(before) });
            } else if after.trim_start().starts_with("claim") {
                errors.push(format!("line {}: malformed claim comment `{comment}` (write `<!-- claim: …`)", n + 1));
            }
            let consumed = start + 4 + end + 3;
            offset += consumed;
            rest = &rest[consumed..];
        }
    }
    if errors.is_empty() { Ok(found) } else { Err(errors) }
}

/// Checks every claim of `doc` (named `name` in messages); returns the
/// number checked and every failure.
fn check_document(name: &str, doc: &str, tables: &mut Tables) -> (usize, Vec<String>) {
    let found = match find_claims(doc) {
        Ok(f) => f,
        Err(errors) => return (0, errors.into_iter().map(|e| format!("{name} {e}")).collect()),
    };
    let mut failures = Vec::new();
    for f in &found {
        let at = format!("{name}:{}", f.line);
        let Some(printed) = &f.printed else {
            failures.push(format!("{at}: no number before `<!-- claim: {} -->`", f.body));
            continue;
        };
        let claim = match parse_claim(&f.body) {
            Ok(c) => c,
            Err(e) => {
                failures.push(format!("{at}: malformed claim `{}`: {e}", f.body));
                continue;
            }
        };
        match eval(&claim.expr, &claim, tables) {
            Ok(v) if !v.is_finite() => failures.push(format!("{at}: `{}` is {v}", f.body)),
            Ok(v) => {
                let want = format_value(v, printed.decimals);
                if want != printed.digits {
                    failures.push(format!(
                        "{at}: prints {}, the data give {want} ({v}) from `{}`",
                        printed.digits, f.body
                    ));
                }
            }
            Err(e) => failures.push(format!("{at}: `{}`: {e}", f.body)),
        }
    }
    (found.len(), failures)
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn every_claim_in_the_documents_matches_the_committed_tables() {
    let mut tables = Tables::new(&root());
    let (mut total, mut failures) = (0, Vec::new());
    let mut summary = String::new();
    for name in DOCUMENTS {
        let doc = std::fs::read_to_string(root().join(name)).expect("document readable");
        let (n, f) = check_document(name, &doc, &mut tables);
        let _ = write!(summary, "{name}: {n} claims; ");
        total += n;
        failures.extend(f);
    }
    println!("{summary}{total} in all, {} failing", failures.len());
    assert!(failures.is_empty(), "{} of {total} claims fail:\n{}", failures.len(), failures.join("\n"));
    assert!(total >= MIN_CLAIMS, "only {total} claims carry a source (at least {MIN_CLAIMS} expected)");
}

// ---------------------------------------------------------------- the checker itself

const QUALITY: &str = "results/table4/quality.csv; size=3v3, algorithm=m2ac; one(100*exploitability_mean/exact_value_s0)";

fn check_snippet(doc: &str) -> (usize, Vec<String>) {
    check_document("snippet", doc, &mut Tables::new(&root()))
}

#[test]
fn a_right_number_passes_and_a_wrong_one_is_caught() {
    let right = format!("M2AC concedes 48.5 %<!-- claim: {QUALITY} --> on 3v3.\n");
    assert_eq!(check_snippet(&right), (1, vec![]));
    // more decimals are checked to their last digit
    let right2 = format!("48.49 %<!-- claim: {QUALITY} -->\n");
    assert_eq!(check_snippet(&right2).1, Vec::<String>::new());
    for wrong in ["48.6", "48.4", "49", "48.50", "−48.5"] {
        let (n, failures) = check_snippet(&format!("{wrong} %<!-- claim: {QUALITY} -->\n"));
        assert_eq!(n, 1);
        assert_eq!(failures.len(), 1, "{wrong} was not caught");
        assert!(failures[0].contains("snippet:1") && failures[0].contains("the data give"), "{failures:?}");
    }
}

#[test]
fn malformed_or_unsourced_claims_fail() {
    let cases = [
        "1.0<!-- claim: results/table4/quality.csv; size=3v3 -->",
        "1.0<!-- claim: results/table4/quality.csv; size=3v3; exploitability_mean -->",
        "1.0<!-- claim: results/table4/quality.csv; size=3v3; avg(exploitability_mean) -->",
        "1.0<!-- claim: results/table4/quality.csv; size 3v3; mean(exploitability_mean) -->",
        "1.0<!-- claim: results/table4/missing.csv; size=3v3; mean(exploitability_mean) -->",
        "1.0<!-- claim: results/table4/quality.csv; size=3v3; mean(no_such_column) -->",
        "1.0<!-- claim: results/table4/quality.csv; no_such_column=1; mean(runs) -->",
        "1.0<!-- claim: results/table4/quality.csv; size=9v9; mean(runs) -->",
        "1.0<!-- claim: results/table4/quality.csv; size=3v3; one(runs) -->",
        "1.0<!-- claim: results/table4/quality.csv; size=3v3, algorithm=m2ac; one(algorithm) -->",
        "1.0<!-- claim: results/table4/quality.csv; size=3v3, algorithm=m2ac; one(blue_exploitability_mean) -->",
        "1.0<!-- claim: results/table4/quality.csv; size=3v3, algorithm=m2ac; mean(mean(runs)) -->",
        "1.0<!-- claim: results/table4/quality.csv; size=3v3, algorithm=m2ac; one(runs -->",
        "1.0<!-- claim: results/table4/report.md; size=3v3; one(runs) -->",
        "no number here<!-- claim: results/table4/quality.csv; size=3v3, algorithm=m2ac; one(runs) -->",
        "1.0<!--claim results/table4/quality.csv; size=3v3; one(runs) -->",
        // a count over a selection that matches nothing
        "0<!-- claim: results/table4/quality.csv; size=9v9; count(runs) -->",
        "0<!-- claim: results/table4/quality.csv; size=9v9; count(runs where runs>1) -->",
        // an annotation that restates its filter
        "5<!-- claim: results/table4/quality.csv; size=3v3, algorithm=m2ac, runs=5; one(runs) -->",
        "2700<!-- claim: results/table4/curves.parquet; run_id~3v3__m2ac__seed3__, metric=exploitability, thread=null; one(episode where episode=2700) -->",
    ];
    for case in cases {
        let (_, failures) = check_snippet(&format!("{case}\n"));
        assert_eq!(failures.len(), 1, "not refused: {case}");
    }
    // a Parquet source, `where`, `from`, `~`, `null`, `abs` and ratios of aggregates
    let ok = "5 runs<!-- claim: results/table4/runs.parquet; scenario=3v3, algorithm=m2ac; count(seed) -->, \
              ratio 1.0<!-- claim: results/table4/runs.parquet; scenario=3v3; mean(seed where algorithm=m2ac) / mean(seed where algorithm=mmd) -->\n";
    assert_eq!(check_snippet(ok), (2, vec![]));
    let ok = "1 row<!-- claim: results/table4/quality.csv; size=3v3, algorithm=@algorithm, algorithm!=@size, lp_solver=none, algorithm=m2ac; count(runs) -->\n";
    assert_eq!(check_snippet(ok), (1, vec![]));
    // the report's interval of a time to quality, from the derived table
    let ok = "12.99 s [10.91, 14.49]<!-- claim: results/table4/curves.parquet#reach; scenario=3v3, key=maql-ds, q_label='1 %'; \
              iqm_hi(cpu_seconds named 'ttq/3v3/maql-ds/1 %/cpu') -->\n";
    assert_eq!(check_snippet(ok), (1, vec![]));
    let ok = "12.99<!-- claim: results/table4/curves.parquet#reach; scenario=3v3, key=maql-ds, q_label='1 %'; iqm(cpu_seconds) -->\n";
    assert_eq!(check_snippet(ok), (1, vec![]));
    let (_, f) = check_snippet("1.0<!-- claim: results/table4/quality.csv; size=3v3; iqm_lo(runs) -->\n");
    assert_eq!(f.len(), 1, "an interval without its name is refused");
    let ok = "3 seeds<!-- claim: results/table4/curves.parquet; run_id~3v3__m2ac__seed3__, metric=exploitability, thread=null; \
              count(value where episode=2700) + count(seed from results/table4/runs.parquet where scenario=3v3, algorithm=m2ac, seed<=3) \
              - abs(0 - 1) -->\n";
    assert_eq!(check_snippet(ok), (1, vec![]));
    // a threshold computed from the tables
    let ok = "13<!-- claim: results/table4/curves.parquet; run_id~3v3__m2ac__, metric=exploitability, thread=null; \
              count(value where value<(one(exploitability_mean from results/table4/quality.csv where size=3v3, algorithm=uniform))) -->\n";
    assert_eq!(check_snippet(ok), (1, vec![]));
    // a count of 0 within a selection that has rows
    let ok = "0<!-- claim: results/table4/curves.parquet; run_id~4v4__m2ac__, metric=exploitability, thread=null; count(value where value<0) -->\n";
    assert_eq!(check_snippet(ok), (1, vec![]));
}

#[test]
fn printed_numbers_are_read_as_written() {
    let p = |s: &str| last_number(s).map(|p| (p.digits, p.decimals));
    assert_eq!(p("13 323.1 µs"), Some(("13323.1".into(), 1)));
    assert_eq!(p("from episode 577 778 on"), Some(("577778".into(), 0)));
    assert_eq!(p("−2.1 … "), Some(("-2.1".into(), 1)));
    assert_eq!(p("on 3v3 at 0.37 %"), Some(("0.37".into(), 2)));
    assert_eq!(p("| 3v3 | M2AC | 2700 / thread | 78.5"), Some(("78.5".into(), 1)));
    assert_eq!(p("on line-20v20"), None);
    assert_eq!(p("+59 %"), Some(("59".into(), 0)));
    assert_eq!(p("1e-9"), None);
    assert_eq!(p("2 700 episodes, seeds 1–5"), Some(("5".into(), 0)));
    assert_eq!(format_value(-0.001, 2), "0.00");
    assert_eq!(format_value(2.675, 2), "2.67"); // the binary value is below 2.675
    assert_eq!(format_value(0.125, 2), "0.12"); // an exact tie: to even
}
