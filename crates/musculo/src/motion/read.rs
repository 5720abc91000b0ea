//! Readers for the imitation-data CSV and OpenSim `.mot` / `.sto` formats (see the module docs).

use std::collections::HashMap;
use std::path::Path;

use super::{AngleUnit, Motion, MotionError, ReadOptions};
use crate::model::{Model, MotionType};

/// What one file column holds.
#[derive(Debug, Clone, Copy, PartialEq)]
enum ColumnRole {
    Time,
    Value(usize),
    Speed(usize),
    Ignored,
}

/// Reads the RUG imitation-data CSV format (`data/175-FIX.csv`): radians and metres.
pub fn read_csv(path: &Path, model: &Model) -> Result<Motion, MotionError> {
    read_csv_with(path, model, &ReadOptions::default())
}

/// [`read_csv`] with [`ReadOptions`] (angles in degrees, renamed columns, required coordinates).
pub fn read_csv_with(
    path: &Path,
    model: &Model,
    options: &ReadOptions,
) -> Result<Motion, MotionError> {
    let text = read_text(path)?;
    let table = formats::csv::parse(&text)
        .map_err(|e| MotionError::new(path, e.line, None, e.message))?
        .ok_or_else(|| MotionError::new(path, None, None, "empty file (expected a header row)"))?;
    let labels: Vec<&str> = table.header.iter().map(String::as_str).collect();
    let roles = column_roles(path, table.header_line, &labels, model, options)?;
    let rows = table.rows.iter().map(|row| (row.line, row.cells()));
    let in_degrees = options.angles == Some(AngleUnit::Degrees);
    build(path, model, &labels, &roles, rows, in_degrees)
}

/// Reads an OpenSim `.mot` or `.sto` file (header up to `endheader`; `inDegrees` honoured).
pub fn read_sto(path: &Path, model: &Model) -> Result<Motion, MotionError> {
    read_sto_with(path, model, &ReadOptions::default())
}

/// [`read_sto`] with [`ReadOptions`]; an explicit angle unit overrides the `inDegrees` header.
pub fn read_sto_with(
    path: &Path,
    model: &Model,
    options: &ReadOptions,
) -> Result<Motion, MotionError> {
    let text = read_text(path)?;
    let mut lines = text.lines().enumerate();
    let mut in_degrees = false;
    let mut n_rows = None;
    let mut n_columns = None;
    let mut ended = false;
    for (i, line) in lines.by_ref() {
        let line = line.trim();
        if line.eq_ignore_ascii_case("endheader") {
            ended = true;
            break;
        }
        let Some((key, value)) = line.split_once('=') else {
            continue;
        };
        let (key, value) = (key.trim(), value.trim());
        let err = |what: &str| {
            MotionError::new(
                path,
                Some(i + 1),
                None,
                format!("header {key}={value} (expected {what})"),
            )
        };
        match key {
            "version" if value != "1" => return Err(err("version=1")),
            "nRows" => n_rows = Some(value.parse::<usize>().map_err(|_| err("a row count"))?),
            "nColumns" => {
                n_columns = Some(value.parse::<usize>().map_err(|_| err("a column count"))?)
            }
            "inDegrees" => {
                in_degrees = match value.to_ascii_lowercase().as_str() {
                    "yes" | "true" => true,
                    "no" | "false" => false,
                    _ => return Err(err("yes or no")),
                }
            }
            _ => {}
        }
    }
    if !ended {
        return Err(MotionError::new(
            path,
            None,
            None,
            "no 'endheader' line (expected an OpenSim .mot/.sto header)",
        ));
    }
    let mut body = lines.filter(|(_, l)| !l.trim().is_empty());
    let (label_index, label_line) = body
        .next()
        .ok_or_else(|| MotionError::new(path, None, None, "no column labels after 'endheader'"))?;
    let labels: Vec<&str> = if label_line.contains('\t') {
        label_line.split('\t').map(str::trim).collect()
    } else {
        label_line.split_whitespace().collect()
    };
    if let Some(n) = n_columns.filter(|&n| n != labels.len()) {
        return Err(MotionError::new(
            path,
            Some(label_index + 1),
            None,
            format!(
                "{} column labels but the header says nColumns={n}",
                labels.len()
            ),
        ));
    }
    let roles = column_roles(path, label_index + 1, &labels, model, options)?;
    if let Some(unit) = options.angles {
        in_degrees = unit == AngleUnit::Degrees;
    }
    let rows: Vec<(usize, Vec<&str>)> = body
        .map(|(i, l)| (i + 1, l.split_whitespace().collect()))
        .collect();
    if let Some(n) = n_rows.filter(|&n| n != rows.len()) {
        return Err(MotionError::new(
            path,
            None,
            None,
            format!("{} data rows but the header says nRows={n}", rows.len()),
        ));
    }
    build(path, model, &labels, &roles, rows.into_iter(), in_degrees)
}

