//! `tfa export-policy`: the exported JSON, read by an independent reader (plain f64 forward pass
//! with an exact tanh, written here from the format in `docs/policy_export.md`, not through tfa's
//! types), gives the actions `ppo::inference` gives and the controls `tfa record` applied, on the
//! observations of recorded episodes; bad input is a one-line error.

use std::path::{Path, PathBuf};

use serde_json::Value;
use sha2::{Digest, Sha256};

mod common;
use common::{ok, repo, tfa};

fn scratch(name: &str) -> PathBuf {
    common::scratch("export-cli", name)
}

/// The one-line error of a failing command.
fn fails(args: &[&str]) -> String {
    let out = tfa(args);
    assert!(!out.status.success(), "tfa {args:?} succeeded");
    let err = String::from_utf8_lossy(&out.stderr).trim().to_string();
    assert_eq!(err.lines().count(), 1, "{err}");
    err
}

/// A small `tfa train` (2 workers × 32 steps, 16 hidden units, `iterations`) into `run`, with
/// `extra` flags.
fn train_small(run: &str, iterations: &str, extra: &[&str]) {
    let mut args = vec!["train"];
    args.extend_from_slice(extra);
    args.extend_from_slice(&[
        "--workers",
        "2",
        "--steps",
        "32",
        "--minibatch",
        "32",
        "--hidden",
        "16",
        "--iterations",
        iterations,
        "--out",
        run,
    ]);
    ok(&args);
}

/// The reader: normaliser, layers, categorical head, straight from the JSON.
struct Reader {
    mean: Vec<f64>,
    var: Vec<f64>,
    epsilon: f64,
    clip: f64,
    layers: Vec<Value>,
    categories: usize,
    /// Per actuator: (low, high, category values).
    actuators: Vec<(f64, f64, Vec<f64>)>,
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect()
}

impl Reader {
    fn new(doc: &Value) -> Reader {
        let norm = &doc["agent"]["normalizer"];
        assert_eq!(norm["normalize"], Value::Bool(true));
        Reader {
            mean: floats(&norm["mean"]),
            var: floats(&norm["var"]),
            epsilon: norm["epsilon"].as_f64().unwrap(),
            clip: norm["clip"].as_f64().unwrap(),
            layers: doc["agent"]["policy"]["layers"].as_array().unwrap().clone(),
            categories: doc["action"]["categories"].as_u64().unwrap() as usize,
            actuators: doc["action"]["actuators"]
                .as_array()
                .unwrap()
                .iter()
                .map(|a| {
                    (
                        a["low"].as_f64().unwrap(),
                        a["high"].as_f64().unwrap(),
                        floats(&a["values"]),
                    )
                })
                .collect(),
        }
    }

    /// (applied controls, smallest best-to-runner-up logit gap).
    fn act(&self, obs: &[f64]) -> (Vec<f64>, f64) {
        let mut x: Vec<f64> = obs
            .iter()
            .enumerate()
            .map(|(i, v)| {
                let z = ((v - self.mean[i]) / (self.var[i] + self.epsilon).sqrt())
                    .clamp(-self.clip, self.clip);
                f64::from(z as f32)
            })
            .collect();
        for layer in &self.layers {
            x = match layer["kind"].as_str().unwrap() {
                "linear" => {
                    let bias = floats(&layer["bias"]);
                    layer["weight"]
                        .as_array()
                        .unwrap()
                        .iter()
                        .zip(bias)
                        .map(|(row, b)| {
                            b + floats(row).iter().zip(&x).map(|(w, v)| w * v).sum::<f64>()
                        })
                        .collect()
                }
                "tanh" => x.iter().map(|v| v.tanh()).collect(),
                "relu" => x.iter().map(|v| v.max(0.0)).collect(),
                other => panic!("layer kind {other}"),
            };
        }
        let k = self.categories;
        let mut gap = f64::INFINITY;
        let controls = self
            .actuators
            .iter()
            .enumerate()
            .map(|(j, (low, high, values))| {
                let z = &x[j * k..(j + 1) * k];
                let best = (0..k).fold(0, |b, c| if z[c] > z[b] { c } else { b });
                for c in (0..k).filter(|&c| c != best) {
                    gap = gap.min(z[best] - z[c]);
                }
                // The environment takes f32 actions; the simulator clamps them to the range.
                f64::from(values[best] as f32).clamp(*low, *high)
            })
            .collect();
        (controls, gap)
    }
}

