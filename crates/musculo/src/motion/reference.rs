//! A reference motion the model can follow: a recorded motion windowed, resampled to the control
//! step, made consistent with the model's foot contacts, and repeated in whole gait cycles.
//!
//! [`build_reference`] runs, in order:
//! 1. **Window and resample** ([`resample`]): the frames of `[from, to]` at `control_dt` spacing,
//!    each coordinate interpolated by a cubic Hermite spline with Catmull–Rom tangents (exact for
//!    the source's own frames, C¹ between them). Speeds are not taken from the file.
//! 2. **Support** ([`support_weights`]): sphere s supports the body at frame f when its lowest point
//!    is within `support_height` of the lowest it reaches within ± `support_window` *and* its contact point
//!    moves slower than `support_speed` (a swing foot passing low is fast). Heights are compared per
//!    sphere, not between feet: a motion recorded on another body need not put both feet on one floor. Both tests are ramps, so the
//!    weight w_s(f) ∈ [0, 1] changes smoothly: w = ramp(h_rel; support_height, 2 support_height) ·
//!    ramp(v; support_speed, 2 support_speed), ramp(x; a, b) = 1 below a, 0 above b, linear between.
//! 3. **Gait cycles** ([`heel_strikes`]): a heel strike of `cycle_foot` is a frame where the foot's
//!    support (the largest w of its spheres) rises through ½ after at least `min_swing` seconds below
//!    it (strikes closer than 0.6 of the median interval to the previous one are dropped: a sliding
//!    recorded foot may lift briefly mid-stance). The block from the first to the last heel strike in
//!    the window holds whole cycles.
//! 4. **Periodic block and repeats** ([`repeat_cycles`]): the block's end mismatch q(b) − q(a) − Δ
//!    (Δ = the block's advance in `pelvis_tx`, 0 for every other coordinate) is removed by a linear
//!    ramp in time; then over the last `seam_blend` seconds the block is cross-faded (smoothstep
//!    weight, zero slope at both ends) into the frames that precede its start, shifted by Δ — what
//!    the next repeat continues with — so values *and* slopes match at every seam. The block is
//!    repeated, each repeat advanced by Δ in `pelvis_tx`, until `frames` frames exist.
//! 5. **Planting** ([`plant`]): frame by frame, a damped Gauss–Newton least-squares correction Δq of
//!    the unlocked coordinates minimises
//!    Σ_s w_s² [(δ_s − δ*_s)² + a² |t(x_s − x̄_s)|²] + Σ_j λ_j Δq_j² + Σ_j μ_j (Δq_j − Δq_j⁻)² +
//!    Σ_{unsupported s} max(0, δ_s − δ_free)²,
//!    where δ_s is sphere s's penetration, δ*_s the static-equilibrium
//!    penetration at which sphere s carries its share W w_s / Σw of the body weight W = m g
//!    (Hertz: f = (4/3) k^{3/2} R^{1/2} δ^{3/2}, inverted), x̄_s where the foot's material point under
//!    sphere s touched at the previous frame (so a supporting foot does not slide: its material point
//!    stays put horizontally, while rolling over the sphere stays free), t the projection onto the
//!    ground plane, a the `anchor_weight`, λ_j the weight that keeps joint and pelvis angles near the
//!    data (`angle_weight`) and the pelvis's vertical and sideways translation near it
//!    (`translation_weight`; none on `pelvis_tx`, which absorbs the foot placement along the walk),
//!    μ_j the weight on the correction's change since the previous frame Δq_j⁻ (keeps the correction
//!    continuous in time), δ_free the penetration an unsupported sphere may have (a swing foot must
//!    not sink into the floor). Solved causally, one frame after the other (the anchors come from the
//!    frame before), so the seams of the repeats need no special care.
//!
//! **Limitation.** The pelvis follows the planted feet, so its forward speed varies more within a
//! cycle than in the recording (where the recorded feet slide, the correction moves the pelvis
//! instead); a stronger smoothness weight moves the burden to large joint corrections instead. A
//! whole-trajectory (non-causal) least-squares solve would balance both and is not done here.
//! 6. **Speeds** by central differences of the corrected coordinates (second-order one-sided at the
//!    ends), so speeds and coordinates agree.
//!
//! The contact consistency is measured with [`super::playback::play_contacts`] before (the resampled
//! window) and after.

use nalgebra::{DMatrix, DVector, Vector3};
use serde::{Deserialize, Serialize};

use super::Motion;
use super::playback::{check_motion, model_contacts, sphere_contact};
use crate::kinematics::{Kinematics, Pose};
use crate::model::{Model, MotionType};
use crate::sim::ContactSphere;

