//! TOML configs with located errors: [`parse`] / [`read`] give a serde type or a [`TomlError`]
//! naming the file, the 1-based line and the `table.key` (toml's own message names neither, e.g.
//! "invalid type: string \"wide\", expected usize").

use std::fmt;
use std::path::{Path, PathBuf};

use serde::de::DeserializeOwned;

/// A TOML file that could not be read or does not fit the expected type; displayed as one line
/// `<file>[:<line>]: [<field>: ]<message>`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TomlError {
    /// The file (as given).
    pub file: PathBuf,
    /// 1-based line of the problem, when toml reports a position.
    pub line: Option<usize>,
    /// `table.key`, `key` or `[table]` of that line, when there is one.
    pub field: Option<String>,
    /// What is wrong (one line).
    pub message: String,
}

impl TomlError {
    /// `[<field>: ]<message>`: the error without its file and line (for error types that keep
    /// those apart).
    pub fn problem(&self) -> String {
        match &self.field {
            Some(field) => format!("{field}: {}", self.message),
            None => self.message.clone(),
        }
    }
}

impl fmt::Display for TomlError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if let Some(line) = self.line {
            write!(f, ":{line}")?;
        }
        write!(f, ": {}", self.problem())
    }
}

impl std::error::Error for TomlError {}

/// Reads `path` and parses it ([`parse`]); an unreadable file is a [`TomlError`] without a line.
pub fn read<T: DeserializeOwned>(path: &Path) -> Result<T, TomlError> {
    let text = std::fs::read_to_string(path).map_err(|e| TomlError {
        file: path.to_path_buf(),
        line: None,
        field: None,
        message: format!("cannot read: {e}"),
    })?;
    parse(&text, path)
}

/// Parses `text` (the contents of `file`, which names it in errors) into `T`.
pub fn parse<T: DeserializeOwned>(text: &str, file: &Path) -> Result<T, TomlError> {
    ::toml::from_str(text).map_err(|e| locate(file, text, &e))
}

/// A toml error located in `text`: line, and the `table.key` from the offending line and the
/// table header above it.
pub fn locate(file: &Path, text: &str, error: &::toml::de::Error) -> TomlError {
    let message = error.message().trim().replace('\n', " ");
    let Some(span) = error.span() else {
        return TomlError {
            file: file.to_path_buf(),
            line: None,
            field: None,
            message,
        };
    };
    let start = floor_char_boundary(text, span.start);
    let line_start = text[..start].rfind('\n').map_or(0, |i| i + 1);
    let line = text[line_start..].lines().next().unwrap_or("");
    let key = line
        .split_once('=')
        .map(|(k, _)| k.trim().trim_matches('"'))
        .filter(|k| !k.is_empty() && !k.starts_with('['));
    let table = text[..line_start]
        .lines()
        .rev()
        .map(str::trim)
        .find(|l| l.starts_with('['))
        .map(header_name);
    // An error about a whole table (e.g. a tagged optimiser table) points at its header line.
    let header = Some(line.trim())
        .filter(|l| l.starts_with('['))
        .map(header_name);
    let field = match (header, table, key) {
        (Some(h), _, _) => Some(format!("[{h}]")),
        (None, Some(t), Some(k)) => Some(format!("{t}.{k}")),
        (None, None, Some(k)) => Some(k.to_string()),
        _ => None,
    };
    TomlError {
        file: file.to_path_buf(),
        line: Some(line_at(text, start)),
        field,
        message,
    }
}

/// The 1-based line holding byte `offset` of `text` (an offset past the end counts as the end):
/// the one byte-offset → line conversion of tfa's file errors.
pub fn line_at(text: &str, offset: usize) -> usize {
    let end = floor_char_boundary(text, offset);
    text[..end].matches('\n').count() + 1
}

/// `[a.b]` / `[[a]]` → `a.b` / `a`.
fn header_name(line: &str) -> &str {
    line.trim_matches(|c| c == '[' || c == ']').trim()
}

/// The largest char boundary ≤ `offset` (toml's spans are byte offsets; clamp rather than panic).
fn floor_char_boundary(text: &str, offset: usize) -> usize {
    let mut end = offset.min(text.len());
    while !text.is_char_boundary(end) {
        end -= 1;
    }
    end
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, serde::Deserialize)]
    #[allow(dead_code)] // read by serde only
    struct Config {
        name: String,
        fit: Fit,
    }

    #[derive(Debug, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)] // read by serde only
    struct Fit {
        epochs: usize,
    }

    fn err(text: &str) -> TomlError {
        parse::<Config>(text, Path::new("c.toml")).unwrap_err()
    }

    #[test]
    fn wrong_type_names_line_and_table_key() {
        let e = err("name = \"a\"\n\n[fit]\nepochs = \"many\"\n");
        assert_eq!(e.line, Some(4));
        assert_eq!(e.field.as_deref(), Some("fit.epochs"));
        let shown = e.to_string();
        assert!(
            shown.starts_with("c.toml:4: fit.epochs: invalid type"),
            "{shown}"
        );
        assert!(!shown.contains('\n'), "{shown}");
    }

    #[test]
    fn top_level_key_and_header_errors() {
        let e = err("name = 3\n[fit]\nepochs = 1\n");
        assert_eq!((e.line, e.field.as_deref()), (Some(1), Some("name")));
        // A table missing a field is reported at its header.
        let e = err("name = \"a\"\n[fit]\n");
        assert_eq!(e.field.as_deref(), Some("[fit]"), "{e}");
        assert!(e.message.contains("epochs"), "{e}");
    }

    #[test]
    fn unreadable_file_has_no_line() {
        let e = read::<Config>(Path::new("/nonexistent/c.toml")).unwrap_err();
        assert_eq!(e.line, None);
        assert!(
            e.to_string()
                .starts_with("/nonexistent/c.toml: cannot read:"),
            "{e}"
        );
    }

    #[test]
    fn line_at_counts_newlines_and_clamps() {
        let text = "a\nbé\nc";
        assert_eq!(line_at(text, 0), 1);
        assert_eq!(line_at(text, 2), 2);
        // Inside the two-byte 'é' and past the end: no panic.
        assert_eq!(line_at(text, 4), 2);
        assert_eq!(line_at(text, 99), 3);
    }
}
