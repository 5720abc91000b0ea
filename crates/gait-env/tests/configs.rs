//! The committed environment configurations (`configs/*env*.toml`): every one loads, and every
//! layered one (`extends`, `formats::toml`) differs from the file it extends only in the values it
//! sets itself.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use gait_env::EnvConfig;

fn configs_folder() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs")
}

/// The environment files of `configs/` (`env*.toml`, `*_env.toml`).
fn env_files() -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(configs_folder())
        .expect("configs/ is readable")
        .map(|e| e.expect("a folder entry").path())
        .filter(|p| {
            let name = p.file_name().and_then(|n| n.to_str()).unwrap_or("");
            name.ends_with(".toml") && (name.starts_with("env") || name.ends_with("_env.toml"))
        })
        .collect();
    files.sort();
    files
}

/// `table.key` → value of every leaf of a TOML table.
fn leaves(table: &toml::Table, prefix: &str, out: &mut BTreeMap<String, toml::Value>) {
    for (key, value) in table {
        let path = if prefix.is_empty() {
            key.clone()
        } else {
            format!("{prefix}.{key}")
        };
        match value {
            toml::Value::Table(inner) => leaves(inner, &path, out),
            other => {
                out.insert(path, other.clone());
            }
        }
    }
}

fn resolved_leaves(path: &Path) -> BTreeMap<String, toml::Value> {
    let config = EnvConfig::from_file(path).unwrap_or_else(|e| panic!("{e}"));
    let table: toml::Table = toml::from_str(&config.to_toml()).expect("resolved config is TOML");
    let mut out = BTreeMap::new();
    leaves(&table, "", &mut out);
    out
}

#[test]
fn every_environment_config_loads_and_overlays_change_only_what_they_set() {
    let files = env_files();
    assert!(
        files.len() >= 10,
        "expected the thesis, AB06, walking and fine-tuning environments: {files:?}"
    );
    let mut layered = 0;
    for file in &files {
        let resolved = resolved_leaves(file);
        let text = std::fs::read_to_string(file).expect("readable");
        let own: toml::Table = toml::from_str(&text).expect("TOML");
        let Some(base) = own.get("extends").and_then(toml::Value::as_str) else {
            continue;
        };
        layered += 1;
        let mut set = BTreeMap::new();
        leaves(&own, "", &mut set);
        set.remove("extends");
        let below = resolved_leaves(&file.parent().expect("in configs/").join(base));
        let changed: Vec<&String> = resolved
            .keys()
            .chain(below.keys())
            .filter(|k| resolved.get(*k) != below.get(*k))
            .collect();
        assert!(
            !changed.is_empty(),
            "{}: changes nothing over {base}",
            file.display()
        );
        for key in changed {
            assert!(
                set.contains_key(key),
                "{}: {key} differs from {base} but the file does not set it",
                file.display()
            );
        }
    }
    assert!(layered >= 7, "the fine-tuning variants are overlays");
}
