//! TOML configs with located errors: [`parse`] / [`read`] give a serde type or a [`TomlError`]
//! naming the file, the 1-based line and the `table.key` (toml's own message names neither, e.g.
//! "invalid type: string \"wide\", expected usize").
//!
//! **Layered files.** A config may start from another one: a top-level `extends = "base.toml"`
//! (a path relative to the extending file's folder) reads the base first — itself possibly
//! extending a third — and then lays this file's values over it. Tables merge key by key, at every
//! depth; any other value (numbers, strings, arrays, arrays of tables) replaces the base's whole.
//! So a variant of `configs/walk_env.toml` is the handful of lines that differ, not a copy. Paths
//! *inside* the files are not rebased: every tfa config names its files relative to the working
//! directory, whichever layer they come from. An error in the merged values is reported at the
//! layer that sets the offending key (the extending file first), with its line.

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

/// The top-level key that lays a file over a base file (module doc, "Layered files").
pub const EXTENDS_KEY: &str = "extends";

/// How many files one chain of `extends` may hold (a guard against runaway chains; cycles are
/// reported as such).
const MAX_LAYERS: usize = 16;

/// Reads `path` and parses it ([`parse`]); an unreadable file is a [`TomlError`] without a line.
pub fn read<T: DeserializeOwned>(path: &Path) -> Result<T, TomlError> {
    parse(&read_text(path)?, path)
}

/// Parses `text` (the contents of `file`, which names it in errors) into `T`, reading the files it
/// `extends` (relative to `file`'s folder; module doc).
pub fn parse<T: DeserializeOwned>(text: &str, file: &Path) -> Result<T, TomlError> {
    // One file: deserialise its text directly, so every error keeps toml's own position. No key
    // can be `extends` without the word in the text, which spares the table parse of most files.
    let table = if text.contains(EXTENDS_KEY) {
        Some(::toml::from_str::<::toml::Table>(text).map_err(|e| locate(file, text, &e))?)
    } else {
        None
    };
    let Some(table) = table.filter(|t| t.contains_key(EXTENDS_KEY)) else {
        return ::toml::from_str(text).map_err(|e| locate(file, text, &e));
    };
    let layers = read_layers(file, text, table)?;
    let merged = layers
        .iter()
        .rev()
        .fold(::toml::Table::new(), |mut base, layer| {
            merge_into(&mut base, layer.table.clone());
            base
        });
    // Deserialise the merged values through their text, so that an error carries a field, which
    // is then traced back to the layer (file and line) that sets it.
    let merged_text = ::toml::to_string(&merged).map_err(|e| TomlError {
        file: file.to_path_buf(),
        line: None,
        field: None,
        message: format!("the merged layers do not form a TOML table: {e}"),
    })?;
    ::toml::from_str(&merged_text).map_err(|e| {
        let in_merged = locate(file, &merged_text, &e);
        trace_to_layer(&layers, in_merged)
    })
}

/// One file of a chain of `extends`: its path, text and table (without the `extends` key).
struct Layer {
    file: PathBuf,
    text: String,
    table: ::toml::Table,
}

/// The chain of layers that starts at `file` (whose text and table are given), the extending file
/// first, its base next, and so on.
fn read_layers(file: &Path, text: &str, table: ::toml::Table) -> Result<Vec<Layer>, TomlError> {
    let mut layers = vec![Layer {
        file: file.to_path_buf(),
        text: text.to_string(),
        table,
    }];
    loop {
        let layer = layers.last_mut().expect("at least the extending file");
        let at_key = |layer: &Layer, message: String| TomlError {
            file: layer.file.clone(),
            line: find_field_line(&layer.text, EXTENDS_KEY),
            field: Some(EXTENDS_KEY.to_string()),
            message,
        };
        let base = match layer.table.remove(EXTENDS_KEY) {
            None => return Ok(layers),
            Some(::toml::Value::String(base)) if !base.trim().is_empty() => {
                layer.file.parent().unwrap_or(Path::new("")).join(base)
            }
            Some(other) => {
                return Err(at_key(
                    layer,
                    format!(
                        "{other}: expected the path of a TOML file (relative to this file's folder)"
                    ),
                ));
            }
        };
        let layer = layers.last().expect("at least the extending file");
        if layers.iter().any(|l| same_file(&base, &l.file)) {
            let chain: Vec<String> = layers
                .iter()
                .map(|l| l.file.display().to_string())
                .chain([base.display().to_string()])
                .collect();
            return Err(at_key(
                layer,
                format!("extends itself: {}", chain.join(" → ")),
            ));
        }
        if layers.len() >= MAX_LAYERS {
            return Err(at_key(
                layer,
                format!("more than {MAX_LAYERS} files in one chain of `{EXTENDS_KEY}`"),
            ));
        }
        let base_text = read_text(&base)
            .map_err(|e| at_key(layer, format!("{}: {}", base.display(), e.message)))?;
        let table = ::toml::from_str(&base_text).map_err(|e| locate(&base, &base_text, &e))?;
        layers.push(Layer {
            file: base,
            text: base_text,
            table,
        });
    }
}

