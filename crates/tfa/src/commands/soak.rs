//! `tfa soak`: many episodes of the environment under random controls ([`gait_env::soak`]), with the
//! process's resident memory (`/proc/self/statm`, Linux) sampled every `--every` episodes. Passes when
//! no observation, reward or simulated state was non-finite, no error or panic happened, and the
//! resident memory at the end is within `--rss-tolerance` (5 %) of that after the first 100 episodes
//! (issue 15, part 11). `--out` writes the samples as CSV, with the resolved settings in
//! `<out>.config.toml`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Context as _;
use gait_env::ObsLayout;
use gait_env::soak::{SoakReport, soak};
use serde::Serialize;

use super::env_check::load_spec;
use crate::io::config_path_for;

/// Episodes after which the reference resident memory is taken (issue 15: "after the first 100").
const REFERENCE_EPISODES: u64 = 100;

/// Flags of `tfa soak`.
#[derive(clap::Args, Debug)]
pub struct SoakArgs {
    /// Episodes to run, 1 to 10 000 000 (the soak: 10 000).
    #[arg(long, default_value_t = 10_000, value_parser = clap::value_parser!(u64).range(1..=10_000_000))]
    pub episodes: u64,
    /// Environment config (TOML, every field given).
    #[arg(long, default_value = "configs/env.toml")]
    pub config: PathBuf,
    /// Override the config's observation layout (complete, reduced, augmented).
    #[arg(long)]
    pub obs: Option<ObsLayout>,
    /// Muscle-predictor file for --obs augmented.
    #[arg(long)]
    pub predictor: Option<PathBuf>,
    /// Seed of the environment (start frames) and of the random controls.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Sample memory and print a progress line every this many episodes, 1 to 1 000 000.
    #[arg(long, default_value_t = 100, value_parser = clap::value_parser!(u64).range(1..=1_000_000))]
    pub every: u64,
    /// Largest allowed growth of resident memory from episode 100 to the end (fraction).
    #[arg(long, default_value_t = 0.05)]
    pub rss_tolerance: f64,
    /// Optional CSV of the samples (episode, steps, resident KiB, counts).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Resident set size of this process in KiB: `/proc/self/statm`'s second field (pages) times the
/// page size, which `statm` does not give; it is the ratio to `/proc/self/status`'s `VmRSS` (KiB),
/// read once.
struct Resident {
    page_kib: u64,
}

impl Resident {
    fn new() -> anyhow::Result<Resident> {
        let status = std::fs::read_to_string("/proc/self/status")
            .context("/proc/self/status: cannot read (tfa soak measures memory on Linux only)")?;
        let vm_rss_kib: u64 = status
            .lines()
            .find_map(|l| l.strip_prefix("VmRSS:"))
            .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
            .context("/proc/self/status: no `VmRSS: <n> kB` line")?;
        let pages = resident_pages()?;
        anyhow::ensure!(pages > 0, "/proc/self/statm: zero resident pages");
        // Page sizes are powers of two ≥ 4 KiB; rounding absorbs the pages touched between the reads.
        let page_kib = (vm_rss_kib as f64 / pages as f64).round().max(1.0) as u64;
        Ok(Resident {
            page_kib: page_kib.next_power_of_two(),
        })
    }

    fn kib(&self) -> anyhow::Result<u64> {
        Ok(resident_pages()? * self.page_kib)
    }
}

/// `/proc/self/statm` field 2: resident pages.
fn resident_pages() -> anyhow::Result<u64> {
    let statm = std::fs::read_to_string("/proc/self/statm").context("/proc/self/statm")?;
    statm
        .split_whitespace()
        .nth(1)
        .and_then(|v| v.parse().ok())
        .context("/proc/self/statm: expected `size resident …` page counts")
}

/// One memory sample.
struct Sample {
    episode: u64,
    steps: u64,
    rss_kib: u64,
    seconds: f64,
}

#[derive(Serialize)]
struct Resolved<'a> {
    command: &'static str,
    episodes: u64,
    seed: u64,
    every: u64,
    rss_tolerance: f64,
    env: &'a str,
}

/// Runs `tfa soak`.
pub fn run(args: SoakArgs) -> anyhow::Result<()> {
    anyhow::ensure!(
        args.rss_tolerance.is_finite() && args.rss_tolerance >= 0.0,
        "--rss-tolerance {}: expected a non-negative fraction, e.g. 0.05",
        args.rss_tolerance
    );
    let spec = load_spec(&args.config, args.obs, args.predictor.as_deref())
        .with_context(|| format!("soak ({})", args.config.display()))?;
    let resident = Resident::new()?;
    let started = Instant::now();
    let mut samples: Vec<Sample> = Vec::new();
    let mut sample_error = None;
    let report = soak(spec.clone(), args.episodes, args.seed, |episode, r| {
        let done = episode + 1;
        if done % args.every != 0 && done != REFERENCE_EPISODES && done != args.episodes {
            return;
        }
        match resident.kib() {
            Ok(rss_kib) => {
                let seconds = started.elapsed().as_secs_f64();
                eprintln!(
                    "soak: episode {done}/{}: {} steps ({:.0}/s), resident {:.1} MiB, non-finite {}, errors {}, panics {}",
                    args.episodes,
                    r.steps,
                    r.steps as f64 / seconds.max(1e-9),
                    rss_kib as f64 / 1024.0,
                    r.non_finite_states + r.non_finite_values,
                    r.errors,
                    r.panics
                );
                samples.push(Sample {
                    episode: done,
                    steps: r.steps,
                    rss_kib,
                    seconds,
                });
            }
            Err(e) => {
                sample_error.get_or_insert(e);
            }
        }
    });
    if let Some(e) = sample_error {
        return Err(e);
    }
    if let Some(out) = &args.out {
        write_outputs(out, &samples, &report, &args, &spec.config().to_toml())?;
    }
    judge(&report, &samples, &args)
}

