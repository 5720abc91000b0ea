//! Collection on the thesis model: resumed collection equals an uninterrupted one, and a predictor
//! trained on a small collected dataset is far better than predicting the mean, works as gait-env's
//! `MusclePredictor` for `--obs augmented`, and round-trips through its file.

use std::path::{Path, PathBuf};

use gait_env::{EnvConfig, EnvSpec, GaitEnv, ObsLayout};
use muscle_predictor::collect::{CollectMeta, collect};
use muscle_predictor::train::{
    mean_baseline_mae, overall, per_muscle, served_column_mae, train_final,
};
use muscle_predictor::{Arch, Dataset, Predictor, PredictorConfig};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// `configs/env.toml` with repository-relative paths made absolute and the collection overrides.
fn env_config() -> EnvConfig {
    let mut c = EnvConfig::from_file(&root().join("configs/env.toml")).unwrap();
    c.model = root().join(&c.model);
    c.imitation = root().join(&c.imitation);
    c.obs = ObsLayout::Reduced;
    c.episode.random_start = true;
    c
}

fn config() -> PredictorConfig {
    let mut c = PredictorConfig::thesis();
    c.collect.num_envs = 4;
    c.collect.chunk_steps = 100;
    c.fit.batch_size = 64;
    c.fit.patience = 10;
    c
}

#[test]
fn collect_resume_train_and_augment() {
    let dir = std::env::temp_dir().join(format!("mp-collect-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let (whole, parts) = (dir.join("whole.bin"), dir.join("parts.bin"));
    let config = config();

    // 1000 rows = 2 full chunks of 400 + a partial one, in one go and interrupted after the first chunk.
    let s = collect(&config, env_config(), &whole, 1000, false, Some(2), |_| {}).unwrap();
    assert_eq!((s.rows_before, s.rows), (0, 1000));
    collect(&config, env_config(), &parts, 400, false, Some(2), |_| {}).unwrap();
    assert!(collect(&config, env_config(), &parts, 1000, false, Some(2), |_| {}).is_err());
    let s = collect(&config, env_config(), &parts, 1000, true, Some(1), |_| {}).unwrap();
    assert_eq!((s.rows_before, s.rows), (400, 1000));
    let (a, b) = (
        std::fs::read(&whole).unwrap(),
        std::fs::read(&parts).unwrap(),
    );
    assert!(
        a == b,
        "resumed collection differs from the uninterrupted one"
    );
    let mut other = config.clone();
    other.seed += 1;
    let e = collect(&other, env_config(), &parts, 2000, true, Some(1), |_| {}).unwrap_err();
    assert!(e.to_string().contains("another seed"), "{e}");

    // A larger dataset for training.
    let data_path = dir.join("train.bin");
    collect(&config, env_config(), &data_path, 6000, false, None, |_| {}).unwrap();
    let data = Dataset::load(&data_path).unwrap();
    assert_eq!(
        (data.len(), data.inputs.cols(), data.outputs.cols()),
        (6000, 46, 45)
    );
    let meta = CollectMeta::parse(&data.header.meta, &data_path).unwrap();
    assert_eq!(meta.velocity_scale_m_per_s.len(), 15);
    assert!(meta.velocity_scale_m_per_s.iter().all(|&v| v > 0.0));

    let arch: Arch = "2x128-relu".parse().unwrap();
    let report = train_final(&data, &config, arch, 40, None, &mut |_| {}).unwrap();
    let names = &data.header.output_names;
    let model = per_muscle(names, &report.test_mae, None).unwrap();
    let base = per_muscle(names, &report.baseline_mae, None).unwrap();
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let (m, b) = (mean(&report.test_mae), mean(&report.baseline_mae));
    eprintln!("test MAE {m:.4}, predict-the-mean {b:.4}");
    assert!(m < 0.5 * b, "test MAE {m} vs predict-the-mean {b}");
    let force = |v: &[muscle_predictor::train::MuscleMae]| {
        mean(&v.iter().map(|x| x.force).collect::<Vec<_>>())
    };
    assert!(
        force(&model) < 0.6 * force(&base),
        "force MAE {} vs {}",
        force(&model),
        force(&base)
    );

    // The saved file round-trips and drives gait-env's augmented observation.
    let path = dir.join("predictor.bin");
    report.predictor.save(&path).unwrap();
    assert_eq!(Predictor::load(&path).unwrap(), report.predictor);
    let predictor = Predictor::load_for_env(&path).unwrap();
    let mut c = env_config();
    c.obs = ObsLayout::Augmented;
    let spec = EnvSpec::load(c, Some(predictor)).unwrap();
    let mut env = GaitEnv::new(spec, 3);
    let obs = env.reset().unwrap().to_vec();
    let mut direct = [0.0f32; 45];
    report.predictor.predict_one(&obs[..46], &mut direct);
    assert_eq!(&obs[46..], &direct[..]);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The committed predictor (`models/predictor/`, trained on 2 M rows by the commands in
/// `docs/muscle_predictor.md`) still fits the environment: on fresh rows of another seed it loads for
/// `--obs augmented` and stays near its recorded test MAE (force 0.064, length 0.005, velocity 0.018).
#[test]
fn committed_predictor_fits_the_environment() {
    let dir = std::env::temp_dir().join(format!("mp-committed-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let path = root().join("models/predictor/tfa_amputee_3x512_tanh.bin");
    Predictor::load_for_env(&path).unwrap();
    let predictor = Predictor::load(&path).unwrap();
    let mut config = config();
    config.seed = 977;
    let data_path = dir.join("fresh.bin");
    collect(&config, env_config(), &data_path, 2000, false, None, |_| {}).unwrap();
    let data = Dataset::load(&data_path).unwrap();
    assert_eq!(predictor.output_names(), &data.header.output_names[..]);
    let rows: Vec<usize> = (0..data.len()).collect();
    let served = served_column_mae(&predictor, &data, &rows);
    let baseline = mean_baseline_mae(&data, &rows, &rows);
    let names = &data.header.output_names;
    let (model, base) = (
        per_muscle(names, &served, None).unwrap(),
        per_muscle(names, &baseline, None).unwrap(),
    );
    let (f, l, v, _) = overall(&model);
    let (bf, bl, bv, _) = overall(&base);
    eprintln!(
        "committed predictor: force {f:.4} length {l:.4} velocity {v:.4} (mean: {bf:.4} {bl:.4} {bv:.4})"
    );
    assert!(
        f < 0.1 && l < 0.015 && v < 0.03,
        "force {f}, length {l}, velocity {v}"
    );
    assert!(f < 0.7 * bf && l < 0.2 * bl && v < 0.5 * bv);
    std::fs::remove_dir_all(&dir).unwrap();
}