/// Settings of [`build_reference`] (units and defaults in each field's doc).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ReferenceConfig {
    /// Start of the window taken from the source motion (s, source time). Default: the first frame.
    pub from: Option<f64>,
    /// End of the window (s, source time). Default: the last frame.
    pub to: Option<f64>,
    /// Frame spacing of the output (s); the environment's control step. Default 0.01.
    pub control_dt: f64,
    /// Number of output frames (1050 steps of an episode need 1051; the thesis data has 1056).
    /// Default 1056.
    pub frames: usize,
    /// The foot (HuntCrossleyForce name) whose heel strikes delimit the gait cycles. Default `foot_r`.
    pub cycle_foot: String,
    /// Shortest swing (s) between two heel strikes of `cycle_foot` (shorter lifts are not swings).
    /// Default 0.2.
    pub min_swing: f64,
    /// A sphere within this height (m) of its own lowest point within ± `support_window` fully
    /// supports (weight falls to 0 at twice it). Default 0.015.
    pub support_height: f64,
    /// Half-width (s) of the window in which a sphere's own lowest point is sought: long enough to
    /// reach a stance from any swing frame, short enough that stances of different depth do not mix.
    /// Default 0.5.
    pub support_window: f64,
    /// A sphere whose contact point moves slower than this (m/s) fully supports (weight falls to 0 at
    /// twice it). Default 1.5 (a recorded stance foot may slide; a swing foot moves at 3–6 m/s).
    pub support_speed: f64,
    /// Duration (s) of the cross-fade that closes each seam between repeats. Default 0.1.
    pub seam_blend: f64,
    /// λ for rotational coordinates: cost of a correction of 1 rad, relative to 1 m of contact error
    /// (m²/rad²). Default 1e-3 (1 mm of contact error weighs like a 1.8° correction).
    pub angle_weight: f64,
    /// μ for rotational coordinates: cost of a change of the correction by 1 rad between frames
    /// (m²/rad²). Default 0.05.
    pub angle_smoothness: f64,
    /// μ for translational coordinates (pelvis): cost of a change of the correction by 1 m between
    /// frames (m²/m²). Default 0.05.
    pub translation_smoothness: f64,
    /// Weight of the horizontal anchoring of a supporting sphere relative to its depth target (the
    /// anchor is renewed every frame, so a persistent pull elsewhere would otherwise turn into slip).
    /// Default 10.
    pub anchor_weight: f64,
    /// λ for the pelvis translations other than `pelvis_tx` (the direction of progression is free):
    /// cost of a correction of 1 m (m²/m²). Keeps `pelvis_tz` from drifting sideways over the repeats
    /// and `pelvis_ty` from wandering while nothing supports. Default 1e-3.
    pub translation_weight: f64,
    /// Penetration (m) an unsupported sphere may have before it is pushed up. Default 0.002.
    pub free_penetration: f64,
    /// Gauss–Newton iterations per frame. Default 4.
    pub iterations: usize,
    /// Repeats of the cycle block planted *before* the output and then dropped. The planting is
    /// causal and starts from the raw data, so its correction builds up over the first cycle (on
    /// AB06: a 0.09-rad pelvis list and a 0.1-rad ankle correction missing at frame 0 and reached
    /// by frame ≈ 40); after one settling repeat frame 0 is the planted periodic state, equal to
    /// the same phase of every later repeat. 0 keeps the unsettled start. Default 1.
    pub settle_repeats: usize,
}

impl Default for ReferenceConfig {
    fn default() -> Self {
        Self {
            from: None,
            to: None,
            control_dt: 0.01,
            frames: 1056,
            cycle_foot: "foot_r".into(),
            min_swing: 0.2,
            support_height: 0.015,
            support_window: 0.5,
            support_speed: 1.5,
            seam_blend: 0.1,
            angle_weight: 1e-3,
            angle_smoothness: 0.05,
            translation_smoothness: 0.05,
            anchor_weight: 10.0,
            translation_weight: 1e-3,
            free_penetration: 0.002,
            iterations: 4,
            settle_repeats: 1,
        }
    }
}

/// Why a reference cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ReferenceError {
    /// A setting is out of range.
    #[error("reference setting `{field}` = {value}: expected {expected}")]
    Config {
        /// Field name.
        field: &'static str,
        /// Offending value.
        value: String,
        /// What is allowed.
        expected: String,
    },
    /// The window is not inside the motion.
    #[error("window {from}–{to} s: {problem}")]
    Window {
        /// Start (s).
        from: f64,
        /// End (s).
        to: f64,
        /// What is wrong.
        problem: String,
    },
    /// No whole gait cycle could be found.
    #[error("gait cycles of {foot}: {problem}")]
    Cycles {
        /// The foot.
        foot: String,
        /// What is wrong.
        problem: String,
    },
    /// The model or motion cannot be played back.
    #[error(transparent)]
    Playback(#[from] super::playback::PlaybackError),
}

/// The gait cycles used (source-window frames at `control_dt`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CycleBlock {
    /// Heel strikes of `cycle_foot` in the resampled window (s, source time).
    pub heel_strikes: Vec<f64>,
    /// Number of whole cycles in the repeated block.
    pub cycles: usize,
    /// Block duration (s).
    pub period: f64,
    /// `pelvis_tx` advance over the block (m).
    pub advance: f64,
    /// Block repeats (whole or partial) in the output.
    pub repeats: f64,
}

/// A built reference.
#[derive(Debug, Clone, PartialEq)]
pub struct Reference {
    /// The resampled window before any change (no speeds): what "before" reports measure.
    pub window: Motion,
    /// The output: `frames` frames from t = 0 at `control_dt`, with speeds.
    pub motion: Motion,
    /// The cycles repeated.
    pub cycles: CycleBlock,
    /// Largest |correction| per model coordinate (rad or m, model order) applied by the planting.
    pub max_correction: Vec<f64>,
}

/// Most output frames [`build_reference`] makes (10 000 s at the 10-ms step); larger counts are a
/// typo, and the output is held in memory.
pub const MAX_REFERENCE_FRAMES: usize = 1_000_000;

