//! Outputs are all or nothing (issue 15, part 7): a bad `--out` leaves no temporary file, and a
//! command with several outputs (`static-opt --id-out`, `record --mot`) writes all of them or none.

use std::path::{Path, PathBuf};

mod common;
use common::{repo, stderr, tfa};

/// A fresh scratch folder, removed on drop.
struct Scratch(PathBuf);
impl Scratch {
    fn new(tag: &str) -> Scratch {
        let dir = std::env::temp_dir().join(format!("tfa-outputs-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        Scratch(dir)
    }
    fn path(&self, name: &str) -> String {
        self.0.join(name).to_str().expect("utf-8").to_string()
    }
    /// Every file under the folder (recursively, hidden ones too), relative, sorted.
    fn files(&self) -> Vec<String> {
        fn walk(dir: &Path, base: &Path, out: &mut Vec<String>) {
            for e in std::fs::read_dir(dir).unwrap() {
                let p = e.unwrap().path();
                if p.is_dir() {
                    walk(&p, base, out);
                } else {
                    out.push(p.strip_prefix(base).unwrap().display().to_string());
                }
            }
        }
        let mut v = Vec::new();
        walk(&self.0, &self.0, &mut v);
        v.sort();
        v
    }
}
impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// The first five frames of the thesis motion (static optimization of them takes milliseconds).
fn short_motion(s: &Scratch) -> String {
    let text = std::fs::read_to_string(repo().join("data/175-FIX.csv")).unwrap();
    let head: Vec<&str> = text.lines().take(6).collect();
    let path = s.path("short.csv");
    std::fs::write(&path, head.join("\n") + "\n").unwrap();
    path
}

#[test]
fn out_naming_a_folder_is_refused_and_leaves_no_temporary_file() {
    let s = Scratch::new("dir");
    let dir = s.path("runs");
    std::fs::create_dir(&dir).unwrap();
    let o = tfa(&[
        "sim",
        "--init",
        "data/175-FIX.csv:0",
        "--controls",
        "tests/fixtures/forward/controls.csv",
        "--out",
        &dir,
    ]);
    assert!(!o.status.success());
    let err = stderr(&o);
    assert!(err.contains("is a directory"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(s.files().is_empty(), "left behind: {:?}", s.files());
}

#[test]
fn static_opt_failing_on_its_second_output_writes_none() {
    let s = Scratch::new("so");
    let motion = short_motion(&s);
    let (out, id_out) = (s.path("so.csv"), s.path("missing/id.csv"));
    let o = tfa(&[
        "static-opt",
        "--motion",
        &motion,
        "--out",
        &out,
        "--id-out",
        &id_out,
    ]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("missing/id.csv"), "{}", stderr(&o));
    assert_eq!(s.files(), vec!["short.csv"]);
    // With a writable --id-out all three files appear.
    let id_out = s.path("id.csv");
    let o = tfa(&[
        "static-opt",
        "--motion",
        &motion,
        "--out",
        &out,
        "--id-out",
        &id_out,
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        s.files(),
        vec!["id.csv", "short.csv", "so.csv", "so.csv.config.toml"]
    );
}

#[test]
fn record_failing_on_its_mot_writes_no_mcap() {
    let s = Scratch::new("record");
    let (out, mot) = (s.path("ep.mcap"), s.path("missing/ep.mot"));
    let o = tfa(&[
        "record",
        "--policy",
        "zero",
        "--episodes",
        "1",
        "--out",
        &out,
        "--mot",
        &mot,
    ]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("missing/ep.mot"), "{}", stderr(&o));
    assert!(s.files().is_empty(), "left behind: {:?}", s.files());
}
