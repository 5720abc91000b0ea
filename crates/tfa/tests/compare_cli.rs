//! `tfa compare-rollouts` on recordings with known differences: a rollout against itself agrees
//! everywhere; against a copy with the right knee shifted by 0.1 rad it differs by exactly 5.73° in
//! that coordinate and nowhere else; a shortened copy reports its own length; bad input is a
//! one-line error naming the file and what was expected.

mod common;

use common::{fails, ok, scratch, succeeds};
use std::path::Path;

/// Records one random-policy episode with its per-step CSV (and the config next to it) into `dir`.
fn record(dir: &Path) -> std::path::PathBuf {
    let csv = dir.join("a.csv");
    succeeds(&[
        "record",
        "--policy",
        "random",
        "--seed",
        "3",
        "--out",
        dir.join("a.mcap").to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
    ]);
    csv
}

/// Writes a copy of `csv` as `name` (with its config) after `edit(header, row cells)` on each row.
fn copy_with(
    csv: &Path,
    name: &str,
    rows: usize,
    edit: impl Fn(&[&str], &mut Vec<String>),
) -> std::path::PathBuf {
    let text = std::fs::read_to_string(csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let mut out = header.join(",") + "\n";
    for line in lines.take(rows) {
        let mut cells: Vec<String> = line.split(',').map(str::to_string).collect();
        edit(&header, &mut cells);
        out += &(cells.join(",") + "\n");
    }
    let path = csv.with_file_name(name);
    std::fs::write(&path, out).unwrap();
    path
}

fn csv_rows(path: &Path) -> Vec<Vec<String>> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect()
}