/// Checks every setting of `config` (ranges; caps on the counts that size the output).
pub fn check_config(config: &ReferenceConfig) -> Result<(), ReferenceError> {
    // (field, value, whether 0 is allowed, the largest sensible value in s)
    let reals = [
        ("control_dt", config.control_dt, false, Some(1.0)),
        ("min_swing", config.min_swing, false, None),
        ("support_height", config.support_height, false, None),
        ("support_speed", config.support_speed, false, None),
        ("support_window", config.support_window, false, Some(60.0)),
        ("seam_blend", config.seam_blend, true, Some(60.0)),
        ("angle_weight", config.angle_weight, true, None),
        ("angle_smoothness", config.angle_smoothness, true, None),
        (
            "translation_smoothness",
            config.translation_smoothness,
            true,
            None,
        ),
        ("free_penetration", config.free_penetration, true, None),
        ("anchor_weight", config.anchor_weight, true, None),
        ("translation_weight", config.translation_weight, true, None),
    ];
    for (field, value, zero_allowed, max) in reals {
        let bad = |expected: String| ReferenceError::Config {
            field,
            value: value.to_string(),
            expected,
        };
        let above_lower = if zero_allowed {
            value >= 0.0
        } else {
            value > 0.0
        };
        if !(value.is_finite() && above_lower) {
            let bound = if zero_allowed { "≥ 0" } else { "> 0" };
            return Err(bad(format!("a finite number {bound}")));
        }
        if let Some(max) = max
            && value > max
        {
            return Err(bad(format!("at most {max} s")));
        }
    }
    let counts = [
        ("frames", config.frames, 2, MAX_REFERENCE_FRAMES),
        ("settle_repeats", config.settle_repeats, 0, 100),
        ("iterations", config.iterations, 0, 1000),
    ];
    for (field, value, min, max) in counts {
        if !(min..=max).contains(&value) {
            return Err(ReferenceError::Config {
                field,
                value: value.to_string(),
                expected: if min == 0 {
                    format!("at most {max}")
                } else {
                    format!("{min} to {max}")
                },
            });
        }
    }
    Ok(())
}

/// Builds the reference (see the module docs). `source` must be resolved against `model`
/// ([`Motion::read`]); its locked coordinates are held at their defaults.
pub fn build_reference(
    model: &Model,
    source: &Motion,
    config: &ReferenceConfig,
) -> Result<Reference, ReferenceError> {
    check_config(config)?;
    check_motion(model, source)?;
    let mut source = source.clone();
    source.hold_locked_coordinates(model);
    let from = config.from.unwrap_or(source.time[0]);
    let to = config.to.unwrap_or(source.time[source.n_frames() - 1]);
    let window = resample(&source, from, to, config.control_dt)?;
    let (kinematics, spheres, feet) = model_contacts(model)?;
    let weights = support_weights(&kinematics, &spheres, &window, config);
    let foot = feet
        .iter()
        .position(|f| *f == config.cycle_foot)
        .ok_or_else(|| ReferenceError::Cycles {
            foot: config.cycle_foot.clone(),
            problem: format!(
                "no such foot in model {} (expected one of {})",
                model.name,
                feet.join(", ")
            ),
        })?;
    let foot_spheres: Vec<usize> = (0..spheres.len())
        .filter(|&s| spheres[s].foot == foot)
        .collect();
    let strikes = heel_strikes(&weights, &foot_spheres, config.min_swing, config.control_dt);
    if strikes.len() < 2 {
        return Err(ReferenceError::Cycles {
            foot: config.cycle_foot.clone(),
            problem: format!(
                "{} heel strike(s) in the window {from}–{to} s (expected at least 2 for one whole cycle)",
                strikes.len()
            ),
        });
    }
    let tx = coordinate(model, "pelvis_tx")?;
    let (a, b) = (strikes[0], strikes[strikes.len() - 1]);
    // Plant `settle_repeats` extra blocks in front, then drop them (see `settle_repeats`).
    let settle = config.settle_repeats * (b - a);
    let longer = ReferenceConfig {
        frames: config.frames + settle,
        ..config.clone()
    };
    let repeated = repeat_cycles(&window, a, b, tx, &longer);
    let (planted, max_correction) = plant(model, &kinematics, &spheres, &repeated, &longer);
    // The planted advance per repeat differs from the window's (`pelvis_tx` absorbs the foot
    // placement): start where the unsettled output starts.
    let advance = planted.frame(settle)[tx] - planted.frame(0)[tx];
    let motion = drop_leading_frames(&planted, settle, tx, advance, config.control_dt);
    let period = (b - a) as f64 * config.control_dt;
    let cycles = CycleBlock {
        // Rounded to µs: the frame times are sums of `control_dt` steps.
        heel_strikes: strikes
            .iter()
            .map(|&k| (window.time[k] * 1e6).round() / 1e6)
            .collect(),
        cycles: strikes.len() - 1,
        period,
        advance: window.frame(b)[tx] - window.frame(a)[tx],
        repeats: config.frames as f64 / (b - a) as f64,
    };
    Ok(Reference {
        window,
        motion,
        cycles,
        max_correction,
    })
}

/// `motion` without its first `count` frames, times restarting at 0 and coordinate `tx` moved back by
/// `advance`, times `k · dt`; speeds kept (central differences
/// at the new first frame, since it had neighbours).
fn drop_leading_frames(motion: &Motion, count: usize, tx: usize, advance: f64, dt: f64) -> Motion {
    let n = motion.n_coordinates();
    let mut values = motion.values[count * n..].to_vec();
    for frame in values.chunks_mut(n) {
        frame[tx] -= advance;
    }
    Motion {
        time: (0..motion.n_frames() - count)
            .map(|k| k as f64 * dt)
            .collect(),
        coordinates: motion.coordinates.clone(),
        values,
        speeds: motion.speeds.as_ref().map(|v| v[count * n..].to_vec()),
        defaulted: motion.defaulted.clone(),
        ignored_columns: motion.ignored_columns.clone(),
    }
}

fn coordinate(model: &Model, name: &str) -> Result<usize, ReferenceError> {
    model.coordinate_index(name).ok_or_else(|| {
        ReferenceError::Playback(super::playback::PlaybackError::Model {
            model: model.name.clone(),
            problem: format!("no coordinate `{name}` (a reference needs the pelvis translations)"),
        })
    })
}

