//! Cost of one muscle prediction (issue 6: ≤ 20 µs for one observation, single thread), so the
//! `augmented` environment step stays cheap.
//!
//! `predict/<arch>`: `MusclePredictor::predict` of a 46 → 45 predictor (input standardisation +
//! eval-mode forward pass of one row) with initialised, untrained weights — the cost does not depend
//! on the weight values. The architectures span the thesis grid (Table 3.4): the smallest, a middle
//! one with batch norm, and the largest. Run: `cargo bench -p muscle-predictor --bench predictor`.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use gait_env::{MusclePredictor, N_MUSCLE_VALUES, N_REDUCED};
use muscle_predictor::split::Standardizer;
use muscle_predictor::{Arch, Predictor};

fn predictor(spec: &str) -> Predictor {
    let arch: Arch = spec.parse().expect("valid spec");
    let mlp =
        nn::Mlp::new(&arch.mlp_spec(N_REDUCED, N_MUSCLE_VALUES, 0.2), 1).expect("valid network");
    let standardizer = Standardizer {
        mean: vec![0.1; N_REDUCED],
        std: vec![2.0; N_REDUCED],
    };
    let names = |p: &str, n: usize| (0..n).map(|i| format!("{p}{i}")).collect::<Vec<_>>();
    Predictor::new(
        arch,
        mlp,
        standardizer,
        names("in", N_REDUCED),
        names("out", N_MUSCLE_VALUES),
    )
    .expect("consistent predictor")
}

fn bench(c: &mut Criterion) {
    let input: Vec<f32> = (0..N_REDUCED).map(|i| (i as f32 * 0.37).sin()).collect();
    let mut out = vec![0.0f32; N_MUSCLE_VALUES];
    for spec in [
        "1x64-relu",
        "2x256-relu-bn-dropout",
        "3x256-tanh-bn-dropout",
        "2x512-relu-bn",
        "3x512-relu",
        "3x512-tanh-bn-dropout",
    ] {
        let p = predictor(spec);
        c.bench_function(&format!("predict/{spec}"), |b| {
            b.iter(|| {
                p.predict(black_box(&input), &mut out);
                black_box(&out);
            })
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