/// Lays `top` over `base`: tables merge key by key, every other value replaces the base's.
fn merge_into(base: &mut ::toml::Table, top: ::toml::Table) {
    for (key, value) in top {
        match (base.get_mut(&key), value) {
            (Some(::toml::Value::Table(below)), ::toml::Value::Table(above)) => {
                merge_into(below, above)
            }
            (_, value) => {
                base.insert(key, value);
            }
        }
    }
}

/// An error found in the merged text, reported at the first layer (extending file first) that
/// sets its field, with that file's line; a field no layer sets (a missing one) names the
/// extending file and the chain.
fn trace_to_layer(layers: &[Layer], in_merged: TomlError) -> TomlError {
    // A missing top-level field has no line of its own (toml points at the text's start).
    let missing_at_top = in_merged.message.starts_with("missing field")
        && !in_merged
            .field
            .as_deref()
            .is_some_and(|f| f.starts_with('['));
    let field = in_merged.field.clone().filter(|_| !missing_at_top);
    let found = field.as_deref().and_then(|field| {
        layers
            .iter()
            .find_map(|l| find_field_line(&l.text, field).map(|line| (l, line)))
    });
    match found {
        Some((layer, line)) => TomlError {
            file: layer.file.clone(),
            line: Some(line),
            field,
            message: if std::ptr::eq(layer, &layers[0]) {
                in_merged.message
            } else {
                format!(
                    "{} (a base of {})",
                    in_merged.message,
                    layers[0].file.display()
                )
            },
        },
        None => {
            let chain: Vec<String> = layers
                .iter()
                .skip(1)
                .map(|l| l.file.display().to_string())
                .collect();
            TomlError {
                file: layers[0].file.clone(),
                line: None,
                field,
                message: format!(
                    "{} (with the files it extends: {})",
                    in_merged.message,
                    chain.join(", ")
                ),
            }
        }
    }
}

/// The 1-based line of `text` that sets `field` (`key`, `table.key` or `[table]`, as
/// [`locate`] names fields), if one does.
fn find_field_line(text: &str, field: &str) -> Option<usize> {
    let (table, key) = match field.strip_prefix('[').and_then(|f| f.strip_suffix(']')) {
        Some(header) => (Some(header), None),
        None => match field.rsplit_once('.') {
            Some((table, key)) => (Some(table), Some(key)),
            None => (None, Some(field)),
        },
    };
    let mut current: Option<&str> = None;
    for (index, line) in text.lines().enumerate() {
        let trimmed = line.trim();
        if trimmed.starts_with('[') {
            current = Some(header_name(trimmed));
            if key.is_none() && current == table {
                return Some(index + 1);
            }
            continue;
        }
        let Some(wanted) = key else { continue };
        let line_key = trimmed
            .split_once('=')
            .map(|(k, _)| k.trim().trim_matches('"'));
        // A dotted key at top level (`episode.random_start = true`) counts as its table's.
        let matches = match (current, line_key) {
            (Some(t), Some(k)) => Some(t) == table && k == wanted,
            (None, Some(k)) => match table {
                Some(t) => k == format!("{t}.{wanted}"),
                None => k == wanted,
            },
            _ => false,
        };
        if matches {
            return Some(index + 1);
        }
    }
    None
}

/// Whether `a` and `b` name one file (by their canonical paths where both exist).
fn same_file(a: &Path, b: &Path) -> bool {
    match (std::fs::canonicalize(a), std::fs::canonicalize(b)) {
        (Ok(a), Ok(b)) => a == b,
        _ => a == b,
    }
}