/// The frames of `[from, to]` at `dt` spacing, times relative to the source (first frame at `from`),
/// by cubic Hermite interpolation with Catmull–Rom tangents (see the module docs). No speeds.
pub fn resample(source: &Motion, from: f64, to: f64, dt: f64) -> Result<Motion, ReferenceError> {
    let (t0, t1) = (source.time[0], source.time[source.n_frames() - 1]);
    let bad = |problem: String| ReferenceError::Window { from, to, problem };
    if !(from.is_finite() && to.is_finite() && from < to) {
        return Err(bad("expected finite times with from < to".into()));
    }
    if from < t0 - 1e-9 || to > t1 + 1e-9 {
        return Err(bad(format!(
            "outside the motion's {t0}–{t1} s (expected a window inside it)"
        )));
    }
    let n_out = ((to - from) / dt + 1e-9).floor() as usize + 1;
    if n_out > MAX_REFERENCE_FRAMES {
        return Err(bad(format!(
            "{n_out} frames at {dt} s (expected at most {MAX_REFERENCE_FRAMES}: a longer control \
             step or a shorter window)"
        )));
    }
    if n_out < 2 {
        return Err(bad(format!(
            "shorter than two frames at {dt} s (expected at least {dt} s)"
        )));
    }
    let n = source.n_coordinates();
    let mut values = Vec::with_capacity(n_out * n);
    let mut time = Vec::with_capacity(n_out);
    let last = source.n_frames() - 1;
    let mut k = 0;
    for i in 0..n_out {
        let t = (from + i as f64 * dt).min(t1);
        while k + 1 < last && source.time[k + 1] <= t {
            k += 1;
        }
        let (ta, tb) = (source.time[k], source.time[k + 1]);
        let h = tb - ta;
        let s = ((t - ta) / h).clamp(0.0, 1.0);
        // Hermite basis on [0, 1].
        let (s2, s3) = (s * s, s * s * s);
        let (h00, h10, h01, h11) = (
            2.0 * s3 - 3.0 * s2 + 1.0,
            s3 - 2.0 * s2 + s,
            -2.0 * s3 + 3.0 * s2,
            s3 - s2,
        );
        for c in 0..n {
            let q = |j: usize| source.values[j * n + c];
            // Catmull–Rom tangent at frame j (one-sided at the ends), per unit time.
            let slope = |j: usize| {
                let (p, m) = ((j + 1).min(last), j.saturating_sub(1));
                (q(p) - q(m)) / (source.time[p] - source.time[m])
            };
            values.push(h00 * q(k) + h10 * h * slope(k) + h01 * q(k + 1) + h11 * h * slope(k + 1));
        }
        time.push(from + i as f64 * dt);
    }
    Ok(Motion {
        time,
        coordinates: source.coordinates.clone(),
        values,
        speeds: None,
        defaulted: source.defaulted.clone(),
        ignored_columns: source.ignored_columns.clone(),
    })
}

/// ramp(x; a, b): 1 for x ≤ a, 0 for x ≥ b, linear between.
fn ramp(x: f64, a: f64, b: f64) -> f64 {
    ((b - x) / (b - a)).clamp(0.0, 1.0)
}

/// Support weight w_s(f) ∈ [0, 1] of every sphere (outer index) and frame (see the module docs).
pub fn support_weights(
    kinematics: &Kinematics,
    spheres: &[ContactSphere],
    motion: &Motion,
    config: &ReferenceConfig,
) -> Vec<Vec<f64>> {
    let n_frames = motion.n_frames();
    let mut state = kinematics.new_state();
    let mut heights = vec![vec![0.0; n_frames]; spheres.len()];
    let mut points = vec![vec![Vector3::zeros(); n_frames]; spheres.len()];
    for f in 0..n_frames {
        kinematics.update(motion.frame(f), &mut state);
        for (s, sphere) in spheres.iter().enumerate() {
            let (depth, _, point) = sphere_contact(sphere, state.pose(sphere.body));
            heights[s][f] = -depth;
            points[s][f] = point;
        }
    }
    let mut weights = vec![vec![0.0; n_frames]; spheres.len()];
    let reach = ((config.support_window / motion.time_step()).round() as usize).min(n_frames);
    for (s, sphere) in spheres.iter().enumerate() {
        let n = Vector3::from(sphere.half_space.normal);
        for f in 0..n_frames {
            // The sphere's own lowest height nearby: the two feet of a recorded motion put on another
            // model need not reach the same floor, nor every stance the same depth.
            let lowest = heights[s][f.saturating_sub(reach)..(f + reach + 1).min(n_frames)]
                .iter()
                .copied()
                .fold(f64::INFINITY, f64::min);
            let (before, after) = (f.saturating_sub(1), (f + 1).min(n_frames - 1));
            // Speed of the contact point itself (not of a material point): a swing foot is fast.
            let v =
                (points[s][after] - points[s][before]) / (motion.time[after] - motion.time[before]);
            let v_tangent = (v - n * v.dot(&n)).norm();
            weights[s][f] = ramp(
                heights[s][f] - lowest,
                config.support_height,
                2.0 * config.support_height,
            ) * ramp(v_tangent, config.support_speed, 2.0 * config.support_speed);
        }
    }
    weights
}

/// Frames where the support of `foot_spheres` (their largest weight) rises through ½ after at least
/// `min_swing` seconds below it, less those closer than 0.6 of the median interval to the previous
/// strike (see the module docs).
pub fn heel_strikes(
    weights: &[Vec<f64>],
    foot_spheres: &[usize],
    min_swing: f64,
    dt: f64,
) -> Vec<usize> {
    let n_frames = weights.first().map_or(0, Vec::len);
    let support = |f: usize| {
        foot_spheres
            .iter()
            .map(|&s| weights[s][f])
            .fold(0.0, f64::max)
    };
    let min_frames = (min_swing / dt).round().max(1.0) as usize;
    let mut candidates = Vec::new();
    let mut below = 0usize;
    for f in 0..n_frames {
        if support(f) < 0.5 {
            below += 1;
        } else {
            if below >= min_frames {
                candidates.push(f);
            }
            below = 0;
        }
    }
    // A stance interrupted by a brief lift (a sliding recorded foot) is not a cycle: strikes closer
    // than 0.6 of the median interval to the previous one are dropped.
    let mut intervals: Vec<usize> = candidates.windows(2).map(|w| w[1] - w[0]).collect();
    intervals.sort_unstable();
    let Some(&median) = intervals.get(intervals.len() / 2) else {
        return candidates;
    };
    let mut strikes: Vec<usize> = Vec::with_capacity(candidates.len());
    for f in candidates {
        if strikes
            .last()
            .is_none_or(|&last| (f - last) as f64 >= 0.6 * median as f64)
        {
            strikes.push(f);
        }
    }
    strikes
}

