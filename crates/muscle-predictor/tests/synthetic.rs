//! Fitting, early stopping, cross-validation and predictor files on synthetic data (no simulator).

use muscle_predictor::cv::{cross_validate, cross_validated_rows, read_results};
use muscle_predictor::fit::{Problem, fit, fit_reporting, mean_mae};
use muscle_predictor::split::{Standardizer, train_test_split};
use muscle_predictor::train::train_final;
use muscle_predictor::{Arch, Dataset, DatasetHeader, Predictor, PredictorConfig};
use nn::Matrix;
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

fn temp_dir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("mp-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `n` samples of 4 inputs (with offsets and scales far from standard) and 3 smooth targets.
fn smooth_data(n: usize, seed: u64) -> Dataset {
    let mut rng = StdRng::seed_from_u64(seed);
    let mut x = Vec::with_capacity(n * 4);
    let mut y = Vec::with_capacity(n * 3);
    for _ in 0..n {
        let u: [f32; 4] = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
        x.extend([u[0] * 50.0 + 100.0, u[1] * 0.01, u[2], u[3] * 3.0]);
        y.extend([u[0] * u[1] + 0.5, (2.0 * u[2]).sin(), u[3].abs() - u[0]]);
    }
    let names = |p: &str, k: usize| (0..k).map(|i| format!("{p}{i}")).collect::<Vec<_>>();
    Dataset {
        header: DatasetHeader {
            input_names: names("x", 4),
            output_names: vec![
                "m_fiber_force_norm".into(),
                "m_fiber_length_norm".into(),
                "m_fiber_velocity_norm".into(),
            ],
            meta: String::new(),
        },
        inputs: Matrix::from_vec(n, 4, x).unwrap(),
        outputs: Matrix::from_vec(n, 3, y).unwrap(),
    }
}

fn small_config() -> PredictorConfig {
    let mut c = PredictorConfig::thesis();
    c.fit.batch_size = 32;
    c.fit.learning_rate = 3e-3;
    c.fit.patience = 5;
    c
}

#[test]
fn early_stopping_restores_the_best_epoch() {
    // Targets are noise: the network can only memorise the 24 training rows, so the validation MAE
    // rises after a few epochs and training stops `patience` epochs after its minimum.
    let mut rng = StdRng::seed_from_u64(5);
    let n = 64;
    let x: Vec<f32> = (0..n * 3).map(|_| rng.random_range(-1.0..1.0)).collect();
    let y: Vec<f32> = (0..n * 2).map(|_| rng.random_range(-1.0..1.0)).collect();
    let (x, y) = (
        Matrix::from_vec(n, 3, x).unwrap(),
        Matrix::from_vec(n, 2, y).unwrap(),
    );
    let train: Vec<usize> = (0..24).collect();
    let val: Vec<usize> = (24..n).collect();
    let standardizer = Standardizer::fit(&x, &train);
    let problem = Problem {
        inputs: &x,
        targets: &y,
        standardizer: &standardizer,
    };
    let mut config = small_config().fit;
    config.batch_size = 8;
    config.learning_rate = 1e-2;
    config.patience = 4;
    let spec = "2x64-relu".parse::<Arch>().unwrap().mlp_spec(3, 2, 0.0);
    let o = fit(&spec, problem, &train, &val, &config, 500, 3).unwrap();
    let curve = &o.validation_mae;
    assert!(curve.len() < 500, "early stopping never triggered");
    assert_eq!(curve.len(), o.best_epoch + 1 + config.patience);
    let argmin = (0..curve.len())
        .min_by(|&a, &b| curve[a].total_cmp(&curve[b]))
        .unwrap();
    assert_eq!(o.best_epoch, argmin);
    // The returned network is the best epoch's, not the last one's.
    let restored = mean_mae(&o.mlp, problem, &val);
    assert_eq!(restored, curve[o.best_epoch]);
    assert_eq!(restored, o.best_validation_mae);
    assert!(*curve.last().unwrap() > restored);
    // Same seed, same network.
    let again = fit(&spec, problem, &train, &val, &config, 500, 3).unwrap();
    assert_eq!(again.mlp, o.mlp);

    // Interrupted after 3 epochs and resumed from the checkpoint: bit-identical to the
    // uninterrupted fit (dropout and batch norm included, whose state the checkpoint must carry).
    let spec = "2x64-relu-bn-dropout"
        .parse::<Arch>()
        .unwrap()
        .mlp_spec(3, 2, 0.2);
    let whole = fit(&spec, problem, &train, &val, &config, 500, 3).unwrap();
    let dir = temp_dir("fit_resume");
    let checkpoint = dir.join("fit_checkpoint.bin");
    let rows = (&train[..], &val[..]);
    // One fit on the checkpoint file: epoch cap, seed, and the epochs it reports.
    let run = |max_epochs: usize, seed: u64, epochs: &mut Vec<usize>| {
        let on_epoch = &mut |e: &muscle_predictor::fit::EpochStats| epochs.push(e.epoch);
        let checkpoint = Some(checkpoint.as_path());
        fit_reporting(
            &spec, problem, rows, &config, max_epochs, seed, checkpoint, on_epoch,
        )
    };
    let first = run(3, 3, &mut Vec::new());
    assert_eq!(first.unwrap().train_mae.len(), 3);
    let mut resumed_epochs = Vec::new();
    let resumed = run(500, 3, &mut resumed_epochs).unwrap();
    assert_eq!(resumed_epochs.first(), Some(&3), "continues at epoch 3");
    assert_eq!(resumed.mlp, whole.mlp);
    assert_eq!(resumed.train_mae, whole.train_mae);
    assert_eq!(resumed.validation_mae, whole.validation_mae);
    assert_eq!(resumed.best_epoch, whole.best_epoch);
    // A finished fit's checkpoint reloads without training; another fit's is refused.
    let mut trained = Vec::new();
    let reloaded = run(500, 3, &mut trained).unwrap();
    assert_eq!((trained.len(), reloaded.mlp), (0, whole.mlp));
    let e = run(500, 4, &mut Vec::new()).unwrap_err();
    assert!(e.to_string().contains("another fit"), "{e}");
    // Same shapes, rows and settings but one target changed: other data, refused (issue 15 part 4).
    let mut y_other = y.clone();
    y_other.as_mut_slice()[0] += 0.5;
    let other = Problem {
        targets: &y_other,
        ..problem
    };
    let e = fit_reporting(
        &spec,
        other,
        rows,
        &config,
        500,
        3,
        Some(checkpoint.as_path()),
        &mut |_| {},
    )
    .unwrap_err();
    assert!(e.to_string().contains("another fit"), "{e}");
}

#[test]
fn cv_ranks_resumes_and_training_beats_the_mean() {
    let data = smooth_data(1500, 1);
    let dir = temp_dir("cv");
    let data_path = dir.join("data.bin");
    data.save(&data_path).unwrap();
    let data = Dataset::load(&data_path).unwrap();
    let mut config = small_config();
    config.cv.folds = 3;
    let archs: Vec<Arch> = ["1x8-tanh", "2x64-relu-bn", "1x32-relu-dropout"]
        .iter()
        .map(|s| s.parse().unwrap())
        .collect();
    let out = dir.join("cv");
    let fresh = std::sync::atomic::AtomicUsize::new(0);
    let ranked = cross_validate(&data, &config, &archs, 25, None, &out, |_, resumed| {
        if !resumed {
            fresh.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        }
    })
    .unwrap();
    assert_eq!(fresh.into_inner(), 3);
    assert_eq!(ranked.len(), 3);
    assert!(ranked.windows(2).all(|w| w[0].mean_mae <= w[1].mean_mae));
    for r in &ranked {
        assert_eq!(r.fold_mae.len(), 3);
        assert!(r.sd_mae >= 0.0 && r.mean_mae.is_finite());
    }
    // The wide network beats the 8-unit one on this smooth problem.
    assert_ne!(ranked[0].arch, "1x8-tanh");
    // Resume: nothing is refitted, the same ranking comes back (and from the stored files).
    let refit = std::sync::atomic::AtomicUsize::new(0);
    let again = cross_validate(&data, &config, &archs, 25, None, &out, |_, resumed| {
        if !resumed {
            refit.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        }
    })
    .unwrap();
    assert_eq!(refit.into_inner(), 0);
    assert_eq!(again, ranked);
    assert_eq!(read_results(&out).unwrap(), ranked);
    // Other settings on the same folder are refused (epoch cap, or a row subset).
    let e = cross_validate(&data, &config, &archs, 26, None, &out, |_, _| {}).unwrap_err();
    assert!(e.to_string().contains("other data or settings"), "{e}");
    let e = cross_validate(&data, &config, &archs, 25, Some(600), &out, |_, _| {}).unwrap_err();
    assert!(e.to_string().contains("other data or settings"), "{e}");
    // Another dataset of the same size is not silently given the stored results (issue 15 part 4).
    let other_path = dir.join("other.bin");
    smooth_data(1500, 2).save(&other_path).unwrap();
    let other = Dataset::load(&other_path).unwrap();
    assert_ne!(other.fingerprint(), data.fingerprint());
    let e = cross_validate(&other, &config, &archs, 25, None, &out, |_, _| {}).unwrap_err();
    assert!(
        e.to_string().contains("not from this dataset")
            && e.to_string().contains(&other.fingerprint()),
        "{e}"
    );
    assert!(
        ranked
            .iter()
            .all(|r| r.settings.data_fingerprint == data.fingerprint())
    );

    // `--rows`: a subset of the training part, never a test row, recorded with the result.
    let split = train_test_split(
        data.len(),
        config.split.test_fraction,
        nn::seed::derive(config.seed, &[muscle_predictor::cv::SPLIT]),
    );
    let subset = cross_validated_rows(data.len(), &config, Some(600));
    assert_eq!(subset.len(), 600);
    assert!(
        subset
            .iter()
            .all(|r| split.train.contains(r) && !split.test.contains(r))
    );
    assert_eq!(cross_validated_rows(data.len(), &config, None), split.train);
    let small = cross_validate(
        &data,
        &config,
        &archs[..1],
        25,
        Some(600),
        &dir.join("cv_rows"),
        |_, _| {},
    )
    .unwrap();
    assert_eq!(small[0].settings.cv_rows, 600);
    assert_eq!(
        ranked.iter().map(|r| r.settings.cv_rows).max(),
        Some(split.train.len())
    );

    // Final training: far better than predicting the training mean; the file round-trips exactly.
    let best = ranked[0].architecture().unwrap();
    let report = train_final(&data, &config, best, 60, None, &mut |_| {}).unwrap();
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let (model, baseline) = (mean(&report.test_mae), mean(&report.baseline_mae));
    assert!(
        model < 0.3 * baseline,
        "test MAE {model} vs mean baseline {baseline}"
    );
    let path = dir.join("predictor.bin");
    report.predictor.save(&path).unwrap();
    let loaded = Predictor::load(&path).unwrap();
    assert_eq!(loaded, report.predictor);
    let (mut a, mut b) = ([0.0f32; 3], [0.0f32; 3]);
    for r in 0..20 {
        report.predictor.predict_one(data.inputs.row(r), &mut a);
        loaded.predict_one(data.inputs.row(r), &mut b);
        assert_eq!(a, b);
    }
    // gait-env refuses a predictor trained on other columns, with a one-line error.
    let e = Predictor::load_for_env(&path).err().unwrap().to_string();
    assert!(e.contains("predictor.bin") && !e.contains('\n'), "{e}");
    // A corrupt file is a one-line error naming it.
    let mut bytes = std::fs::read(&path).unwrap();
    bytes[40] ^= 0xff;
    std::fs::write(&path, &bytes).unwrap();
    let e = Predictor::load(&path).unwrap_err().to_string();
    assert!(e.contains("predictor.bin") && !e.contains('\n'), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}
