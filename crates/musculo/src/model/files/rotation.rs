//! Orientation conventions of the two files: OpenSim's body-fixed X-Y-Z Euler angles ↔ URDF `rpy`
//! (fixed-axis X-Y-Z, R = Rz·Ry·Rx), and inverse offset frames. The rotations and transforms are
//! the kinematics' own ([`Pose::from_offset_frame`], [`Pose::inverse`], [`axis_rotation`]); this
//! module adds only the angle extraction. `tfa model import` regenerates the committed files byte
//! for byte with them (`musculo/tests/import.rs`).

use nalgebra::{Matrix3, Vector3};

use super::*;
use crate::kinematics::pose::{Pose, axis_rotation};

/// Body-fixed X-Y-Z Euler angles → rotation matrix (R = Rx·Ry·Rz, the kinematics' offset frame).
fn matrix_from_body_xyz(e: [f64; 3]) -> Matrix3<f64> {
    Pose::from_offset_frame(&OffsetFrame {
        translation: [0.0; 3],
        orientation: e,
    })
    .rotation
}

/// URDF rpy → rotation matrix (R = Rz·Ry·Rx).
fn matrix_from_rpy(e: [f64; 3]) -> Matrix3<f64> {
    axis_rotation(&Vector3::z(), e[2])
        * axis_rotation(&Vector3::y(), e[1])
        * axis_rotation(&Vector3::x(), e[0])
}

/// Rotation matrix → URDF rpy.
pub(super) fn rpy_from_matrix(r: &Matrix3<f64>) -> [f64; 3] {
    let pitch = (-r[(2, 0)]).clamp(-1.0, 1.0).asin();
    [
        r[(2, 1)].atan2(r[(2, 2)]),
        pitch,
        r[(1, 0)].atan2(r[(0, 0)]),
    ]
}

/// Rotation matrix → body-fixed X-Y-Z Euler angles.
fn body_xyz_from_matrix(r: &Matrix3<f64>) -> [f64; 3] {
    let b = r[(0, 2)].clamp(-1.0, 1.0).asin();
    [
        (-r[(1, 2)]).atan2(r[(2, 2)]),
        b,
        (-r[(0, 1)]).atan2(r[(0, 0)]),
    ]
}

/// At most one non-zero angle: the two conventions agree and the angles pass unchanged.
fn single_axis(e: [f64; 3]) -> bool {
    e.iter().filter(|v| **v != 0.0).count() <= 1
}

pub(super) fn rpy_from_body_xyz(e: [f64; 3]) -> [f64; 3] {
    if single_axis(e) {
        e
    } else {
        rpy_from_matrix(&matrix_from_body_xyz(e))
    }
}

pub(super) fn body_xyz_from_rpy(e: [f64; 3]) -> [f64; 3] {
    if single_axis(e) {
        e
    } else {
        body_xyz_from_matrix(&matrix_from_rpy(e))
    }
}

/// The inverse of an offset frame as (xyz, rpy).
pub(super) fn inverse_origin(f: &OffsetFrame) -> ([f64; 3], [f64; 3]) {
    let p = f.translation;
    if f.orientation == [0.0; 3] {
        return ([-p[0], -p[1], -p[2]], [0.0; 3]);
    }
    let inverse = Pose::from_offset_frame(f).inverse();
    (
        inverse.translation.into(),
        rpy_from_matrix(&inverse.rotation),
    )
}

/// The offset frame whose inverse is (xyz, rpy).
pub(super) fn frame_from_inverse(xyz: [f64; 3], rpy: [f64; 3]) -> OffsetFrame {
    if rpy == [0.0; 3] {
        return OffsetFrame {
            translation: [-xyz[0], -xyz[1], -xyz[2]],
            orientation: [0.0; 3],
        };
    }
    let frame = Pose {
        rotation: matrix_from_rpy(rpy),
        translation: Vector3::from(xyz),
    }
    .inverse();
    OffsetFrame {
        translation: frame.translation.into(),
        orientation: body_xyz_from_matrix(&frame.rotation),
    }
}