fn sha256(path: &Path) -> String {
    Sha256::digest(std::fs::read(path).unwrap())
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

#[test]
fn exported_policy_acts_like_ppo_inference_and_bad_input_is_one_line() {
    let dir = scratch("roundtrip");
    let run = dir.join("run");
    let r = run.to_str().unwrap();
    train_small(r, "2", &[]);
    let json = dir.join("policy.json");
    let j = json.to_str().unwrap();
    ok(&["export-policy", "--run", r, "--out", j]);
    assert!(dir.join("policy.json.config.toml").is_file());
    let csv = dir.join("ep.csv");
    let mcap = dir.join("ep.mcap");
    ok(&[
        "record",
        "--policy",
        r,
        "--deterministic",
        "--episodes",
        "3",
        "--seed",
        "4",
        "--out",
        mcap.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
    ]);

    let doc: Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(doc["format"], "tfa-policy");
    assert_eq!(doc["version"], 1);
    assert_eq!(doc["run"]["iteration"], 2);
    assert_eq!(doc["observation"]["layout"], "complete");
    let entries = doc["observation"]["entries"].as_array().unwrap();
    let names = gait_env::observation::obs_names();
    assert_eq!(entries.len(), 91);
    for (e, (name, unit)) in entries.iter().zip(&names) {
        assert_eq!(
            (e["name"].as_str(), e["unit"].as_str()),
            (Some(name.as_str()), Some(*unit))
        );
    }
    assert_eq!(entries[12]["name"], "grf_r_x");
    assert_eq!(entries[90]["name"], "iliopsoas_l_fiber_velocity");
    let checkpoint = &doc["run"]["checkpoint"];
    assert_eq!(
        checkpoint["sha256"].as_str().unwrap(),
        sha256(&run.join("checkpoint.bin"))
    );
    for file in doc["environment"]["model"]
        .as_array()
        .unwrap()
        .iter()
        .chain([
            &doc["environment"]["imitation"],
            &doc["environment"]["opensim_model"],
        ])
    {
        let path = repo().join(file["path"].as_str().unwrap());
        assert_eq!(file["sha256"].as_str().unwrap(), sha256(&path), "{path:?}");
    }
    let value = doc["agent"]["value"]["layers"].as_array().unwrap();
    assert_eq!(value.last().unwrap()["bias"].as_array().unwrap().len(), 1);

    // The recorded episodes: the observation at row k produced the controls of row k + 1.
    let reader = Reader::new(&doc);
    let space = ppo::ActionSpace::new(
        &reader
            .actuators
            .iter()
            .map(|(l, h, _)| (*l, *h))
            .collect::<Vec<_>>(),
    )
    .unwrap();
    let mut inference =
        ppo::inference::InferencePolicy::load(&run.join("checkpoint.bin"), space).unwrap();
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let obs_cols: Vec<usize> = names
        .iter()
        .map(|(n, _)| col(&format!("obs_{n}")))
        .collect();
    let control_cols: Vec<usize> = doc["action"]["actuators"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| col(&format!("{}_control", a["name"].as_str().unwrap())))
        .collect();
    let (mut checked, mut ties) = (0, 0);
    let mut theirs = vec![0.0; control_cols.len()];
    for pair in rows.windows(2) {
        let (now, next) = (&pair[0], &pair[1]);
        if next[col("step")] == "0" {
            continue;
        }
        // The CSV holds the f32 observation's shortest decimal: read it as f32, then widen.
        let obs: Vec<f64> = obs_cols
            .iter()
            .map(|&c| f64::from(now[c].parse::<f32>().unwrap()))
            .collect();
        let applied: Vec<f64> = control_cols
            .iter()
            .map(|&c| next[c].parse().unwrap())
            .collect();
        inference.act(&obs, None, &mut theirs);
        let tfa_applied: Vec<f64> = theirs
            .iter()
            .zip(&reader.actuators)
            .map(|(a, (l, h, _))| f64::from(*a as f32).clamp(*l, *h))
            .collect();
        assert_eq!(tfa_applied, applied, "ppo::inference vs the recording");
        let (ours, gap) = reader.act(&obs);
        // tfa's tanh is within 1e-6 of the exact one: a closer runner-up may flip.
        if gap < 1e-5 {
            ties += 1;
            continue;
        }
        assert_eq!(ours, applied, "reader vs the recording (gap {gap:e})");
        checked += 1;
    }
    eprintln!(
        "{checked} recorded steps: the reader's controls are the recorded ones; {ties} near-ties"
    );
    assert!(
        checked >= 50 && ties * 20 <= checked,
        "{checked} checked, {ties} ties"
    );

    // Bad input: one line naming what is wrong.
    let empty = dir.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let e = fails(&[
        "export-policy",
        "--run",
        empty.to_str().unwrap(),
        "--out",
        j,
    ]);
    assert!(e.contains("no checkpoint"), "{e}");
    let broken = dir.join("broken");
    std::fs::create_dir_all(&broken).unwrap();
    std::fs::copy(run.join("config.toml"), broken.join("config.toml")).unwrap();
    std::fs::write(broken.join("checkpoint.bin"), b"not a checkpoint").unwrap();
    let e = fails(&[
        "export-policy",
        "--run",
        broken.to_str().unwrap(),
        "--out",
        j,
    ]);
    assert!(e.contains("checkpoint.bin"), "{e}");
    let e = fails(&["export-policy", "--run", r, "--out", "policy.txt"]);
    assert!(e.contains("expected a .json file"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A policy trained with the gait-phase input (the walking environment) exports φ of every imitation
/// frame, and (sin 2πφ, cos 2πφ) of each recorded state's frame, rounded to f32, are the last two
/// observation values `tfa record` logged — what `tools/opensim_rollout.py` appends to OpenSim's
/// observation.
#[test]
fn phase_policy_exports_the_phase_of_every_frame() {
    let dir = scratch("phase");
    let run = dir.join("run");
    let r = run.to_str().unwrap();
    train_small(r, "1", &["--env-config", "configs/walk_env.toml"]);
    let json = dir.join("policy.json");
    ok(&["export-policy", "--run", r, "--out", json.to_str().unwrap()]);
    let doc: Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let entries = doc["observation"]["entries"].as_array().unwrap();
    let last: Vec<&str> = entries[entries.len() - 2..]
        .iter()
        .map(|e| e["name"].as_str().unwrap())
        .collect();
    assert_eq!(last, gait_env::PHASE_NAMES.map(|(name, _)| name));
    let phase = floats(&doc["observation"]["gait_phase"]);
    let frames = std::fs::read_to_string(repo().join("data/AB06-walk.csv"))
        .unwrap()
        .lines()
        .count()
        - 1;
    assert_eq!(phase.len(), frames);
    assert!(phase.iter().all(|p| (0.0..1.0).contains(p)));

    let csv = dir.join("ep.csv");
    ok(&[
        "record",
        "--policy",
        r,
        "--deterministic",
        "--episodes",
        "1",
        "--out",
        dir.join("ep.mcap").to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
    ]);
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (frame, sin, cos) = (
        col("frame"),
        col("obs_gait_phase_sin"),
        col("obs_gait_phase_cos"),
    );
    let mut rows = 0;
    for line in lines {
        let row: Vec<&str> = line.split(',').collect();
        let f: usize = row[frame].parse().unwrap();
        let angle = std::f64::consts::TAU * phase[f];
        assert_eq!(
            row[sin].parse::<f32>().unwrap(),
            angle.sin() as f32,
            "frame {f}"
        );
        assert_eq!(
            row[cos].parse::<f32>().unwrap(),
            angle.cos() as f32,
            "frame {f}"
        );
        rows += 1;
    }
    assert!(rows > 5, "{rows} rows");
}

/// An augmented policy's export carries the served muscle predictor: its layers, applied by this
/// independent reader (f32, `nn::fast_tanh` as documented) to the 46 reduced values tfa recorded,
/// give the 45 predicted values tfa put in the observation, and its file checksum is the
/// predictor's.
#[test]
fn augmented_export_carries_the_predictor_as_served() {
    let dir = scratch("augmented");
    let run = dir.join("run");
    let r = run.to_str().unwrap();
    train_small(r, "1", &["--obs", "augmented"]);
    let json = dir.join("policy.json");
    ok(&["export-policy", "--run", r, "--out", json.to_str().unwrap()]);
    let csv = dir.join("ep.csv");
    ok(&[
        "record",
        "--policy",
        r,
        "--deterministic",
        "--out",
        dir.join("ep.mcap").to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
    ]);
    let doc: Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(doc["observation"]["layout"], "augmented");
    let predictor = &doc["predictor"];
    let file = repo().join(predictor["file"]["path"].as_str().unwrap());
    assert_eq!(predictor["file"]["sha256"].as_str().unwrap(), sha256(&file));
    let entries: Vec<String> = doc["observation"]["entries"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["name"].as_str().unwrap().to_string())
        .collect();
    let inputs: Vec<&str> = predictor["input_names"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    assert_eq!(inputs.len(), 46);
    assert_eq!(
        inputs,
        entries[..46].iter().map(String::as_str).collect::<Vec<_>>()
    );
    let layers: Vec<(Vec<Vec<f32>>, Vec<f32>, String)> = predictor["layers"]
        .as_array()
        .unwrap()
        .iter()
        .map(|l| {
            let f = |v: &Value| v.as_f64().unwrap() as f32;
            (
                l["weight"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|row| row.as_array().unwrap().iter().map(f).collect())
                    .collect(),
                l["bias"].as_array().unwrap().iter().map(f).collect(),
                l["activation"].as_str().unwrap().to_string(),
            )
        })
        .collect();
    let forward = |x: &[f32]| -> Vec<f32> {
        let mut x = x.to_vec();
        for (w, b, act) in &layers {
            x = w
                .iter()
                .zip(b)
                .map(|(row, b)| {
                    let y = b + row.iter().zip(&x).map(|(w, x)| w * x).sum::<f32>();
                    match act.as_str() {
                        "tanh" => nn::fast_tanh(y),
                        "relu" => y.max(0.0),
                        _ => y,
                    }
                })
                .collect();
        }
        x
    };
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let cols: Vec<usize> = entries
        .iter()
        .map(|n| {
            header
                .iter()
                .position(|h| *h == format!("obs_{n}"))
                .unwrap()
        })
        .collect();
    let mut checked = 0;
    for line in lines {
        let cells: Vec<&str> = line.split(',').collect();
        let obs: Vec<f32> = cols.iter().map(|&c| cells[c].parse().unwrap()).collect();
        let predicted = forward(&obs[..46]);
        for (k, (ours, tfa)) in predicted.iter().zip(&obs[46..91]).enumerate() {
            assert!(
                (ours - tfa).abs() <= 1e-5 * (1.0 + tfa.abs()),
                "{}: reader {ours}, tfa {tfa}",
                entries[46 + k]
            );
        }
        checked += 1;
    }
    assert!(checked > 10, "{checked} rows");
    std::fs::remove_dir_all(&dir).unwrap();
}
