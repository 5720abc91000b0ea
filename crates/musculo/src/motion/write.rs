//! The OpenSim `.mot` writer.

use std::fmt::Write as _;
use std::path::Path;

use super::{Motion, MotionError};

/// Writes `motion` as an OpenSim `.mot` (see [`Motion::write_mot`]).
pub(super) fn write_mot(motion: &Motion, path: &Path, name: &str) -> Result<(), MotionError> {
    atomic_io::write_atomic(path, mot_text(motion, name))
        .map_err(|e| MotionError::new(path, None, None, format!("cannot write: {}", e.reason())))
}

/// The `.mot` text of `motion` (see [`Motion::mot_text`]).
pub(super) fn mot_text(motion: &Motion, name: &str) -> String {
    let n = motion.n_coordinates();
    let with_speeds = motion.speeds.is_some();
    let n_columns = 1 + n * if with_speeds { 2 } else { 1 };
    let mut text = String::new();
    // `write!` into a String cannot fail.
    let _ = writeln!(
        text,
        "{name}\nversion=1\nnRows={}\nnColumns={n_columns}\ninDegrees=no\nendheader",
        motion.n_frames()
    );
    text.push_str("time");
    for c in &motion.coordinates {
        text.push('\t');
        text.push_str(c);
    }
    if with_speeds {
        for c in &motion.coordinates {
            let _ = write!(text, "\t{c}_speed");
        }
    }
    text.push('\n');
    for f in 0..motion.n_frames() {
        let _ = write!(text, "{}", motion.time[f]);
        for v in motion
            .frame(f)
            .iter()
            .chain(motion.frame_speeds(f).unwrap_or(&[]))
        {
            let _ = write!(text, "\t{v}");
        }
        text.push('\n');
    }
    text
}

/// The imitation-data CSV text of `motion` (see [`Motion::imitation_csv`]).
pub(super) fn imitation_csv(motion: &Motion) -> String {
    let n = motion.n_coordinates();
    let mut text = String::from(",time");
    for c in &motion.coordinates {
        let _ = write!(text, ",{c},{c}_speed");
    }
    text.push('\n');
    for f in 0..motion.n_frames() {
        let _ = write!(text, "{f},{}", motion.time[f]);
        let speeds = motion.frame_speeds(f);
        for c in 0..n {
            let speed = speeds.map_or(0.0, |s| s[c]);
            let _ = write!(text, ",{},{speed}", motion.frame(f)[c]);
        }
        text.push('\n');
    }
    text
}
