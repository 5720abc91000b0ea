//! Stale or corrupt predictor data is detected (issue 15, part 4): `predict-muscles train` (and `cv`)
//! rerun in the same `--out` with another dataset of the same size is refused before anything there
//! is replaced, and a dataset with a flipped byte is refused.

use std::path::{Path, PathBuf};

use muscle_predictor::{Dataset, DatasetHeader};
use nn::Matrix;

mod common;
use common::{stderr, tfa};

/// `n` rows of 2 inputs and one muscle's 3 outputs, from a simple deterministic formula; `shift`
/// changes every value (another dataset of the same size).
fn dataset(n: usize, shift: f32) -> Dataset {
    let x: Vec<f32> = (0..n * 2)
        .map(|i| (i as f32 * 0.37 + shift).sin())
        .collect();
    let y: Vec<f32> = (0..n * 3)
        .map(|i| (i as f32 * 0.11 + shift).cos())
        .collect();
    Dataset {
        header: DatasetHeader {
            input_names: vec!["a".into(), "b".into()],
            output_names: ["force_norm", "length_norm", "velocity_norm"]
                .iter()
                .map(|s| format!("m_fiber_{s}"))
                .collect(),
            meta: String::new(),
        },
        inputs: Matrix::from_vec(n, 2, x).unwrap(),
        outputs: Matrix::from_vec(n, 3, y).unwrap(),
    }
}

#[test]
fn train_in_the_same_out_with_other_data_is_refused_and_a_flipped_byte_is_found() {
    let dir = std::env::temp_dir().join(format!("tfa-pm-data-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let (a, b) = (dir.join("a.bin"), dir.join("b.bin"));
    dataset(200, 0.0).save(&a).unwrap();
    dataset(200, 0.5).save(&b).unwrap();
    let out = dir.join("final");
    let train = |data: &Path| {
        tfa(&[
            "predict-muscles",
            "train",
            "--data",
            data.to_str().unwrap(),
            "--arch",
            "1x8-tanh",
            "--max-epochs",
            "2",
            "--threads",
            "1",
            "--out",
            out.to_str().unwrap(),
        ])
    };
    let o = train(&a);
    assert!(o.status.success(), "{}", stderr(&o));
    let config = std::fs::read_to_string(out.join("config.toml")).unwrap();
    let fingerprint = Dataset::load(&a).unwrap().fingerprint();
    assert!(config.contains(&fingerprint), "{config}");
    let before: Vec<(PathBuf, Vec<u8>)> = ["config.toml", "test_mae.csv", "predictor.bin"]
        .iter()
        .map(|f| (out.join(f), std::fs::read(out.join(f)).unwrap()))
        .collect();
    let o = train(&b);
    assert!(!o.status.success(), "reused the results of another dataset");
    let err = stderr(&o);
    assert!(
        err.contains(&fingerprint)
            && err.contains("another --out")
            && err.trim().lines().count() == 1,
        "{err}"
    );
    for (path, bytes) in &before {
        assert_eq!(
            &std::fs::read(path).unwrap(),
            bytes,
            "{} changed",
            path.display()
        );
    }
    // `test`: the saved predictor on another dataset (every row a test row), and a dataset whose
    // columns are not the predictor's refused in one line naming the column.
    let tested = dir.join("test");
    let run_test = |data: &Path| {
        tfa(&[
            "predict-muscles",
            "test",
            "--predictor",
            out.join("predictor.bin").to_str().unwrap(),
            "--data",
            data.to_str().unwrap(),
            "--out",
            tested.to_str().unwrap(),
        ])
    };
    let o = run_test(&b);
    assert!(o.status.success(), "{}", stderr(&o));
    let md = std::fs::read_to_string(tested.join("test_mae.md")).unwrap();
    assert!(
        md.contains("| overall |") && md.contains("| baseline (mean of these rows) |"),
        "{md}"
    );
    assert!(
        std::fs::read_to_string(tested.join("config.toml"))
            .unwrap()
            .contains("rows = 200")
    );
    let mut renamed = dataset(50, 0.5);
    renamed.header.input_names[1] = "c".into();
    let c = dir.join("c.bin");
    renamed.save(&c).unwrap();
    let o = run_test(&c);
    assert!(!o.status.success());
    let err = stderr(&o);
    assert!(
        err.contains("c.bin: input column 2 is \"c\"")
            && err.contains("has \"b\" there")
            && err.trim().lines().count() == 1,
        "{err}"
    );

    // One flipped byte in the rows (the last value's sign) is found before any work.
    let mut bytes = std::fs::read(&a).unwrap();
    *bytes.last_mut().unwrap() ^= 0x80;
    std::fs::write(&a, &bytes).unwrap();
    let o = train(&a);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("content checksum"), "{}", stderr(&o));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `train --arch best` refuses a CV made with another seed: that seed's test rows differ, and the
/// CV has seen most of this run's.
#[test]
fn train_refuses_a_cv_of_another_seed() {
    let dir = std::env::temp_dir().join(format!("tfa-pm-cv-seed-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let data = dir.join("d.bin");
    dataset(2500, 0.0).save(&data).unwrap();
    let cv = dir.join("cv");
    let o = tfa(&[
        "predict-muscles",
        "cv",
        "--data",
        data.to_str().unwrap(),
        "--quick",
        "--folds",
        "2",
        "--max-epochs",
        "1",
        "--threads",
        "1",
        "--out",
        cv.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let train = |seed: &str| {
        tfa(&[
            "predict-muscles",
            "train",
            "--data",
            data.to_str().unwrap(),
            "--cv-dir",
            cv.to_str().unwrap(),
            "--max-epochs",
            "1",
            "--threads",
            "1",
            "--seed",
            seed,
            "--out",
            dir.join(format!("final-{seed}")).to_str().unwrap(),
        ])
    };
    let o = train("5");
    assert!(!o.status.success());
    let err = stderr(&o);
    assert!(
        err.contains("cross-validated with seed 1 and test share 0.1, but this run has seed 5")
            && err.trim().lines().count() == 1,
        "{err}"
    );
    let o = train("1");
    assert!(o.status.success(), "{}", stderr(&o));
    std::fs::remove_dir_all(&dir).unwrap();
}