#[test]
fn known_differences_are_measured() {
    let dir = scratch("compare", "known");
    let a = record(&dir);
    let rows = std::fs::read_to_string(&a).unwrap().lines().count() - 1;
    assert!(
        rows > 10,
        "the recorded episode is too short to compare: {rows} rows"
    );

    // Against itself: zero joint differences, every defined gait measure agrees.
    let same = dir.join("same");
    let run = succeeds(&[
        "compare-rollouts",
        a.to_str().unwrap(),
        a.to_str().unwrap(),
        "--out",
        same.to_str().unwrap(),
    ]);
    let out = String::from_utf8_lossy(&run.stdout);
    assert!(out.contains("rotations RMS 0.00°"), "{out}");
    assert!(
        !String::from_utf8_lossy(&run.stderr).contains("warning"),
        "a whole episode is not cut short"
    );
    // A copy cut after 8 rows: compared, with a warning that it stops before its episode ended.
    let cut = copy_with(&a, "cut.csv", 8, |_, _| {});
    let run = succeeds(&[
        "compare-rollouts",
        a.to_str().unwrap(),
        cut.to_str().unwrap(),
        "--out",
        dir.join("cut").to_str().unwrap(),
    ]);
    let warning = String::from_utf8_lossy(&run.stderr);
    assert!(
        warning.contains("warning: ")
            && warning.contains("cut.csv: episode 0 ends on a `running` row at 0.07 s")
            && warning.trim().lines().count() == 1,
        "{warning}"
    );
    for row in csv_rows(&same.join("joints.csv")) {
        assert_eq!(row[2].parse::<f64>().unwrap(), 0.0, "{row:?}");
    }
    let quality = csv_rows(&same.join("gait_quality.csv"));
    assert!(quality.iter().any(|r| r[6] == "true"), "{quality:?}");
    assert!(quality.iter().all(|r| r[6] != "false"), "{quality:?}");
    assert!(same.join("comparison.md").exists() && same.join("config.toml").exists());

    // The right knee 0.1 rad off in every row: its RMS is 0.1 rad, the others' 0.
    let shifted = copy_with(&a, "b.csv", usize::MAX, |header, cells| {
        let k = header.iter().position(|h| *h == "knee_angle_r").unwrap();
        let v: f64 = cells[k].parse().unwrap();
        cells[k] = (v + 0.1).to_string();
    });
    std::fs::copy(dir.join("a.csv.config.toml"), dir.join("b.csv.config.toml")).unwrap();
    let knee = dir.join("knee");
    ok(&[
        "compare-rollouts",
        a.to_str().unwrap(),
        shifted.to_str().unwrap(),
        "--out",
        knee.to_str().unwrap(),
    ]);
    for row in csv_rows(&knee.join("joints.csv")) {
        let rms: f64 = row[2].parse().unwrap();
        if row[0] == "knee_angle_r" {
            assert!((rms - 0.1f64.to_degrees()).abs() < 1e-9, "{row:?}");
        } else {
            assert!(rms < 1e-12, "{row:?}");
        }
    }
    // The knee range is a P95 − P5 span: a constant offset leaves it unchanged.
    let knee_range = csv_rows(&knee.join("gait_quality.csv"))
        .into_iter()
        .find(|r| r[0] == "knee_range" && r[1] == "right")
        .unwrap();
    assert_eq!(knee_range[6], "true", "{knee_range:?}");

    // A copy cut after 10 steps: its length and return are its own.
    let short = copy_with(&a, "c.csv", 11, |_, _| {});
    let cut = dir.join("cut");
    let out = ok(&[
        "compare-rollouts",
        a.to_str().unwrap(),
        short.to_str().unwrap(),
        "--labels",
        "full,cut",
        "--out",
        cut.to_str().unwrap(),
    ]);
    assert!(out.contains(&format!("full: {} steps", rows - 1)), "{out}");
    assert!(out.contains("cut: 10 steps"), "{out}");

    // A rollout whose 11th step diverged (how `tfa record --csv` and `tools/opensim_rollout.py`
    // write it: the status, every state cell empty): 11 steps, compared over the 10 with states.
    let diverged = copy_with(&a, "d.csv", 12, |header, cells| {
        let status = header.iter().position(|h| *h == "status").unwrap();
        if cells[1] == "11" {
            cells[status] = "terminated:non_finite".into();
            for cell in &mut cells[status + 1..] {
                cell.clear();
            }
        }
    });
    std::fs::copy(dir.join("a.csv.config.toml"), dir.join("d.csv.config.toml")).unwrap();
    let out = ok(&[
        "compare-rollouts",
        a.to_str().unwrap(),
        diverged.to_str().unwrap(),
        "--labels",
        "full,diverged",
        "--out",
        dir.join("diverged").to_str().unwrap(),
    ]);
    assert!(
        out.contains("diverged: 11 steps") && out.contains("terminated:non_finite"),
        "{out}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_input_is_one_line_naming_the_file() {
    let dir = scratch("compare", "bad");
    let a = record(&dir);
    let out = dir.join("out");
    let compare = |first: &Path, second: &Path| {
        fails(&[
            "compare-rollouts",
            first.to_str().unwrap(),
            second.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
    };
    // A coordinate column missing.
    let text = std::fs::read_to_string(&a).unwrap();
    let broken = text.replacen("knee_angle_r,", "knee_r,", 1);
    let b = dir.join("b.csv");
    std::fs::write(&b, broken).unwrap();
    let e = compare(&a, &b);
    assert!(
        e.contains("b.csv:1:") && e.contains("no column `knee_angle_r`"),
        "{e}"
    );
    assert_eq!(e.trim().lines().count(), 1, "{e}");
    // A bad number names its line and column.
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let header: Vec<&str> = lines[0].split(',').collect();
    let t = header.iter().position(|h| *h == "pelvis_ty").unwrap();
    let mut cells: Vec<String> = lines[3].split(',').map(str::to_string).collect();
    cells[t] = "abc".into();
    lines[3] = cells.join(",");
    std::fs::write(&b, lines.join("\n")).unwrap();
    let e = compare(&a, &b);
    assert!(
        e.contains("b.csv:4:") && e.contains("column `pelvis_ty`: `abc`"),
        "{e}"
    );
    // No config next to the first file.
    let e = compare(&b, &a);
    assert!(e.contains("b.csv.config.toml: not found"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}