/// smoothstep(s) = 3s² − 2s³ on [0, 1]: 0 → 1 with zero slope at both ends.
fn smoothstep(s: f64) -> f64 {
    let s = s.clamp(0.0, 1.0);
    s * s * (3.0 - 2.0 * s)
}

/// The block of frames `a..b` of `window` made periodic (advance in coordinate `tx` only) and repeated
/// to `config.frames` frames (see the module docs). Output time starts at 0.
pub fn repeat_cycles(
    window: &Motion,
    a: usize,
    b: usize,
    tx: usize,
    config: &ReferenceConfig,
) -> Motion {
    let n = window.n_coordinates();
    let len = b - a;
    let q = |f: usize, c: usize| window.values[f * n + c];
    let advance: Vec<f64> = (0..n)
        .map(|c| if c == tx { q(b, c) - q(a, c) } else { 0.0 })
        .collect();
    // Ramp removing the end mismatch, linear in frames and extended outside the block, so the
    // cross-fade's source frames before `a` carry the same correction.
    let mismatch: Vec<f64> = (0..n).map(|c| q(b, c) - q(a, c) - advance[c]).collect();
    let periodic = |f: isize, c: usize| {
        window.values[f as usize * n + c] - (f - a as isize) as f64 / len as f64 * mismatch[c]
    };
    let blend = ((config.seam_blend / config.control_dt).round() as usize)
        .min(a)
        .min(len / 2);
    let mut block = vec![0.0; len * n];
    for i in 0..len {
        let f = (a + i) as isize;
        // Weight of the continuation (the frames before `a`, shifted by the advance).
        let s = if blend > 0 && i + blend > len {
            smoothstep((i + blend - len) as f64 / blend as f64)
        } else {
            0.0
        };
        for c in 0..n {
            let own = periodic(f, c);
            block[i * n + c] = if s > 0.0 {
                let continuation = periodic(f - len as isize, c) + advance[c];
                (1.0 - s) * own + s * continuation
            } else {
                own
            };
        }
    }
    let mut values = Vec::with_capacity(config.frames * n);
    for k in 0..config.frames {
        let (repeat, i) = (k / len, k % len);
        for c in 0..n {
            values.push(block[i * n + c] + repeat as f64 * advance[c]);
        }
    }
    Motion {
        time: (0..config.frames)
            .map(|k| k as f64 * config.control_dt)
            .collect(),
        coordinates: window.coordinates.clone(),
        values,
        speeds: None,
        defaulted: window.defaulted.clone(),
        ignored_columns: window.ignored_columns.clone(),
    }
}

/// The Hertz penetration δ at which one sphere of radius `radius` carries `force` (N) at rest:
/// f = (4/3) k^{3/2} R^{1/2} δ^{3/2} inverted ([`crate::forces::contact`]).
pub fn static_penetration(stiffness: f64, radius: f64, force: f64) -> f64 {
    let scale = 4.0 / 3.0 * stiffness.powf(1.5) * radius.sqrt();
    (force.max(0.0) / scale).powf(2.0 / 3.0)
}

/// Velocity-free point Jacobian: ∂x/∂q of the body-fixed point `point` (ground) of `body`, as a 3 × n
/// matrix over all model coordinates.
fn point_jacobian(
    kinematics: &Kinematics,
    state: &crate::kinematics::KinematicsState,
    body: usize,
    point: &Vector3<f64>,
    out: &mut DMatrix<f64>,
) {
    out.fill(0.0);
    let origin = state.pose(body).translation;
    let jacobian = state.jacobian(kinematics, body);
    for (i, &c) in jacobian.coordinates.iter().enumerate() {
        let column = jacobian.linear[i] + jacobian.angular[i].cross(&(point - origin));
        for r in 0..3 {
            out[(r, c)] += column[r];
        }
    }
}

/// Two unit vectors spanning the plane normal to `n`.
fn tangents(n: &Vector3<f64>) -> [Vector3<f64>; 2] {
    let helper = if n.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::z()
    };
    let t1 = (helper - n * helper.dot(n)).normalize();
    [t1, n.cross(&t1)]
}

