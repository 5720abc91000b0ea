//! `tfa experiment`'s `claims.md`: the thesis's conclusions about the observation types — the
//! complete observation at least as good as the augmented one, and both better than the reduced one,
//! in reward and in gait symmetry — tested on the grid's seeds.
//!
//! For each combination of environment variant, categories and hidden units that has two of the
//! observations, each claim "A > B" (or "A ≥ B") is checked on the per-seed figures of A and B: the
//! return and the mean episode length (higher is better), the mean left–right RMSE of Table 4.6 and
//! the mean model–imitation trend symmetry of Table 4.7 (lower is better). With d the difference of
//! the seed means oriented so that d > 0 favours A, and SE = √(s_A²/n_A + s_B²/n_B) its standard
//! error (s the sample sd over the seeds, n the seeds):
//!
//! - "A > B" is **supported** when d > 2 SE, **contradicted** when d < −2 SE, else **not shown**;
//! - "A ≥ B" **holds** unless d < −2 SE (then **contradicted**);
//! - with fewer than 2 seeds on either side there is no SE: **one seed, not tested**.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::eval::EvalOutcome;
use super::experiment::{Point, mean_rmses, mean_trend_symmetry};
use super::learning_curves::{AXES, axes_of};
use crate::io::write_atomic;
use gait_analysis::stats::group_in_order;

/// A claim on two observation types: `better` vs `worse`, strict or not.
struct Claim {
    better: &'static str,
    worse: &'static str,
    strict: bool,
}

/// The thesis's claims (its abstract and §5: augmented comparable to complete, reduced worse).
const CLAIMS: [Claim; 3] = [
    Claim {
        better: "complete",
        worse: "augmented",
        strict: false,
    },
    Claim {
        better: "augmented",
        worse: "reduced",
        strict: true,
    },
    Claim {
        better: "complete",
        worse: "reduced",
        strict: true,
    },
];

