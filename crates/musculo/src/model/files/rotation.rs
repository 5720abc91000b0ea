//! Orientation conventions of the two files: OpenSim's body-fixed X-Y-Z Euler angles ↔ URDF `rpy`
//! (fixed-axis X-Y-Z, R = Rz·Ry·Rx), and inverse offset frames. Kept on plain `[[f64; 3]; 3]` with a
//! fixed summation order so the written angles stay byte-identical (`tfa model import` regenerates
//! the committed files); the rotation about an axis is `kinematics::pose::axis_rotation`.

use super::*;

pub(super) type Mat3 = [[f64; 3]; 3];

/// An nalgebra rotation matrix as rows.
pub(super) fn mat3(m: &nalgebra::Matrix3<f64>) -> Mat3 {
    [0, 1, 2].map(|i| [m[(i, 0)], m[(i, 1)], m[(i, 2)]])
}

pub(super) fn mul(a: &Mat3, b: &Mat3) -> Mat3 {
    let mut r = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            r[i][j] = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    r
}

pub(super) fn rot(axis: usize, angle: f64) -> Mat3 {
    let (s, c) = angle.sin_cos();
    match axis {
        0 => [[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]],
        1 => [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]],
        _ => [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]],
    }
}

pub(super) fn transpose(a: &Mat3) -> Mat3 {
    let mut r = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            r[i][j] = a[j][i];
        }
    }
    r
}

/// Body-fixed X-Y-Z Euler angles → rotation matrix (R = Rx·Ry·Rz).
pub(super) fn matrix_from_body_xyz(e: [f64; 3]) -> Mat3 {
    mul(&mul(&rot(0, e[0]), &rot(1, e[1])), &rot(2, e[2]))
}

/// URDF rpy → rotation matrix (R = Rz·Ry·Rx).
pub(super) fn matrix_from_rpy(e: [f64; 3]) -> Mat3 {
    mul(&mul(&rot(2, e[2]), &rot(1, e[1])), &rot(0, e[0]))
}

/// Rotation matrix → URDF rpy.
pub(super) fn rpy_from_matrix(r: &Mat3) -> [f64; 3] {
    let pitch = (-r[2][0]).clamp(-1.0, 1.0).asin();
    [r[2][1].atan2(r[2][2]), pitch, r[1][0].atan2(r[0][0])]
}

/// Rotation matrix → body-fixed X-Y-Z Euler angles.
pub(super) fn body_xyz_from_matrix(r: &Mat3) -> [f64; 3] {
    let b = r[0][2].clamp(-1.0, 1.0).asin();
    [(-r[1][2]).atan2(r[2][2]), b, (-r[0][1]).atan2(r[0][0])]
}

pub(super) fn single_axis(e: [f64; 3]) -> bool {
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
    let rt = transpose(&matrix_from_body_xyz(f.orientation));
    let q = [0, 1, 2].map(|i| -(rt[i][0] * p[0] + rt[i][1] * p[1] + rt[i][2] * p[2]));
    (q, rpy_from_matrix(&rt))
}

/// The offset frame whose inverse is (xyz, rpy).
pub(super) fn frame_from_inverse(xyz: [f64; 3], rpy: [f64; 3]) -> OffsetFrame {
    if rpy == [0.0; 3] {
        return OffsetFrame {
            translation: [-xyz[0], -xyz[1], -xyz[2]],
            orientation: [0.0; 3],
        };
    }
    let r = transpose(&matrix_from_rpy(rpy));
    let p = [0, 1, 2].map(|i| -(r[i][0] * xyz[0] + r[i][1] * xyz[1] + r[i][2] * xyz[2]));
    OffsetFrame {
        translation: p,
        orientation: body_xyz_from_matrix(&r),
    }
}
