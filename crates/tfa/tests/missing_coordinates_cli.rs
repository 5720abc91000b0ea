//! No silent defaults for missing data (issue 15, part 5): a motion without an unlocked coordinate
//! (`knee_angle_r` dropped) is refused by `tfa sim`, `tfa static-opt` and `tfa bench` unless
//! `--allow-missing-coordinates` is given, and then a warning names the coordinate; a controls CSV
//! (no coordinate at all) is refused as a motion either way.

use std::path::{Path, PathBuf};

mod common;
use common::{repo, stderr, tfa};

/// A scratch folder, removed on drop.
struct Scratch(PathBuf);
impl Scratch {
    fn new(tag: &str) -> Scratch {
        let dir = std::env::temp_dir().join(format!("tfa-missing-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        Scratch(dir)
    }
    fn path(&self, name: &str) -> String {
        self.0.join(name).to_str().expect("utf-8").to_string()
    }
}
impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// The first five frames of the thesis motion without the `knee_angle_r` value and speed columns.
fn motion_without_right_knee(s: &Scratch) -> String {
    let text = std::fs::read_to_string(repo().join("data/175-FIX.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let keep: Vec<usize> = (0..header.len())
        .filter(|&i| !header[i].starts_with("knee_angle_r"))
        .collect();
    assert_eq!(keep.len(), header.len() - 2);
    let mut out = String::new();
    for line in std::iter::once(header.join(",").as_str()).chain(lines.take(5)) {
        let fields: Vec<&str> = line.split(',').collect();
        let kept: Vec<&str> = keep.iter().map(|&i| fields[i]).collect();
        out.push_str(&kept.join(","));
        out.push('\n');
    }
    let path = s.path("no_knee_r.csv");
    std::fs::write(&path, out).unwrap();
    path
}

/// Runs `args` without and with `--allow-missing-coordinates`: refused first, then a warning naming
/// the coordinate and success.
fn refused_then_warned(args: &[&str], motion: &str) {
    let o = tfa(args);
    assert!(!o.status.success(), "accepted: {args:?}");
    let err = stderr(&o);
    assert!(
        err.contains(motion)
            && err.contains("knee_angle_r")
            && err.contains("--allow-missing-coordinates")
            && err.trim().lines().count() == 1,
        "{err}"
    );
    let mut allowed = args.to_vec();
    allowed.push("--allow-missing-coordinates");
    let o = tfa(&allowed);
    assert!(o.status.success(), "{}", stderr(&o));
    let warning = stderr(&o);
    assert!(
        warning.contains("knee_angle_r") && warning.contains("held at the model default"),
        "{warning}"
    );
}

#[test]
fn sim_refuses_a_missing_coordinate_unless_allowed() {
    let s = Scratch::new("sim");
    let motion = motion_without_right_knee(&s);
    let init = format!("{motion}:0");
    let out = s.path("sim.csv");
    refused_then_warned(
        &[
            "sim",
            "--init",
            &init,
            "--controls",
            "tests/fixtures/forward/controls.csv",
            "--out",
            &out,
        ],
        &motion,
    );
    let config = std::fs::read_to_string(format!("{out}.config.toml")).unwrap();
    assert!(
        config.contains("defaulted_coordinates = [\"knee_angle_r\"]"),
        "{config}"
    );
}

#[test]
fn static_opt_refuses_a_missing_coordinate_unless_allowed() {
    let s = Scratch::new("so");
    let motion = motion_without_right_knee(&s);
    let out = s.path("so.csv");
    refused_then_warned(&["static-opt", "--motion", &motion, "--out", &out], &motion);
}

#[test]
fn bench_refuses_a_missing_coordinate_unless_allowed() {
    let s = Scratch::new("bench");
    let motion = motion_without_right_knee(&s);
    refused_then_warned(
        &[
            "bench", "--motion", &motion, "--rounds", "1", "--steps", "5",
        ],
        &motion,
    );
}

#[test]
fn static_opt_refuses_a_controls_file_even_when_allowed() {
    let s = Scratch::new("controls");
    let out = s.path("so.csv");
    for extra in [None, Some("--allow-missing-coordinates")] {
        let mut args = vec![
            "static-opt",
            "--motion",
            "tests/fixtures/forward/controls.csv",
            "--out",
            &out,
        ];
        args.extend(extra);
        let o = tfa(&args);
        assert!(!o.status.success(), "solved a controls file ({extra:?})");
        let err = stderr(&o);
        assert!(err.contains("a controls file is not a motion"), "{err}");
        assert!(!Path::new(&out).exists());
    }
}