/// Prints the figures and fails unless the run passed.
fn judge(report: &SoakReport, samples: &[Sample], args: &SoakArgs) -> anyhow::Result<()> {
    let last = samples.last().context("no memory sample was taken")?;
    let reference = samples.iter().find(|s| s.episode == REFERENCE_EPISODES);
    println!(
        "soak: {} episodes, {} steps in {:.1} s ({:.0} steps/s): {} falls, {} truncated, {} non-finite states, {} with non-finite values, {} errors, {} panics",
        report.episodes,
        report.steps,
        last.seconds,
        report.steps as f64 / last.seconds.max(1e-9),
        report.falls,
        report.truncations,
        report.non_finite_states,
        report.non_finite_values,
        report.errors,
        report.panics
    );
    let growth = reference.map(|r| (last.rss_kib as f64 - r.rss_kib as f64) / r.rss_kib as f64);
    match (reference, growth) {
        (Some(r), Some(g)) => println!(
            "resident memory: {:.1} MiB after {REFERENCE_EPISODES} episodes, {:.1} MiB after {} ({:+.2} %, tolerance {:.1} %)",
            r.rss_kib as f64 / 1024.0,
            last.rss_kib as f64 / 1024.0,
            last.episode,
            g * 100.0,
            args.rss_tolerance * 100.0
        ),
        _ => println!(
            "resident memory: {:.1} MiB after {} episodes (fewer than {REFERENCE_EPISODES}: no growth check)",
            last.rss_kib as f64 / 1024.0,
            last.episode
        ),
    }
    if let Some(first) = &report.first_failure {
        println!("first failure: {first}");
    }
    anyhow::ensure!(
        report.clean(),
        "soak failed: {} non-finite states, {} episodes with non-finite values, {} errors, {} panics{}",
        report.non_finite_states,
        report.non_finite_values,
        report.errors,
        report.panics,
        report
            .first_failure
            .as_ref()
            .map(|f| format!(" (first: {f})"))
            .unwrap_or_default()
    );
    if let Some(g) = growth {
        anyhow::ensure!(
            g <= args.rss_tolerance,
            "soak failed: resident memory grew {:.2} % from episode {REFERENCE_EPISODES} to {} (tolerance {:.1} %)",
            g * 100.0,
            last.episode,
            args.rss_tolerance * 100.0
        );
    }
    Ok(())
}

fn write_outputs(
    out: &Path,
    samples: &[Sample],
    report: &SoakReport,
    args: &SoakArgs,
    env_toml: &str,
) -> anyhow::Result<()> {
    let mut csv = String::from("episode,steps,resident_kib,seconds\n");
    for s in samples {
        let _ = writeln!(
            csv,
            "{},{},{},{:.3}",
            s.episode, s.steps, s.rss_kib, s.seconds
        );
    }
    let resolved = Resolved {
        command: "soak",
        episodes: args.episodes,
        seed: args.seed,
        every: args.every,
        rss_tolerance: args.rss_tolerance,
        env: env_toml,
    };
    let mut toml = toml::to_string(&resolved).context("serialising the resolved config")?;
    let _ = write!(
        toml,
        "\n# result: {} episodes, {} steps, {} falls, {} truncated, {} non-finite states, {} with non-finite values, {} errors, {} panics\n",
        report.episodes,
        report.steps,
        report.falls,
        report.truncations,
        report.non_finite_states,
        report.non_finite_values,
        report.errors,
        report.panics
    );
    atomic_io::write_all_atomic(&[(out.to_path_buf(), csv), (config_path_for(out), toml)])?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser as _;

    #[derive(clap::Parser)]
    struct Cli {
        #[command(flatten)]
        soak: SoakArgs,
    }

    fn sample(episode: u64, rss_kib: u64) -> Sample {
        Sample {
            episode,
            steps: episode * 50,
            rss_kib,
            seconds: episode as f64,
        }
    }

    #[test]
    fn the_verdict_fails_on_growth_beyond_the_tolerance_and_on_any_failure() {
        let args = Cli::parse_from(["soak"]).soak;
        let clean = SoakReport {
            episodes: 300,
            ..SoakReport::default()
        };
        let grown = |end: u64| [sample(100, 10_000), sample(300, end)];
        assert!(judge(&clean, &grown(10_500), &args).is_ok());
        let e = judge(&clean, &grown(10_501), &args)
            .unwrap_err()
            .to_string();
        assert!(e.contains("resident memory grew 5.01 %"), "{e}");
        let nan = SoakReport {
            non_finite_values: 1,
            ..clean.clone()
        };
        let e = judge(&nan, &grown(10_000), &args).unwrap_err().to_string();
        assert!(e.contains("1 episodes with non-finite values"), "{e}");
        let panicked = SoakReport {
            panics: 1,
            first_failure: Some("episode 7: panic: boom".into()),
            ..clean
        };
        let e = judge(&panicked, &grown(10_000), &args)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("1 panics") && e.contains("episode 7: panic: boom"),
            "{e}"
        );
    }

    #[test]
    fn resident_memory_is_read_and_follows_an_allocation() {
        let resident = Resident::new().unwrap();
        let before = resident.kib().unwrap();
        assert!(before > 0);
        // 64 MiB touched page by page must show up (well above any page-size rounding).
        let block = vec![1u8; 64 << 20];
        let after = resident.kib().unwrap();
        assert!(block.iter().step_by(4096).all(|&b| b == 1));
        assert!(after >= before + 60 * 1024, "{before} KiB -> {after} KiB");
    }
}
