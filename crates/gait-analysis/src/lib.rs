//! tfa `gait-analysis`: gait cycles, symmetry measures, smoothing filters and the thesis's figures
//! and tables, computed from plain per-step records of an episode.
//!
//! Pipeline (what `tfa eval` does with the records of its evaluation episodes):
//!
//! 1. Fill one [`EpisodeRecord`] per episode (joint angles, vertical GRF, prosthesis torques,
//!    right-leg muscle forces, stick-figure points); imitation data fills the angles and points only.
//! 2. [`collect_cycles`]: heel strikes per foot ([`detect_heel_strikes`], threshold with hysteresis;
//!    or [`detect_events_kinematic`] for imitation data), cycles heel strike → heel strike
//!    time-normalised to [`CYCLE_POINTS`] = 101 points, 50 per foot from as many records as needed.
//! 3. [`summarise`] → mean ± sd per joint and leg ([`GaitSummary`]); [`summarise_prosthesis`] for the
//!    prosthesis torques (smoothed first with [`TorqueSmoothing`]); [`muscle_forces_by_phase`].
//! 4. Symmetry: [`left_vs_right`] (Table 4.6) and [`model_vs_imitation`] (Table 4.7) from [`rmse`],
//!    [`symmetry_angle`], [`trend_symmetry`]; written by [`write_left_right_table`] and
//!    [`write_model_imitation_table`] (markdown + CSV).
//! 5. Figures ([`figures`]): PNGs of Figs. 4.4–4.10 and A.4.
//! 6. Gait quality ([`quality`], [`gait_quality`]): foot slip, steps and their alternation, cadence,
//!    stride length, stance share, joint range ratios, pelvis speed — the measures that tell walking
//!    from skating, which trend symmetry alone cannot.
//!
//! [`write_run_report`] does steps 2–5 for one run into one folder; [`write_comparison`] overlays
//! several runs (Fig. 4.7) and combines their tables.
//!
//! ```
//! use gait_analysis::{synthetic::SyntheticGait, collect_cycles, summarise, left_vs_right,
//!     EventDetection, CYCLE_POINTS};
//! let record = SyntheticGait::default().record();
//! let cycles = collect_cycles(&[record], &EventDetection::default(), 50, CYCLE_POINTS).unwrap();
//! let summary = summarise(&cycles).unwrap();
//! let table = left_vs_right(&summary).unwrap();
//! assert_eq!(table.len(), 3); // hip, knee, ankle
//! ```
//!
//! Units: angles in radians inside the data structures (OpenSim coordinates and sign conventions),
//! degrees in tables and figures; forces in N, torques in N·m (N·m/kg once normalised by body mass).
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod cycles;
pub mod error;
pub mod events;
pub mod figures;
pub mod muscle_phases;
pub mod quality;
pub mod record;
pub mod report;
pub mod seed_tables;
pub mod smoothing;
pub mod stats;
pub mod symmetry;
pub mod synthetic;
pub mod tables;

pub use cycles::{
    CYCLE_POINTS, CycleSet, CycleStats, EventDetection, GaitCycle, GaitPhase, GaitPhases,
    GaitSummary, LegSummary, ProsthesisSummary, collect_cycles, detect_events, extract_cycles,
    summarise, summarise_leg, summarise_prosthesis,
};
pub use error::{AnalysisError, Result};
pub use events::{
    ContactThresholds, KinematicEvents, Stance, detect_events_kinematic, detect_heel_strikes,
};
pub use figures::{
    RunCycles, StickFigureOptions, plot_gait_cycles, plot_muscle_forces_by_phase,
    plot_prosthesis_torques, plot_run_overlay, plot_stick_figure, plot_torque_angle_loops,
};
pub use muscle_phases::{BoxStats, MusclePhaseForces, muscle_forces_by_phase};
pub use quality::{
    ContactSeries, GaitQuality, QualityMeasure, QualityRow, QualitySettings, SideQuality,
    SlipSummary, gait_quality, loaded_slip, quality_csv, quality_episodes_csv,
    quality_episodes_markdown, quality_markdown, quality_rows, slip_summary,
};
pub use record::{
    EpisodeRecord, Joint, LegAngles, LegPoints, ProsthesisTorques, SagittalPoint, Side,
    StickPoints, VerticalGrf,
};
pub use report::{ReportConfig, RunReport, imitation_summary, write_comparison, write_run_report};
pub use seed_tables::{
    SeedRuns, left_right_seeds_csv, left_right_seeds_markdown, model_imitation_seeds_csv,
    model_imitation_seeds_markdown,
};
pub use smoothing::{TorqueSmoothing, moving_average, savgol_coefficients, savitzky_golay};
pub use symmetry::{
    SymmetryAngleSummary, TrendSymmetry, rmse, symmetry_angle, symmetry_angle_per_point,
    symmetry_angle_waveform, trend_symmetry,
};
pub use tables::{
    LeftRightRow, ModelImitationRow, SymmetryMeasures, compare_waveforms, left_right_csv,
    left_right_markdown, left_vs_right, model_imitation_csv, model_imitation_markdown,
    model_vs_imitation, write_left_right_table, write_model_imitation_table,
};