/// A measure of an evaluation: name, whether higher is better, and its value (None: not measured,
/// e.g. no complete gait cycle).
type Measure = (&'static str, bool, fn(&EvalOutcome) -> Option<f64>);

const MEASURES: [Measure; 4] = [
    ("return", true, |o| Some(o.returns.mean)),
    ("length (steps)", true, |o| Some(o.lengths.mean)),
    ("RMSE left–right (°, Table 4.6)", false, |o| {
        mean_rmses(o).0
    }),
    ("TS model–imitation (Table 4.7)", false, mean_trend_symmetry),
];

/// Mean and sample sd of `v` (sd `None` for fewer than 2 values).
fn mean_sd(v: &[f64]) -> (f64, Option<f64>) {
    let (mean, sd) = gait_analysis::stats::mean_sd(v);
    (mean, (v.len() >= 2).then_some(sd))
}

/// The verdict on a claim from the seeds of A (`a`) and B (`b`), values oriented so that higher
/// favours A: (d, 2 SE if defined, verdict).
fn verdict(a: &[f64], b: &[f64], strict: bool) -> (f64, Option<f64>, &'static str) {
    let ((ma, sa), (mb, sb)) = (mean_sd(a), mean_sd(b));
    let d = ma - mb;
    let Some((sa, sb)) = sa.zip(sb) else {
        return (d, None, "one seed, not tested");
    };
    let two_se = 2.0 * (sa * sa / a.len() as f64 + sb * sb / b.len() as f64).sqrt();
    let word = match (strict, d > two_se, d < -two_se) {
        (_, _, true) => "contradicted",
        (true, true, _) => "supported",
        (true, false, _) => "not shown",
        (false, _, _) => "holds",
    };
    (d, Some(two_se), word)
}

/// `x` with `digits` decimals, without a sign on a value that rounds to zero.
fn fixed(x: f64, digits: usize) -> String {
    let s = format!("{x:.digits$}");
    match s.strip_prefix('-') {
        Some(rest) if rest.chars().all(|c| c == '0' || c == '.') => rest.to_string(),
        _ => s,
    }
}

fn show(v: &[f64], digits: usize) -> String {
    match mean_sd(v) {
        (m, Some(s)) => format!("{m:.digits$} ± {s:.digits$} ({})", v.len()),
        (m, None) => format!("{m:.digits$} ({})", v.len()),
    }
}

/// Writes `dir/claims.md` when some variant × categories × hidden combination of `outcomes` has at
/// least two of the observation types; returns the file written.
pub fn write_claims(
    outcomes: &[(&Point, EvalOutcome)],
    dir: &Path,
) -> anyhow::Result<Option<PathBuf>> {
    // Per combination key, per observation, the points' outcomes (first-appearance order).
    type ByObs<'a> = Vec<(String, Vec<&'a EvalOutcome>)>;
    let groups: Vec<(String, ByObs<'_>)> = group_in_order(outcomes.iter().map(|(p, o)| {
        let [obs, rest @ ..]: [String; AXES] = axes_of(p);
        let key = rest
            .iter()
            .filter(|s| !s.is_empty())
            .map(String::as_str)
            .collect::<Vec<_>>()
            .join("-");
        (key, (obs, o))
    }))
    .into_iter()
    .map(|(key, by_obs)| (key, group_in_order(by_obs)))
    .collect();
    let mut md = String::from(
        "# The thesis's claims on this grid\n\nComplete ≥ augmented > reduced, in reward and in gait \
         symmetry, per configuration, over its seeds (mean ± sample sd (seeds)). d: the difference of \
         the means, oriented so that d > 0 favours the claim; 2 SE: twice its standard error \
         √(s_A²/n_A + s_B²/n_B). \"A > B\" is supported when d > 2 SE, contradicted when d < −2 SE, \
         else not shown; \"A ≥ B\" holds unless d < −2 SE. (`crates/tfa/src/commands/claims.rs`)\n\n\
         | configuration | claim | measure | A | B | d | 2 SE | verdict |\n|---|---|---|---|---|---:|---:|---|\n",
    );
    let mut rows = 0;
    for (key, by_obs) in &groups {
        let of = |obs: &str| by_obs.iter().find(|(o, _)| o == obs).map(|(_, v)| v);
        for claim in &CLAIMS {
            let (Some(a), Some(b)) = (of(claim.better), of(claim.worse)) else {
                continue;
            };
            for (name, higher_is_better, value) in MEASURES {
                let values = |v: &Vec<&EvalOutcome>| -> Vec<f64> {
                    v.iter().filter_map(|o| value(o)).collect()
                };
                let (va, vb) = (values(a), values(b));
                if va.is_empty() || vb.is_empty() {
                    continue;
                }
                let sign = if higher_is_better { 1.0 } else { -1.0 };
                let oriented = |v: &[f64]| v.iter().map(|x| sign * x).collect::<Vec<_>>();
                let (d, two_se, word) = verdict(&oriented(&va), &oriented(&vb), claim.strict);
                let digits = if name.starts_with("TS") { 3 } else { 1 };
                let _ = writeln!(
                    md,
                    "| {} | {} {} {} | {name} | {} | {} | {} | {} | {word} |",
                    if key.is_empty() { "-" } else { key },
                    claim.better,
                    if claim.strict { ">" } else { "≥" },
                    claim.worse,
                    show(&va, digits),
                    show(&vb, digits),
                    fixed(d, digits),
                    two_se.map_or("-".to_string(), |s| format!("{s:.digits$}")),
                );
                rows += 1;
            }
        }
    }
    if rows == 0 {
        return Ok(None);
    }
    let path = dir.join("claims.md");
    write_atomic(&path, &md)?;
    Ok(Some(path))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn verdicts_follow_the_two_standard_error_rule() {
        // A: 10, 12, 14 (sd 2), B: 4, 6, 8 (sd 2): d = 6, 2 SE = 2·√(4/3 + 4/3) ≈ 3.27.
        let (a, b) = ([10.0, 12.0, 14.0], [4.0, 6.0, 8.0]);
        let (d, two_se, word) = verdict(&a, &b, true);
        assert_eq!(d, 6.0);
        assert!((two_se.unwrap() - 2.0 * (8.0f64 / 3.0).sqrt()).abs() < 1e-12);
        assert_eq!(word, "supported");
        assert_eq!(verdict(&b, &a, true).2, "contradicted");
        assert_eq!(verdict(&b, &a, false).2, "contradicted");
        // Overlapping seeds: not shown (strict), holds (≥).
        let c = [11.0, 13.0, 9.0];
        assert_eq!(verdict(&a, &c, true).2, "not shown");
        assert_eq!(verdict(&c, &a, false).2, "holds");
        // One seed on a side: no standard error.
        assert_eq!(verdict(&a, &[1.0], true).2, "one seed, not tested");
        assert_eq!(
            (fixed(-0.004, 2), fixed(-0.5, 1)),
            ("0.00".into(), "-0.5".into())
        );
    }
}
