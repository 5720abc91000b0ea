//! `tfa`: the command-line interface. Thin by design: parse flags, load configs, call the libraries,
//! write outputs. Each subcommand lives in its own file under `commands/`.
#![deny(clippy::undocumented_unsafe_blocks)]

mod build;
mod commands;
mod io;
mod motion_input;
mod policy;
mod run_env;
mod signals;
#[cfg(test)]
mod test_support;

use clap::{Parser, Subcommand};

/// tfa — transfemoral-amputee gait simulation and deep RL.
#[derive(Parser)]
#[command(version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// The subcommands (one file each under `commands/`).
#[derive(Subcommand)]
enum Command {
    /// MTU lengths and moment arms of every muscle along a motion (OpenSim MuscleAnalysis).
    Muscles(commands::muscles::MusclesArgs),
    /// A reference motion the model can follow: window, resample, plant the feet, repeat gait cycles.
    Reference(commands::reference::ReferenceArgs),
    /// Import OpenSim models (`tfa model import`) and inspect model files (`tfa model info`).
    Model(commands::model::ModelArgs),
    /// Run episodes of the thesis environment and print lengths, returns, reward terms and steps/s.
    EnvCheck(commands::env_check::EnvCheckArgs),
    /// Record episodes to MCAP (Foxglove) and optionally an OpenSim .mot and a per-step CSV.
    Record(commands::record::RecordArgs),
    /// Export a trained run's policy (networks, normaliser, observation layout, action mapping) as JSON.
    ExportPolicy(commands::export_policy::ExportPolicyArgs),
    /// Two rollouts of one policy side by side (tfa against OpenSim): lengths, returns, joint RMS, gait quality.
    CompareRollouts(commands::compare_rollouts::CompareRolloutsArgs),
    /// Train a PPO policy (defaults: the thesis configuration, configs/thesis.toml).
    Train(commands::train::TrainArgs),
    /// Forward-simulate a model from a motion frame under a controls CSV.
    Sim(commands::sim::SimArgs),
    /// Time the simulator's control step (prints control_steps_per_s=<median>).
    Bench(commands::bench::BenchArgs),
    /// Muscle-state predictor: collect data, cross-validate the grid, train (thesis §3.5).
    PredictMuscles(commands::predict_muscles::PredictMusclesArgs),
    /// Evaluate a trained run: episode returns and lengths, gait cycles, symmetry tables, figures.
    Eval(commands::eval::EvalArgs),
    /// A grid of training runs, each evaluated, with a combined table (resumable).
    Experiment(commands::experiment::ExperimentArgs),
    /// Static optimization of a motion: inverse dynamics, then muscle activations per frame (clarabel).
    StaticOpt(commands::static_opt::StaticOptArgs),
    /// Soak: many random-control episodes; fails on a non-finite value, an error, a panic or memory growth.
    Soak(commands::soak::SoakArgs),
}

fn main() {
    // Die quietly on a closed pipe (`tfa model info … | head`) like other Unix tools, instead of
    // panicking in println!. SAFETY: restoring the default disposition of one signal.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = Cli::parse();
    let result: anyhow::Result<()> = match cli.command {
        Command::Muscles(args) => commands::muscles::run(args),
        Command::Reference(args) => commands::reference::run(args),
        Command::Model(args) => commands::model::run(args),
        Command::EnvCheck(args) => commands::env_check::run(args),
        Command::Record(args) => commands::record::run(args),
        Command::ExportPolicy(args) => commands::export_policy::run(args),
        Command::CompareRollouts(args) => commands::compare_rollouts::run(args),
        Command::Train(args) => commands::train::run(args),
        Command::Sim(args) => commands::sim::run(args),
        Command::Bench(args) => commands::bench::run(args),
        Command::PredictMuscles(args) => commands::predict_muscles::run(args),
        Command::Eval(args) => commands::eval::run(args),
        Command::Experiment(args) => commands::experiment::run(args),
        Command::StaticOpt(args) => commands::static_opt::run(args),
        Command::Soak(args) => commands::soak::run(args),
    };
    if let Err(error) = result {
        eprintln!("tfa: {}", one_line(&error));
        std::process::exit(1);
    }
}

/// One line, the whole cause chain: "<what failed>: <why>: …". A cause whose text its parent's
/// message already ends with (an error that prints its source in its own message) is said once.
fn one_line(error: &anyhow::Error) -> String {
    let mut line = String::new();
    for cause in error.chain() {
        let text = cause.to_string();
        if line.ends_with(&text) {
            continue;
        }
        if !line.is_empty() {
            line.push_str(": ");
        }
        line.push_str(&text);
    }
    line
}

#[cfg(test)]
mod tests {
    use super::one_line;

    /// An error that prints its source in its own message (and also returns it as its source).
    #[derive(Debug)]
    struct Wrapping(std::io::Error);

    impl std::fmt::Display for Wrapping {
        fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            write!(f, "nope.bin: {}", self.0)
        }
    }

    impl std::error::Error for Wrapping {
        fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
            Some(&self.0)
        }
    }

    #[test]
    fn a_cause_its_parent_already_printed_is_said_once() {
        let io = std::io::Error::new(std::io::ErrorKind::NotFound, "no such file");
        let error = anyhow::Error::new(Wrapping(io)).context("loading the muscle predictor");
        assert_eq!(
            one_line(&error),
            "loading the muscle predictor: nope.bin: no such file"
        );
        let plain = anyhow::anyhow!("line 3: bad cell").context("reading data.csv");
        assert_eq!(one_line(&plain), "reading data.csv: line 3: bad cell");
    }
}