fn read_text(path: &Path) -> Result<String, MotionError> {
    std::fs::read_to_string(path)
        .map_err(|e| MotionError::new(path, None, None, format!("cannot read: {e}")))
}

/// Classifies each label: `time`, a coordinate, a coordinate speed (`_speed`, `_vel`, `/speed`), or other;
/// `options.columns` renames labels first (a value label and its speed labels).
fn column_roles(
    path: &Path,
    line: usize,
    labels: &[&str],
    model: &Model,
    options: &ReadOptions,
) -> Result<Vec<ColumnRole>, MotionError> {
    let index: HashMap<&str, usize> = model
        .coordinates
        .iter()
        .enumerate()
        .map(|(i, c)| (c.name.as_str(), i))
        .collect();
    let mut renamed: HashMap<String, &str> = HashMap::new();
    for (from, to) in &options.columns {
        if !index.contains_key(to.as_str()) {
            return Err(MotionError::new(
                path,
                Some(line),
                Some(from.clone()),
                format!(
                    "mapped to '{to}', which is not a coordinate of model {} (expected one of its coordinate names)",
                    model.name
                ),
            ));
        }
        if !labels.contains(&from.as_str()) {
            return Err(MotionError::new(
                path,
                Some(line),
                Some(from.clone()),
                format!("no such column to map to '{to}' (expected a label of this header)"),
            ));
        }
        for suffix in ["", "_speed", "_vel"] {
            renamed.insert(format!("{from}{suffix}"), to.as_str());
        }
    }
    let mut roles = Vec::with_capacity(labels.len());
    let mut seen = HashMap::new();
    let mapped: Vec<String> = labels
        .iter()
        .map(|&label| match renamed.get(label) {
            Some(to) if options.columns.iter().any(|(from, _)| from == label) => to.to_string(),
            Some(to) => format!("{to}_speed"),
            None => label.to_string(),
        })
        .collect();
    for (col, label) in mapped.iter().enumerate() {
        let label = label.as_str();
        // OpenSim 4 state paths: /jointset/<joint>/<coordinate>/value|speed.
        let (name, speed) = if label.starts_with('/') {
            let mut parts = label.rsplit('/');
            match (parts.next(), parts.next()) {
                (Some("value"), Some(name)) => (name, false),
                (Some("speed"), Some(name)) => (name, true),
                _ => (label, false),
            }
        } else if let Some(name) = label
            .strip_suffix("_speed")
            .or_else(|| label.strip_suffix("_vel"))
        {
            if index.contains_key(name) {
                (name, true)
            } else {
                (label, false)
            }
        } else {
            (label, false)
        };
        let role = if label == "time" {
            ColumnRole::Time
        } else {
            match index.get(name) {
                Some(&c) if speed => ColumnRole::Speed(c),
                Some(&c) => ColumnRole::Value(c),
                None => ColumnRole::Ignored,
            }
        };
        let previous = if role == ColumnRole::Ignored {
            None
        } else {
            seen.insert(role_key(role), col)
        };
        if let Some(first) = previous {
            return Err(MotionError::new(
                path,
                Some(line),
                Some(labels[col].to_string()),
                format!(
                    "duplicates column {} (expected each of time/coordinate/speed once)",
                    first + 1
                ),
            ));
        }
        roles.push(role);
    }
    if !roles.contains(&ColumnRole::Time) {
        return Err(MotionError::new(path, Some(line), None, "no 'time' column"));
    }
    if options.require_unlocked
        && let Some(missing) = model
            .coordinates
            .iter()
            .enumerate()
            .find(|(c, coordinate)| !coordinate.locked && !roles.contains(&ColumnRole::Value(*c)))
    {
        return Err(MotionError::new(
            path,
            Some(line),
            None,
            format!(
                "no column for coordinate '{}' (expected one for every unlocked coordinate of model {}; \
                     map a differently named column to it)",
                missing.1.name, model.name
            ),
        ));
    }
    Ok(roles)
}