/// The frame-by-frame planting correction of `motion` (see the module docs): returns the corrected
/// motion with central-difference speeds and the largest |correction| per coordinate.
pub fn plant(
    model: &Model,
    kinematics: &Kinematics,
    spheres: &[ContactSphere],
    motion: &Motion,
    config: &ReferenceConfig,
) -> (Motion, Vec<f64>) {
    let n = model.coordinates.len();
    let n_frames = motion.n_frames();
    let weights = support_weights(kinematics, spheres, motion, config);
    let free: Vec<usize> = (0..n).filter(|&c| !model.coordinates[c].locked).collect();
    let rotational: Vec<bool> = free
        .iter()
        .map(|&c| model.coordinates[c].motion_type == MotionType::Rotational)
        .collect();
    let progression = model.coordinate_index("pelvis_tx");
    let m = free.len();
    let body_weight = model.total_mass() * Vector3::from(model.gravity).norm();
    let mut state = kinematics.new_state();
    let mut jac = DMatrix::zeros(3, n);
    let mut previous_correction = DVector::zeros(m);
    // Where each sphere's contact material point is (body frame) and touched (ground), last frame.
    let mut anchors: Vec<Option<(Vector3<f64>, Vector3<f64>)>> = vec![None; spheres.len()];
    let mut out = motion.clone();
    let mut max_correction = vec![0.0; n];
    for f in 0..n_frames {
        let total: f64 = weights.iter().map(|w| w[f]).sum();
        let target_depth: Vec<f64> = spheres
            .iter()
            .enumerate()
            .map(|(s, sphere)| {
                let share = if total > 0.0 {
                    weights[s][f] / total
                } else {
                    0.0
                };
                static_penetration(sphere.contact.stiffness, sphere.radius, body_weight * share)
            })
            .collect();
        let smooth = if f == 0 { 0.0 } else { 1.0 };
        let mut correction = previous_correction.clone();
        let iterations = if f == 0 {
            4 * config.iterations
        } else {
            config.iterations
        };
        let mut q = motion.frame(f).to_vec();
        for _ in 0..iterations.max(1) {
            for (k, &c) in free.iter().enumerate() {
                q[c] = motion.frame(f)[c] + correction[k];
            }
            kinematics.update(&q, &mut state);
            let mut normal = DMatrix::<f64>::zeros(m, m);
            let mut rhs = DVector::<f64>::zeros(m);
            let mut add_row = |row: &[f64], residual: f64, weight: f64| {
                let w2 = weight * weight;
                for i in 0..m {
                    if row[i] == 0.0 {
                        continue;
                    }
                    rhs[i] -= w2 * row[i] * residual;
                    for j in 0..m {
                        normal[(i, j)] += w2 * row[i] * row[j];
                    }
                }
            };
            let mut row = vec![0.0; m];
            for (s, sphere) in spheres.iter().enumerate() {
                let pose = state.pose(sphere.body);
                let nrm = Vector3::from(sphere.half_space.normal);
                let centre = pose.transform_point(&sphere.centre_in_body);
                let plane = Vector3::from(sphere.half_space.point);
                let depth = sphere.radius - (centre - plane).dot(&nrm);
                let w = weights[s][f];
                let vertical_weight = if w > 0.0 {
                    Some((w, depth - target_depth[s]))
                } else if depth > config.free_penetration {
                    Some((1.0, depth - config.free_penetration))
                } else {
                    None
                };
                if let Some((weight, residual)) = vertical_weight {
                    point_jacobian(kinematics, &state, sphere.body, &centre, &mut jac);
                    // ∂δ/∂q = −nᵀ ∂x_c/∂q.
                    for (k, &c) in free.iter().enumerate() {
                        row[k] = -(nrm.x * jac[(0, c)] + nrm.y * jac[(1, c)] + nrm.z * jac[(2, c)]);
                    }
                    add_row(&row, residual, weight);
                }
                if let (Some((in_body, touched)), true) = (anchors[s], w > 0.0) {
                    let weight = config.anchor_weight * w.min(weights[s][f.saturating_sub(1)]);
                    let x = pose.transform_point(&in_body);
                    point_jacobian(kinematics, &state, sphere.body, &x, &mut jac);
                    for t in tangents(&nrm) {
                        for (k, &c) in free.iter().enumerate() {
                            row[k] = t.x * jac[(0, c)] + t.y * jac[(1, c)] + t.z * jac[(2, c)];
                        }
                        add_row(&row, t.dot(&(x - touched)), weight);
                    }
                }
            }
            for k in 0..m {
                let (lambda, mu) = if rotational[k] {
                    (config.angle_weight, config.angle_smoothness)
                } else if Some(free[k]) == progression {
                    (0.0, config.translation_smoothness)
                } else {
                    (config.translation_weight, config.translation_smoothness)
                };
                let mu = mu * smooth;
                // Tiny ridge keeps the system definite when nothing constrains a coordinate.
                normal[(k, k)] += lambda + mu + 1e-12;
                rhs[k] -= lambda * correction[k] + mu * (correction[k] - previous_correction[k]);
            }
            let step = match normal.cholesky() {
                Some(ch) => ch.solve(&rhs),
                None => break,
            };
            correction += step;
        }
        for (k, &c) in free.iter().enumerate() {
            q[c] = motion.frame(f)[c] + correction[k];
            max_correction[c] = f64::max(max_correction[c], correction[k].abs());
        }
        kinematics.update(&q, &mut state);
        for (s, sphere) in spheres.iter().enumerate() {
            anchors[s] = (weights[s][f] > 0.0).then(|| {
                let pose: &Pose = state.pose(sphere.body);
                let (_, _, point) = sphere_contact(sphere, pose);
                (pose.inverse().transform_point(&point), point)
            });
        }
        out.values[f * n..(f + 1) * n].copy_from_slice(&q);
        previous_correction = correction;
    }
    out.speeds = Some(central_difference_speeds(&out));
    (out, max_correction)
}

/// Coordinate speeds by central differences (second-order one-sided at the first and last frame),
/// frame-major like [`Motion::values`].
pub fn central_difference_speeds(motion: &Motion) -> Vec<f64> {
    let n = motion.n_coordinates();
    let n_frames = motion.n_frames();
    let q = |f: usize, c: usize| motion.values[f * n + c];
    let t = &motion.time;
    let mut speeds = vec![0.0; n_frames * n];
    for f in 0..n_frames {
        for c in 0..n {
            speeds[f * n + c] = if n_frames < 3 {
                (q(n_frames - 1, c) - q(0, c)) / (t[n_frames - 1] - t[0])
            } else if f == 0 {
                // (−3 q0 + 4 q1 − q2) / (2h), uniform spacing assumed at the ends.
                (-3.0 * q(0, c) + 4.0 * q(1, c) - q(2, c)) / (t[2] - t[0])
            } else if f == n_frames - 1 {
                (3.0 * q(f, c) - 4.0 * q(f - 1, c) + q(f - 2, c)) / (t[f] - t[f - 2])
            } else {
                (q(f + 1, c) - q(f - 1, c)) / (t[f + 1] - t[f - 1])
            };
        }
    }
    speeds
}