/// The text of `path`; an unreadable file is a [`TomlError`] without a line.
fn read_text(path: &Path) -> Result<String, TomlError> {
    std::fs::read_to_string(path).map_err(|e| TomlError {
        file: path.to_path_buf(),
        line: None,
        field: None,
        message: format!("cannot read: {e}"),
    })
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

    /// A fresh folder under the system's temporary folder holding `files` (name, text).
    fn folder_with(test: &str, files: &[(&str, &str)]) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("formats-toml-{test}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("sub")).unwrap();
        for (name, text) in files {
            std::fs::write(dir.join(name), text).unwrap();
        }
        dir
    }

    #[derive(Debug, PartialEq, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Layered {
        name: String,
        tags: Vec<String>,
        fit: LayeredFit,
    }

    #[derive(Debug, PartialEq, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    struct LayeredFit {
        epochs: usize,
        rate: f64,
    }

    const BASE: &str = "name = \"base\"\ntags = [\"a\", \"b\"]\n\n[fit]\nepochs = 3\nrate = 0.5\n";

    #[test]
    fn extends_lays_tables_key_by_key_and_replaces_other_values() {
        let dir = folder_with(
            "merge",
            &[
                ("base.toml", BASE),
                (
                    "sub/mid.toml",
                    "extends = \"../base.toml\"\ntags = [\"c\"]\n[fit]\nrate = 0.25\n",
                ),
                ("sub/top.toml", "extends = \"mid.toml\"\nfit.epochs = 7\n"),
            ],
        );
        let top: Layered = read(&dir.join("sub/top.toml")).unwrap();
        assert_eq!(
            top,
            Layered {
                name: "base".into(),
                tags: vec!["c".into()],
                fit: LayeredFit {
                    epochs: 7,
                    rate: 0.25
                },
            }
        );
        // A file without `extends` is read as it stands.
        let base: Layered = read(&dir.join("base.toml")).unwrap();
        assert_eq!((base.fit.epochs, base.tags.len()), (3, 2));
    }

    #[test]
    fn an_error_in_a_layer_names_that_file_and_line() {
        let dir = folder_with(
            "errors",
            &[
                ("base.toml", BASE),
                (
                    "bad_type.toml",
                    "extends = \"base.toml\"\n\n[fit]\nepochs = \"many\"\n",
                ),
                (
                    "unknown.toml",
                    "extends = \"base.toml\"\n[fit]\nepoch = 2\n",
                ),
                (
                    "broken_base.toml",
                    "name = \"x\"\ntags = []\n[fit]\nepochs = -1\nrate = 1.0\n",
                ),
                (
                    "on_broken.toml",
                    "extends = \"broken_base.toml\"\nname = \"y\"\n",
                ),
                ("no_base.toml", "extends = \"missing.toml\"\n"),
                ("not_a_path.toml", "name = \"z\"\nextends = 3\n"),
                ("loop_a.toml", "extends = \"loop_b.toml\"\n"),
                ("loop_b.toml", "extends = \"loop_a.toml\"\n"),
                ("partial.toml", "name = \"p\"\n[fit]\nepochs = 1\n"),
                ("on_partial.toml", "extends = \"partial.toml\"\ntags = []\n"),
                ("name_only.toml", "name = \"n\"\n"),
                ("only_top.toml", "extends = \"name_only.toml\"\ntags = []\n"),
            ],
        );
        let err = |name: &str| read::<Layered>(&dir.join(name)).unwrap_err();
        let shown = |e: &TomlError| e.to_string().replace(&dir.display().to_string(), "D");

        let e = err("bad_type.toml");
        assert!(
            shown(&e).starts_with("D/bad_type.toml:4: fit.epochs: invalid type"),
            "{e}"
        );
        let e = err("unknown.toml");
        assert!(
            shown(&e).starts_with("D/unknown.toml:3: fit.epoch: unknown field"),
            "{e}"
        );
        // The bad value comes from the base: the base's file and line.
        let e = err("on_broken.toml");
        assert!(
            shown(&e).starts_with("D/broken_base.toml:4: fit.epochs: "),
            "{e}"
        );
        assert!(shown(&e).ends_with("(a base of D/on_broken.toml)"), "{e}");
        let e = err("no_base.toml");
        assert!(
            shown(&e).starts_with("D/no_base.toml:1: extends: D/missing.toml: cannot read"),
            "{e}"
        );
        let e = err("not_a_path.toml");
        assert!(
            shown(&e).starts_with("D/not_a_path.toml:2: extends: 3: expected the path"),
            "{e}"
        );
        let e = err("loop_a.toml");
        assert!(
            shown(&e).contains("extends itself: D/loop_a.toml → D/loop_b.toml → D/loop_a.toml"),
            "{e}"
        );
        // A table a base holds but does not fill: that base's header, and the file read.
        let e = err("on_partial.toml");
        assert!(
            shown(&e).starts_with(
                "D/partial.toml:2: [fit]: missing field `rate` (a base of D/on_partial.toml)"
            ),
            "{e}"
        );
        // A field no layer sets: the extending file, and the chain it read.
        let e = err("only_top.toml");
        assert!(shown(&e).starts_with("D/only_top.toml: "), "{e}");
        assert!(
            shown(&e).contains("(with the files it extends: D/name_only.toml)"),
            "{e}"
        );
        for e in [
            err("bad_type.toml"),
            err("on_partial.toml"),
            err("loop_a.toml"),
        ] {
            assert!(!e.to_string().contains('\n'), "{e}");
        }
    }

    #[test]
    fn field_lines_are_found_under_headers_and_as_dotted_keys() {
        let text = "a = 1\n[t]\nk = 2\n[u.v]\n\"k\" = 3\n";
        assert_eq!(find_field_line(text, "a"), Some(1));
        assert_eq!(find_field_line(text, "t.k"), Some(3));
        assert_eq!(find_field_line(text, "u.v.k"), Some(5));
        assert_eq!(find_field_line(text, "[u.v]"), Some(4));
        assert_eq!(find_field_line("t.k = 1\n", "t.k"), Some(1));
        assert_eq!(find_field_line(text, "t.missing"), None);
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