fn role_key(role: ColumnRole) -> (u8, usize) {
    match role {
        ColumnRole::Time => (0, 0),
        ColumnRole::Value(c) => (1, c),
        ColumnRole::Speed(c) => (2, c),
        ColumnRole::Ignored => (3, 0),
    }
}

/// Parses the rows and fills defaults (see the module docs).
fn build<'a>(
    path: &Path,
    model: &Model,
    labels: &[&str],
    roles: &[ColumnRole],
    rows: impl Iterator<Item = (usize, Vec<&'a str>)>,
    in_degrees: bool,
) -> Result<Motion, MotionError> {
    let n = model.coordinates.len();
    let has_value: Vec<bool> = (0..n)
        .map(|c| roles.contains(&ColumnRole::Value(c)))
        .collect();
    let has_speed: Vec<bool> = (0..n)
        .map(|c| roles.contains(&ColumnRole::Speed(c)))
        .collect();
    let any_speed = has_speed.iter().any(|&s| s);
    for c in 0..n {
        let name = &model.coordinates[c].name;
        if has_speed[c] && !has_value[c] {
            return Err(MotionError::new(
                path,
                None,
                None,
                format!("speed column for '{name}' but no value column"),
            ));
        }
        if any_speed && has_value[c] && !has_speed[c] {
            return Err(MotionError::new(
                path,
                None,
                None,
                format!(
                    "the file has speed columns but none for '{name}' (expected one per coordinate present)"
                ),
            ));
        }
    }
    let scale: Vec<f64> = model
        .coordinates
        .iter()
        .map(|c| {
            if in_degrees && c.motion_type == MotionType::Rotational {
                std::f64::consts::PI / 180.0
            } else {
                1.0
            }
        })
        .collect();
    let mut time = Vec::new();
    let mut values = Vec::new();
    let mut speeds = Vec::new();
    for (line, fields) in rows {
        if fields.len() != labels.len() {
            return Err(MotionError::new(
                path,
                Some(line),
                None,
                format!(
                    "{} fields (expected {}, one per column label)",
                    fields.len(),
                    labels.len()
                ),
            ));
        }
        let start = values.len();
        values.extend(model.coordinates.iter().map(|c| c.default_value));
        if any_speed {
            speeds.extend(model.coordinates.iter().map(|c| c.default_speed));
        }
        for (col, (&role, field)) in roles.iter().zip(&fields).enumerate() {
            if role == ColumnRole::Ignored {
                continue;
            }
            let v: f64 = field
                .parse()
                .ok()
                .filter(|v: &f64| v.is_finite())
                .ok_or_else(|| {
                    MotionError::new(
                        path,
                        Some(line),
                        Some(labels[col].to_string()),
                        format!("'{field}' (expected a finite number)"),
                    )
                })?;
            match role {
                ColumnRole::Time => {
                    if let Some(&last) = time.last().filter(|&&last| v <= last) {
                        return Err(MotionError::new(
                            path,
                            Some(line),
                            Some("time".into()),
                            format!("{v} after {last} (expected strictly increasing times)"),
                        ));
                    }
                    time.push(v);
                }
                ColumnRole::Value(c) => values[start + c] = v * scale[c],
                ColumnRole::Speed(c) => speeds[start + c] = v * scale[c],
                ColumnRole::Ignored => {}
            }
        }
    }
    if time.is_empty() {
        return Err(MotionError::new(path, None, None, "no data rows"));
    }
    let defaulted = (0..n)
        .filter(|&c| !has_value[c])
        .map(|c| model.coordinates[c].name.clone())
        .collect();
    let ignored_columns = labels
        .iter()
        .zip(roles)
        .filter(|(l, r)| **r == ColumnRole::Ignored && !l.is_empty())
        .map(|(l, _)| l.to_string())
        .collect();
    Ok(Motion {
        time,
        coordinates: model.coordinates.iter().map(|c| c.name.clone()).collect(),
        values,
        speeds: any_speed.then_some(speeds),
        defaulted,
        ignored_columns,
    })
}