/// The 5th and 95th percentiles (nearest rank) of coordinate `c`'s central-difference speed over
/// `motion` (rad/s or m/s): how steady, e.g., the walking speed (`pelvis_tx`) is.
pub fn speed_percentiles(motion: &Motion, c: usize) -> (f64, f64) {
    let n = motion.n_coordinates();
    let mut speeds: Vec<f64> = central_difference_speeds(motion)
        .chunks(n)
        .map(|frame| frame[c])
        .collect();
    speeds.sort_by(f64::total_cmp);
    let rank =
        |p: f64| speeds[((p * speeds.len() as f64).ceil() as usize).clamp(1, speeds.len()) - 1];
    (rank(0.05), rank(0.95))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::playback::play_contacts;
    use crate::motion::playback::tests::{motion_of, standing_pose, thesis_model};
    use crate::motion::{AngleUnit, ReadOptions};
    use std::path::{Path, PathBuf};

    fn repo_file(path: &str) -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../..")
            .join(path)
    }

    /// Median slip of the spheres' samples above 20 N (the test's own oracle).
    fn loaded_slip_median(model: &Model, motion: &Motion) -> f64 {
        let playback = play_contacts(model, motion).unwrap();
        let mut v: Vec<f64> = playback
            .spheres
            .iter()
            .flat_map(|s| s.slip_speed.iter().zip(&s.normal_force))
            .filter(|(_, f)| **f > 20.0)
            .map(|(v, _)| *v)
            .collect();
        assert!(!v.is_empty());
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    }

    #[test]
    fn planting_removes_an_injected_pelvis_drift() {
        let model = thesis_model();
        let q0 = standing_pose(&model, 0.02);
        let tx = model.coordinate_index("pelvis_tx").unwrap();
        // Standing, but the whole body drifts forward at 0.3 m/s: both feet slide at 0.3 m/s.
        let drifting = motion_of(
            &model,
            |k| 0.01 * k as f64,
            |k| {
                let mut q = q0.clone();
                q[tx] += 0.003 * k as f64;
                q
            },
            60,
        );
        assert!((loaded_slip_median(&model, &drifting) - 0.3).abs() < 1e-9);
        let (kinematics, spheres, _) = model_contacts(&model).unwrap();
        let config = ReferenceConfig::default();
        let (planted, _) = plant(&model, &kinematics, &spheres, &drifting, &config);
        let slip = loaded_slip_median(&model, &planted);
        assert!(slip < 0.005, "slip after planting {slip} m/s");
        // Known answer: the planted body stays near where it started (the 0.18-m drift is undone, a
        // few cm of it taken up by the legs leaning, which costs less than moving the pelvis back).
        let last = planted.frame(59)[tx];
        assert!((last - q0[tx]).abs() < 0.05, "pelvis_tx {last}");
        // Speeds are the central differences of the coordinates.
        let speeds = planted.speeds.as_ref().unwrap();
        let n = model.coordinates.len();
        let k = 30;
        let expected = (planted.frame(k + 1)[tx] - planted.frame(k - 1)[tx]) / 0.02;
        assert!((speeds[k * n + tx] - expected).abs() < 1e-12);
        // Sunk to the static equilibrium: the elastic forces carry the body weight (± 15 %).
        let playback = play_contacts(&model, &planted).unwrap();
        let total: f64 = playback.spheres.iter().map(|s| s.normal_force[59]).sum();
        let weight = model.total_mass() * 9.80665;
        assert!(
            (total / weight - 1.0).abs() < 0.15,
            "{total} N vs {weight} N"
        );
    }

    /// A synthetic window: every coordinate a 1-s periodic wave plus a drift (so the block's ends
    /// do not match), pelvis_tx advancing at 1.2 m/s.
    fn wavy_window(model: &Model) -> Motion {
        let tx = model.coordinate_index("pelvis_tx").unwrap();
        let n = model.coordinates.len();
        motion_of(
            model,
            |k| 0.01 * k as f64,
            |k| {
                let t = 0.01 * k as f64;
                (0..n)
                    .map(|c| {
                        let wave = 0.1 * (std::f64::consts::TAU * t + c as f64).sin();
                        if c == tx {
                            1.2 * t + wave
                        } else {
                            wave + 0.03 * t
                        }
                    })
                    .collect()
            },
            300,
        )
    }

    #[test]
    fn repeats_are_continuous_at_the_seams_and_advance() {
        let model = thesis_model();
        let window = wavy_window(&model);
        let tx = model.coordinate_index("pelvis_tx").unwrap();
        let config = ReferenceConfig {
            frames: 700,
            ..ReferenceConfig::default()
        };
        let (a, b) = (60, 260);
        let out = repeat_cycles(&window, a, b, tx, &config);
        assert_eq!(out.n_frames(), 700);
        let n = model.coordinates.len();
        let q = |m: &Motion, f: usize, c: usize| m.values[f * n + c];
        for c in 0..n {
            // Largest first and second differences of the source inside the block.
            let (mut d1, mut d2) = (0.0_f64, 0.0_f64);
            for f in a + 1..b - 1 {
                d1 = d1.max((q(&window, f + 1, c) - q(&window, f, c)).abs());
                d2 = d2.max(
                    (q(&window, f + 1, c) - 2.0 * q(&window, f, c) + q(&window, f - 1, c)).abs(),
                );
            }
            for seam in [200, 400, 600] {
                for f in seam - 2..seam + 2 {
                    let step = (q(&out, f + 1, c) - q(&out, f, c)).abs();
                    let bend = (q(&out, f + 1, c) - 2.0 * q(&out, f, c) + q(&out, f - 1, c)).abs();
                    assert!(
                        step <= 1.1 * d1 + 1e-9,
                        "coordinate {c} frame {f}: step {step} vs {d1}"
                    );
                    assert!(
                        bend <= 3.0 * d2 + 1e-6,
                        "coordinate {c} frame {f}: bend {bend} vs {d2}"
                    );
                }
            }
        }
        // pelvis_tx keeps increasing; each repeat advances by the block's advance.
        assert!((1..700).all(|f| q(&out, f, tx) > q(&out, f - 1, tx)));
        let advance = q(&window, b, tx) - q(&window, a, tx);
        assert!((q(&out, 450, tx) - q(&out, 250, tx) - advance).abs() < 1e-12);
        // Other coordinates are periodic: no drift across repeats.
        assert!((q(&out, 450, 0) - q(&out, 250, 0)).abs() < 1e-12);
    }

    #[test]
    fn resample_is_exact_on_source_frames_and_smooth_between() {
        let model = thesis_model();
        let window = wavy_window(&model);
        let r = resample(&window, 0.5, 2.0, 0.02).unwrap();
        assert_eq!(r.n_frames(), 76);
        assert_eq!(r.frame(0), window.frame(50));
        let half = resample(&window, 0.505, 0.515, 0.01).unwrap();
        // Between frames, a Catmull–Rom cubic through a sine (error O(h³) ≈ 0.1·(2π)³·10⁻⁶).
        let c = 1;
        let truth = 0.1 * (std::f64::consts::TAU * 0.505 + c as f64).sin() + 0.03 * 0.505;
        assert!((half.frame(0)[c] - truth).abs() < 1e-4);
        let e = resample(&window, 1.0, 5.0, 0.01).unwrap_err().to_string();
        assert_eq!(
            e,
            "window 1–5 s: outside the motion's 0–2.99 s (expected a window inside it)"
        );
        assert!(resample(&window, 2.0, 1.0, 0.01).is_err());
    }

    #[test]
    fn ab06_reference_is_planted_whole_cycles_long_enough() {
        let model = thesis_model();
        let options = ReadOptions {
            angles: Some(AngleUnit::Degrees),
            require_unlocked: true,
            ..ReadOptions::default()
        };
        let source = Motion::read_with(
            &repo_file("data/AB06_transformed_inDegrees_14_2.csv"),
            &model,
            &options,
        )
        .unwrap();
        let config = ReferenceConfig {
            from: Some(14.2),
            to: Some(17.5),
            ..ReferenceConfig::default()
        };
        let reference = build_reference(&model, &source, &config).unwrap();
        assert_eq!(reference.motion.n_frames(), 1056);
        assert!(reference.cycles.cycles >= 2, "{:?}", reference.cycles);
        let before = loaded_slip_median(&model, &reference.window);
        let after = loaded_slip_median(&model, &reference.motion);
        assert!(before > 0.05 && after < 0.02, "slip {before} → {after} m/s");
        let tx = model.coordinate_index("pelvis_tx").unwrap();
        let m = &reference.motion;
        // Settled start: frame 0 is the phase of frame `period` (every coordinate but pelvis_tx, within
        // 0.02 rad or m: the causal planting is periodic only nearly);
        // unsettled, the planting's correction is missing at frame 0 (a 0.09-rad pelvis list).
        let period = (reference.cycles.period / config.control_dt).round() as usize;
        let start_gap = |m: &Motion| {
            (0..m.n_coordinates())
                .filter(|&c| c != tx)
                .map(|c| (m.frame(0)[c] - m.frame(period)[c]).abs())
                .fold(0.0, f64::max)
        };
        assert!(start_gap(m) < 0.02, "settled start off by {}", start_gap(m));
        let unsettled = ReferenceConfig {
            settle_repeats: 0,
            ..config.clone()
        };
        let raw = build_reference(&model, &source, &unsettled).unwrap();
        assert!(start_gap(&raw.motion) > 0.05, "{}", start_gap(&raw.motion));
        assert!((m.frame(0)[tx] - raw.motion.frame(0)[tx]).abs() < 1e-9);
        // pelvis_tx keeps increasing over every 0.1 s (within a few frames it may pause: see the
        // module doc's limitation).
        assert!((10..m.n_frames()).all(|f| m.frame(f)[tx] > m.frame(f - 10)[tx] + 0.02));
        // Round trip through the imitation CSV is exact.
        let path = std::env::temp_dir().join(format!("musculo-ref-{}.csv", std::process::id()));
        std::fs::write(&path, m.imitation_csv()).unwrap();
        let back = Motion::read(&path, &model).unwrap();
        std::fs::remove_file(&path).unwrap();
        assert_eq!(
            (&back.values, &back.speeds, &back.time),
            (&m.values, &m.speeds, &m.time)
        );
    }

    #[test]
    fn bad_settings_and_too_short_windows_are_named() {
        let model = thesis_model();
        let window = wavy_window(&model);
        let bad = ReferenceConfig {
            control_dt: 0.0,
            ..ReferenceConfig::default()
        };
        let e = build_reference(&model, &window, &bad)
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "reference setting `control_dt` = 0: expected a finite number > 0"
        );
        // Standing still: no swing, so no heel strike.
        let q0 = standing_pose(&model, 0.02);
        let standing = motion_of(&model, |k| 0.01 * k as f64, |_| q0.clone(), 100);
        let e = build_reference(&model, &standing, &ReferenceConfig::default())
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("gait cycles of foot_r: 0 heel strike(s)"),
            "{e}"
        );
        let other = ReferenceConfig {
            cycle_foot: "foot_x".into(),
            ..ReferenceConfig::default()
        };
        let e = build_reference(&model, &window, &other)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("no such foot") && e.contains("foot_r, foot_l"),
            "{e}"
        );
    }
}
