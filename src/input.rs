//! Reading what the user gives: files (size-checked, UTF-8, named in
//! errors), TOML parse errors as one paragraph, `--set key=value`
//! assignments, and numbers as messages print them.

use crate::error::{Error, Result};

/// One `key=value` assignment (`--set`), parsed once into a dotted key and
/// a typed TOML value (`0.5`, `"ds"`, `[64, 64]`, `true`; a bare word that
/// is not TOML is a string, so `algorithm=maql` works).
#[derive(Debug, Clone, PartialEq)]
pub struct Override {
    pub key: String,
    pub value: toml::Value,
    /// The assignment as the user wrote it, for messages.
    pub text: String,
}

impl Override {
    /// Parses `key=value`.
    pub fn parse(text: &str) -> Result<Override> {
        let (key, value) = text.split_once('=').ok_or_else(|| {
            Error::input(
                format!("--set {text}"),
                "expected key=value, e.g. --set m2ac.episodes=100",
            )
        })?;
        let key = key.trim();
        if key.is_empty() || key.split('.').any(str::is_empty) {
            return Err(Error::input(
                format!("--set {text}"),
                "the key is empty or has an empty segment",
            ));
        }
        let value = value.trim();
        // An integer beyond TOML's range would otherwise read as a string.
        let digits = value.strip_prefix(['-', '+']).unwrap_or(value).replace('_', "");
        if !digits.is_empty()
            && digits.chars().all(|c| c.is_ascii_digit())
            && value.replace('_', "").parse::<i64>().is_err()
        {
            return Err(Error::input(
                format!("--set {text}"),
                format!(
                    "{value} is out of range: integers are −2^63 to 2^63 − 1 = {} (seeds 0 to \
                     that)",
                    i64::MAX
                ),
            ));
        }
        Ok(Override {
            key: key.to_string(),
            value: parse_toml_value(value),
            text: text.to_string(),
        })
    }

    /// Parses every assignment, in order.
    pub fn parse_all(texts: &[String]) -> Result<Vec<Override>> {
        texts.iter().map(|t| Override::parse(t)).collect()
    }

    /// Where the assignment came from, for errors.
    pub fn origin(&self) -> String {
        format!("--set {}", self.text)
    }
}

/// Reads `value` as a TOML value; a bare word that is not TOML is taken as
/// a string.
pub fn parse_toml_value(value: &str) -> toml::Value {
    match toml::from_str::<toml::Table>(&format!("v = {value}")) {
        Ok(mut t) => t.remove("v").unwrap_or(toml::Value::String(value.into())),
        Err(_) => toml::Value::String(value.into()),
    }
}

/// A number for messages: plain where short, else scientific (`2.5e301`,
/// never 300 digits).
pub fn number_text(x: f64) -> String {
    if x != 0.0 && !(1e-4..1e9).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// Reads a whole file, naming it in the error.
pub fn read_file(path: &std::path::Path) -> Result<String> {
    let origin = path.display().to_string();
    match std::fs::metadata(path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(Error::input(origin, "no such file"));
        }
        Err(e) => return Err(Error::input(origin, format!("cannot be read: {e}"))),
        Ok(m) if m.is_dir() => {
            return Err(Error::input(origin, "is a directory, not a TOML file"));
        }
        Ok(m) if !m.is_file() => {
            return Err(Error::input(
                origin,
                "is not a regular file (a device or a pipe?)",
            ));
        }
        Ok(m) if m.len() > MAX_INPUT_BYTES => {
            return Err(Error::input(
                origin,
                format!(
                    "is {} bytes; input files are at most {MAX_INPUT_BYTES}",
                    m.len()
                ),
            ));
        }
        Ok(_) => {}
    }
    let bytes =
        std::fs::read(path).map_err(|e| Error::input(&origin, format!("cannot be read: {e}")))?;
    String::from_utf8(bytes).map_err(|e| {
        Error::input(
            origin,
            format!(
                "is not UTF-8 text (invalid byte at offset {}); save it as UTF-8",
                e.utf8_error().valid_up_to()
            ),
        )
    })
}

/// The largest config, grid or scenario file read (a guard against reading
/// a wrong, huge file into memory).
pub const MAX_INPUT_BYTES: u64 = 16 << 20;

/// Turns a TOML deserialisation error into one paragraph: toml's messages
/// span several lines (a source excerpt with a caret); keep the line/column
/// and the reason.
pub fn toml_error_paragraph(err: &toml::de::Error, text: &str) -> String {
    let reason = err.message().trim().to_string();
    match err.span() {
        Some(span) => {
            let line = text[..span.start.min(text.len())].matches('\n').count() + 1;
            let col = text[..span.start.min(text.len())]
                .rsplit('\n')
                .next()
                .map_or(1, |s| s.chars().count() + 1);
            // toml says "duplicate key" without the key: the span holds it.
            let reason = match text.get(span.clone()) {
                Some(key) if reason == "duplicate key" && !key.contains('\n') => {
                    format!(
                        "duplicate key `{}` (each key may appear once per table)",
                        key.trim()
                    )
                }
                _ => reason,
            };
            format!("line {line}, column {col}: {reason}")
        }
        None => reason,
    }
}
