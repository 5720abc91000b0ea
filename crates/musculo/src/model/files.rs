//! Model files: `<stem>.urdf` + `<stem>.toml`.
//!
//! # URDF (source of truth for bodies, inertials, joint frames and contact spheres)
//! One `<link>` per OpenSim body (ground first, then the bodies in model order) with an `<inertial>`
//! (mass, centre of mass as `origin xyz`, inertia about the COM); contact spheres are `<collision>`s
//! with a `<sphere>` on their body's link. URDF has no multi-DOF joints, so an OpenSim joint `J`
//! becomes a chain of single-axis URDF joints through massless intermediate links:
//! - the *stages* of `J` are its non-zero transform axes in the order OpenSim applies them —
//!   translation1..3 (along parent-frame axes) then rotation1..3 (body-fixed) — each a `prismatic` or
//!   `revolute` joint (a `Constant` axis with a non-zero value is a `fixed` joint with that offset;
//!   `Constant(0)` axes are omitted);
//! - a joint with one stage (a `PinJoint`) is one URDF joint named `J`; with several stages they are
//!   named `J_<axis>` (e.g. `knee_r_translation1`, `hip_r_rotation2`); a joint without stages (a
//!   weld) is one `fixed` joint `J`; the first URDF joint of the chain carries the parent frame as its
//!   `origin`, and a final `fixed` joint `J_child_frame` with the inverse of the child frame is added
//!   when the child frame is not the identity;
//! - the intermediate link after a stage is `J_<coordinate>` for the identity stage of a coordinate
//!   (first use in `J`), else `J_<axis>`; the last URDF joint's child is the body's link;
//! - a stage whose function is the identity of its coordinate has `limit` = the coordinate's range; a
//!   `LinearFunction` stage of a coordinate that also has an identity stage gets `<mimic>`; other
//!   functions (`SimmSpline`, `MultiplierFunction`) are described in a comment and their `limit` spans the
//!   function's values at the range ends and knots. The functions themselves live in the TOML.
//!
//! Orientations: OpenSim's body-fixed X-Y-Z Euler angles are written as URDF `rpy` (fixed-axis X-Y-Z,
//! R = Rz·Ry·Rx). With at most one non-zero angle both conventions coincide and the angles are copied
//! exactly; otherwise they are converted through the rotation matrix (round trip within ~1e-15 rad).
//!
//! # TOML (everything URDF cannot hold)
//! Model name, gravity, body order, joint kinds and spatial-transform functions, coordinates (default
//! values and speeds, ranges, clamped/locked flags), muscles with every [`crate::muscle::ThelenParams`]
//! field and their paths, actuators, limit forces (SI), springs, contact half-spaces, sphere names and
//! order, and Hunt–Crossley parameters — all keyed by OpenSim names.
//!
//! Numbers are written in Rust's shortest round-trip form, so `load(write(m)) == m` exactly (up to the
//! multi-angle orientation caveat above). [`load`] checks that both files describe the same bodies,
//! joints and spheres and reports disagreements with the file and field.

use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::forces::{CoordinateActuatorParams, CoordinateLimitParams, HuntCrossleyParams};
use crate::muscle::ThelenParams;
use crate::osim::xml::{self, Element};

use super::{
    Body, ContactGeometry, ContactParameters, ContactShape, Coordinate, CoordinateActuator,
    CoordinateLimitForce, Function, HuntCrossleyForce, Joint, JointKind, Model, ModelError,
    MovingComponent, Muscle, OffsetFrame, PathPoint, PathPointKind, SpatialTransform,
    SpringGeneralizedForce, TransformAxis,
};

/// Format tag written as the TOML's first key.
const FORMAT: &str = "tfa-model-1";

// ---------------------------------------------------------------------------------------------
// TOML schema
// ---------------------------------------------------------------------------------------------

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct TomlModel {
    format: String,
    name: String,
    gravity: [f64; 3],
    bodies: Vec<String>,
    joints: Vec<TomlJoint>,
    coordinates: Vec<TomlCoordinate>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    muscles: Vec<TomlMuscle>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    actuators: Vec<TomlActuator>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    limit_forces: Vec<TomlLimitForce>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    spring_forces: Vec<TomlSpring>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    contact_geometry: Vec<TomlGeometry>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    contact_forces: Vec<TomlHuntCrossley>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct TomlJoint {
    name: String,
    /// custom | pin | weld | free
    kind: String,
    /// rotation1..3, translation1..3 (custom and free joints only).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    axes: Vec<TomlAxis>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct TomlAxis {
    name: String,
    axis: [f64; 3],
    #[serde(default, skip_serializing_if = "Option::is_none")]
    coordinate: Option<String>,
    function: TomlFunction,
}

#[derive(Serialize, Deserialize, Clone)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
enum TomlFunction {
    Constant {
        value: f64,
    },
    Linear {
        slope: f64,
        intercept: f64,
    },
    SimmSpline {
        x: Vec<f64>,
        y: Vec<f64>,
    },
    Multiplier {
        scale: f64,
        inner: Box<TomlFunction>,
    },
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct TomlCoordinate {
    name: String,
    joint: String,
    default_value: f64,
    default_speed: f64,
    range: [f64; 2],
    clamped: bool,
    locked: bool,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct TomlMuscle {
    name: String,
    min_control: f64,
    max_control: f64,
    params: ThelenParams,
    path: Vec<TomlPathPoint>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct TomlPathPoint {
    name: String,
    body: String,
    /// fixed | conditional | moving
    kind: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    location: Option<[f64; 3]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    coordinate: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    range: Option<[f64; 2]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    x: Option<TomlMoving>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    y: Option<TomlMoving>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    z: Option<TomlMoving>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct TomlMoving {
    coordinate: String,
    function: TomlFunction,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct TomlActuator {
    name: String,
    coordinate: String,
    params: CoordinateActuatorParams,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct TomlLimitForce {
    name: String,
    coordinate: String,
    params: CoordinateLimitParams,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct TomlSpring {
    name: String,
    coordinate: String,
    stiffness: f64,
    rest_length: f64,
    viscosity: f64,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct TomlGeometry {
    name: String,
    /// sphere (geometry in the URDF) | half_space
    shape: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    body: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    location: Option<[f64; 3]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    orientation: Option<[f64; 3]>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct TomlHuntCrossley {
    name: String,
    contacts: Vec<TomlContact>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct TomlContact {
    geometry: Vec<String>,
    params: HuntCrossleyParams,
}

fn function_to_toml(f: &Function) -> TomlFunction {
    match f {
        Function::Constant(value) => TomlFunction::Constant { value: *value },
        Function::Linear { slope, intercept } => TomlFunction::Linear {
            slope: *slope,
            intercept: *intercept,
        },
        Function::SimmSpline { x, y } => TomlFunction::SimmSpline {
            x: x.clone(),
            y: y.clone(),
        },
        Function::Multiplier { scale, inner } => TomlFunction::Multiplier {
            scale: *scale,
            inner: Box::new(function_to_toml(inner)),
        },
    }
}

fn function_from_toml(f: &TomlFunction) -> Function {
    match f {
        TomlFunction::Constant { value } => Function::Constant(*value),
        TomlFunction::Linear { slope, intercept } => Function::Linear {
            slope: *slope,
            intercept: *intercept,
        },
        TomlFunction::SimmSpline { x, y } => Function::SimmSpline {
            x: x.clone(),
            y: y.clone(),
        },
        TomlFunction::Multiplier { scale, inner } => Function::Multiplier {
            scale: *scale,
            inner: Box::new(function_from_toml(inner)),
        },
    }
}

fn kind_name(k: JointKind) -> &'static str {
    match k {
        JointKind::Custom => "custom",
        JointKind::Pin => "pin",
        JointKind::Weld => "weld",
        JointKind::Free => "free",
    }
}

fn to_value<T: Serialize>(v: &T) -> toml::Value {
    toml::Value::try_from(v).expect("parameter structs serialize to TOML")
}

fn to_toml(m: &Model) -> TomlModel {
    let coord = |c: usize| m.coordinates[c].name.clone();
    let body = |b: usize| m.bodies[b].name.clone();
    TomlModel {
        format: FORMAT.into(),
        name: m.name.clone(),
        gravity: m.gravity,
        bodies: m.bodies.iter().map(|b| b.name.clone()).collect(),
        joints: m
            .joints
            .iter()
            .map(|j| TomlJoint {
                name: j.name.clone(),
                kind: kind_name(j.kind).into(),
                axes: if matches!(j.kind, JointKind::Custom | JointKind::Free) {
                    axes(&j.transform)
                        .iter()
                        .enumerate()
                        .map(|(k, a)| TomlAxis {
                            name: crate::osim::AXIS_NAMES[k].into(),
                            axis: a.axis,
                            coordinate: a.coordinates.first().map(|&c| coord(c)),
                            function: function_to_toml(&a.function),
                        })
                        .collect()
                } else {
                    Vec::new()
                },
            })
            .collect(),
        coordinates: m
            .coordinates
            .iter()
            .map(|c| TomlCoordinate {
                name: c.name.clone(),
                joint: m.joints[c.joint].name.clone(),
                default_value: c.default_value,
                default_speed: c.default_speed,
                range: c.range,
                clamped: c.clamped,
                locked: c.locked,
            })
            .collect(),
        muscles: m
            .muscles
            .iter()
            .map(|mu| TomlMuscle {
                name: mu.name.clone(),
                min_control: mu.min_control,
                max_control: mu.max_control,
                params: mu.params,
                path: mu
                    .path
                    .iter()
                    .map(|p| {
                        let mut t = TomlPathPoint {
                            name: p.name.clone(),
                            body: body(p.body),
                            kind: String::new(),
                            location: None,
                            coordinate: None,
                            range: None,
                            x: None,
                            y: None,
                            z: None,
                        };
                        match &p.kind {
                            PathPointKind::Fixed { location } => {
                                t.kind = "fixed".into();
                                t.location = Some(*location);
                            }
                            PathPointKind::Conditional {
                                location,
                                coordinate,
                                range,
                            } => {
                                t.kind = "conditional".into();
                                t.location = Some(*location);
                                t.coordinate = Some(coord(*coordinate));
                                t.range = Some(*range);
                            }
                            PathPointKind::Moving { components } => {
                                t.kind = "moving".into();
                                let mv = |c: &MovingComponent| {
                                    Some(TomlMoving {
                                        coordinate: coord(c.coordinate),
                                        function: function_to_toml(&c.function),
                                    })
                                };
                                t.x = mv(&components[0]);
                                t.y = mv(&components[1]);
                                t.z = mv(&components[2]);
                            }
                        }
                        t
                    })
                    .collect(),
            })
            .collect(),
        actuators: m
            .actuators
            .iter()
            .map(|a| TomlActuator {
                name: a.name.clone(),
                coordinate: coord(a.coordinate),
                params: a.params.clone(),
            })
            .collect(),
        limit_forces: m
            .limit_forces
            .iter()
            .map(|l| TomlLimitForce {
                name: l.name.clone(),
                coordinate: coord(l.coordinate),
                params: l.params,
            })
            .collect(),
        spring_forces: m
            .spring_forces
            .iter()
            .map(|s| TomlSpring {
                name: s.name.clone(),
                coordinate: coord(s.coordinate),
                stiffness: s.stiffness,
                rest_length: s.rest_length,
                viscosity: s.viscosity,
            })
            .collect(),
        contact_geometry: m
            .contact_geometry
            .iter()
            .map(|g| match g.shape {
                ContactShape::Sphere { .. } => TomlGeometry {
                    name: g.name.clone(),
                    shape: "sphere".into(),
                    body: None,
                    location: None,
                    orientation: None,
                },
                ContactShape::HalfSpace => TomlGeometry {
                    name: g.name.clone(),
                    shape: "half_space".into(),
                    body: Some(body(g.body)),
                    location: Some(g.frame.translation),
                    orientation: Some(g.frame.orientation),
                },
            })
            .collect(),
        contact_forces: m
            .contact_forces
            .iter()
            .map(|h| TomlHuntCrossley {
                name: h.name.clone(),
                contacts: h
                    .contacts
                    .iter()
                    .map(|c| TomlContact {
                        geometry: c
                            .geometry
                            .iter()
                            .map(|&g| m.contact_geometry[g].name.clone())
                            .collect(),
                        params: c.params,
                    })
                    .collect(),
            })
            .collect(),
    }
}

fn axes(t: &SpatialTransform) -> [&TransformAxis; 6] {
    [
        &t.rotations[0],
        &t.rotations[1],
        &t.rotations[2],
        &t.translations[0],
        &t.translations[1],
        &t.translations[2],
    ]
}

// ---------------------------------------------------------------------------------------------
// Rotations
// ---------------------------------------------------------------------------------------------

type Mat3 = [[f64; 3]; 3];

fn mul(a: &Mat3, b: &Mat3) -> Mat3 {
    let mut r = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            r[i][j] = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    r
}

fn rot(axis: usize, angle: f64) -> Mat3 {
    let (s, c) = angle.sin_cos();
    match axis {
        0 => [[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]],
        1 => [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]],
        _ => [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]],
    }
}

fn transpose(a: &Mat3) -> Mat3 {
    let mut r = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            r[i][j] = a[j][i];
        }
    }
    r
}

/// Body-fixed X-Y-Z Euler angles → rotation matrix (R = Rx·Ry·Rz).
fn matrix_from_body_xyz(e: [f64; 3]) -> Mat3 {
    mul(&mul(&rot(0, e[0]), &rot(1, e[1])), &rot(2, e[2]))
}

/// URDF rpy → rotation matrix (R = Rz·Ry·Rx).
fn matrix_from_rpy(e: [f64; 3]) -> Mat3 {
    mul(&mul(&rot(2, e[2]), &rot(1, e[1])), &rot(0, e[0]))
}

/// Rotation matrix → URDF rpy.
fn rpy_from_matrix(r: &Mat3) -> [f64; 3] {
    let pitch = (-r[2][0]).clamp(-1.0, 1.0).asin();
    [r[2][1].atan2(r[2][2]), pitch, r[1][0].atan2(r[0][0])]
}

/// Rotation matrix → body-fixed X-Y-Z Euler angles.
fn body_xyz_from_matrix(r: &Mat3) -> [f64; 3] {
    let b = r[0][2].clamp(-1.0, 1.0).asin();
    [(-r[1][2]).atan2(r[2][2]), b, (-r[0][1]).atan2(r[0][0])]
}

fn single_axis(e: [f64; 3]) -> bool {
    e.iter().filter(|v| **v != 0.0).count() <= 1
}

fn rpy_from_body_xyz(e: [f64; 3]) -> [f64; 3] {
    if single_axis(e) {
        e
    } else {
        rpy_from_matrix(&matrix_from_body_xyz(e))
    }
}

fn body_xyz_from_rpy(e: [f64; 3]) -> [f64; 3] {
    if single_axis(e) {
        e
    } else {
        body_xyz_from_matrix(&matrix_from_rpy(e))
    }
}

/// The inverse of an offset frame as (xyz, rpy).
fn inverse_origin(f: &OffsetFrame) -> ([f64; 3], [f64; 3]) {
    let p = f.translation;
    if f.orientation == [0.0; 3] {
        return ([-p[0], -p[1], -p[2]], [0.0; 3]);
    }
    let rt = transpose(&matrix_from_body_xyz(f.orientation));
    let q = [0, 1, 2].map(|i| -(rt[i][0] * p[0] + rt[i][1] * p[1] + rt[i][2] * p[2]));
    (q, rpy_from_matrix(&rt))
}

/// The offset frame whose inverse is (xyz, rpy).
fn frame_from_inverse(xyz: [f64; 3], rpy: [f64; 3]) -> OffsetFrame {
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

// ---------------------------------------------------------------------------------------------
// URDF chain of a joint
// ---------------------------------------------------------------------------------------------

/// One URDF joint of an OpenSim joint's chain.
struct Stage {
    /// URDF joint name.
    joint: String,
    /// URDF child link name (the body's link for the last stage).
    child: String,
    /// revolute | prismatic | fixed
    kind: &'static str,
    /// Motion axis (moving stages).
    axis: [f64; 3],
    /// Origin of a fixed constant stage or of the child-frame stage (xyz, rpy).
    origin: ([f64; 3], [f64; 3]),
    /// The transform-axis index (0..6) this stage represents, or `None` for frame-only stages.
    axis_index: Option<usize>,
}

/// The URDF chain of joint `j` of `m` (see the module documentation).
fn chain(m: &Model, j: &Joint) -> Vec<Stage> {
    let all = axes(&j.transform);
    let mut stages: Vec<Stage> = Vec::new();
    let mut used_links: Vec<String> = Vec::new();
    for k in [3, 4, 5, 0, 1, 2] {
        let a = all[k];
        let axis_name = crate::osim::AXIS_NAMES[k];
        let moving = !a.coordinates.is_empty();
        if !moving && a.function == Function::Constant(0.0) {
            continue;
        }
        let rotational = k < 3;
        let identity = a.function
            == Function::Linear {
                slope: 1.0,
                intercept: 0.0,
            };
        let link = match a.coordinates.first() {
            Some(&c) if identity => {
                let candidate = format!("{}_{}", j.name, m.coordinates[c].name);
                if used_links.contains(&candidate) {
                    format!("{}_{axis_name}", j.name)
                } else {
                    candidate
                }
            }
            _ => format!("{}_{axis_name}", j.name),
        };
        used_links.push(link.clone());
        let origin = if moving {
            ([0.0; 3], [0.0; 3])
        } else {
            let v = match a.function {
                Function::Constant(v) => v,
                _ => 0.0,
            };
            if rotational {
                ([0.0; 3], rpy_from_matrix(&axis_angle(a.axis, v)))
            } else {
                ([a.axis[0] * v, a.axis[1] * v, a.axis[2] * v], [0.0; 3])
            }
        };
        stages.push(Stage {
            joint: format!("{}_{axis_name}", j.name),
            child: link,
            kind: if !moving {
                "fixed"
            } else if rotational {
                "revolute"
            } else {
                "prismatic"
            },
            axis: a.axis,
            origin,
            axis_index: Some(k),
        });
    }
    if stages.len() == 1 {
        stages[0].joint = j.name.clone();
    }
    let identity_child = j.child_frame == OffsetFrame::default();
    if stages.is_empty() {
        stages.push(Stage {
            joint: j.name.clone(),
            child: format!("{}_parent_frame", j.name),
            kind: "fixed",
            axis: [1.0, 0.0, 0.0],
            origin: ([0.0; 3], [0.0; 3]),
            axis_index: None,
        });
    }
    if !identity_child {
        stages.push(Stage {
            joint: format!("{}_child_frame", j.name),
            child: String::new(),
            kind: "fixed",
            axis: [1.0, 0.0, 0.0],
            origin: inverse_origin(&j.child_frame),
            axis_index: None,
        });
    }
    let last = stages.len() - 1;
    stages[last].child = m.bodies[j.child].name.clone();
    stages
}

/// Rotation by `angle` about unit `axis` (Rodrigues).
fn axis_angle(axis: [f64; 3], angle: f64) -> Mat3 {
    let (s, c) = angle.sin_cos();
    let [x, y, z] = axis;
    let t = 1.0 - c;
    [
        [t * x * x + c, t * x * y - s * z, t * x * z + s * y],
        [t * x * y + s * z, t * y * y + c, t * y * z - s * x],
        [t * x * z - s * y, t * y * z + s * x, t * z * z + c],
    ]
}

/// The range of values a stage's function takes over its coordinate's range (URDF `limit`).
fn function_span(f: &Function, range: [f64; 2]) -> [f64; 2] {
    let mut values = vec![eval_linearish(f, range[0]), eval_linearish(f, range[1])];
    collect_knots(f, &mut values);
    let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    [lo, hi]
}

fn eval_linearish(f: &Function, x: f64) -> f64 {
    match f {
        Function::Constant(v) => *v,
        Function::Linear { slope, intercept } => slope * x + intercept,
        Function::SimmSpline { y, .. } => y[0],
        Function::Multiplier { scale, inner } => scale * eval_linearish(inner, x),
    }
}

fn collect_knots(f: &Function, out: &mut Vec<f64>) {
    match f {
        Function::SimmSpline { y, .. } => out.extend(y.iter().copied()),
        Function::Multiplier { scale, inner } => {
            let mut v = Vec::new();
            collect_knots(inner, &mut v);
            out.extend(v.into_iter().map(|y| scale * y));
        }
        _ => {}
    }
}

fn fmt3(v: [f64; 3]) -> String {
    format!("{} {} {}", v[0], v[1], v[2])
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn to_urdf(m: &Model, toml_name: &str) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "<?xml version=\"1.0\"?>");
    let _ = writeln!(
        s,
        "<!-- tfa model `{}`: bodies, inertials, joint frames and contact spheres. Multi-DOF OpenSim joints are \
         chains of single-axis joints through massless links; functions, coordinates, muscles and forces are in {} -->",
        xml_escape(&m.name),
        xml_escape(toml_name)
    );
    let _ = writeln!(s, "<robot name=\"{}\">", xml_escape(&m.name));
    for (i, b) in m.bodies.iter().enumerate() {
        let spheres: Vec<&ContactGeometry> = m
            .contact_geometry
            .iter()
            .filter(|g| g.body == i && matches!(g.shape, ContactShape::Sphere { .. }))
            .collect();
        if i == 0 && spheres.is_empty() {
            let _ = writeln!(s, "  <link name=\"{}\"/>", xml_escape(&b.name));
            continue;
        }
        let _ = writeln!(s, "  <link name=\"{}\">", xml_escape(&b.name));
        if i != 0 {
            let [ixx, iyy, izz, ixy, ixz, iyz] = b.inertia;
            let _ = writeln!(s, "    <inertial>");
            let _ = writeln!(
                s,
                "      <origin xyz=\"{}\" rpy=\"0 0 0\"/>",
                fmt3(b.mass_center)
            );
            let _ = writeln!(s, "      <mass value=\"{}\"/>", b.mass);
            let _ = writeln!(
                s,
                "      <inertia ixx=\"{ixx}\" ixy=\"{ixy}\" ixz=\"{ixz}\" iyy=\"{iyy}\" iyz=\"{iyz}\" izz=\"{izz}\"/>"
            );
            let _ = writeln!(s, "    </inertial>");
        }
        for g in spheres {
            if let ContactShape::Sphere { radius } = g.shape {
                let _ = writeln!(s, "    <collision name=\"{}\">", xml_escape(&g.name));
                let _ = writeln!(
                    s,
                    "      <origin xyz=\"{}\" rpy=\"{}\"/>",
                    fmt3(g.frame.translation),
                    fmt3(rpy_from_body_xyz(g.frame.orientation))
                );
                let _ = writeln!(
                    s,
                    "      <geometry>\n        <sphere radius=\"{radius}\"/>\n      </geometry>"
                );
                let _ = writeln!(s, "    </collision>");
            }
        }
        let _ = writeln!(s, "  </link>");
    }
    for j in &m.joints {
        let stages = chain(m, j);
        for st in &stages[..stages.len() - 1] {
            let _ = writeln!(s, "  <link name=\"{}\"/>", xml_escape(&st.child));
        }
    }
    for j in &m.joints {
        let stages = chain(m, j);
        let mut parent = m.bodies[j.parent].name.clone();
        for (n, st) in stages.iter().enumerate() {
            let (xyz, rpy) = if n == 0 {
                (
                    j.parent_frame.translation,
                    rpy_from_body_xyz(j.parent_frame.orientation),
                )
            } else {
                st.origin
            };
            let mut extra = String::new();
            if let Some(k) = st.axis_index {
                let a = axes(&j.transform)[k];
                if let Some(&c) = a.coordinates.first() {
                    let coord = &m.coordinates[c];
                    let identity = a.function
                        == Function::Linear {
                            slope: 1.0,
                            intercept: 0.0,
                        };
                    let limit = if identity {
                        coord.range
                    } else {
                        function_span(&a.function, coord.range)
                    };
                    if !identity {
                        let what = match a.function {
                            Function::Linear { .. } => "LinearFunction",
                            Function::SimmSpline { .. } => "SimmSpline",
                            Function::Multiplier { .. } => "MultiplierFunction",
                            Function::Constant(_) => "Constant",
                        };
                        let _ = writeln!(
                            s,
                            "  <!-- {} {}: {what} of coordinate {} (see {}) -->",
                            xml_escape(&j.name),
                            crate::osim::AXIS_NAMES[k],
                            xml_escape(&coord.name),
                            xml_escape(toml_name)
                        );
                    }
                    let _ = writeln!(extra, "    <axis xyz=\"{}\"/>", fmt3(st.axis));
                    let _ = writeln!(
                        extra,
                        "    <limit lower=\"{}\" upper=\"{}\" effort=\"0\" velocity=\"0\"/>",
                        limit[0], limit[1]
                    );
                    if let Function::Linear { slope, intercept } = a.function
                        && !identity
                        && let Some(primary) = primary_joint(m, j, c)
                    {
                        let _ = writeln!(
                            extra,
                            "    <mimic joint=\"{}\" multiplier=\"{slope}\" offset=\"{intercept}\"/>",
                            xml_escape(&primary)
                        );
                    }
                }
            }
            let _ = writeln!(
                s,
                "  <joint name=\"{}\" type=\"{}\">",
                xml_escape(&st.joint),
                st.kind
            );
            let _ = writeln!(s, "    <parent link=\"{}\"/>", xml_escape(&parent));
            let _ = writeln!(s, "    <child link=\"{}\"/>", xml_escape(&st.child));
            let _ = writeln!(
                s,
                "    <origin xyz=\"{}\" rpy=\"{}\"/>",
                fmt3(xyz),
                fmt3(rpy)
            );
            s.push_str(&extra);
            let _ = writeln!(s, "  </joint>");
            parent = st.child.clone();
        }
    }
    let _ = writeln!(s, "</robot>");
    s
}

/// The URDF joint of the identity stage of coordinate `c` in joint `j`, if any.
fn primary_joint(m: &Model, j: &Joint, c: usize) -> Option<String> {
    chain(m, j).into_iter().find_map(|st| {
        let a = axes(&j.transform)[st.axis_index?];
        (a.coordinates.first() == Some(&c)
            && a.function
                == Function::Linear {
                    slope: 1.0,
                    intercept: 0.0,
                })
        .then_some(st.joint)
    })
}

// ---------------------------------------------------------------------------------------------
// Write
// ---------------------------------------------------------------------------------------------

fn with_ext(stem: &Path, ext: &str) -> PathBuf {
    let mut s = stem.as_os_str().to_os_string();
    s.push(".");
    s.push(ext);
    PathBuf::from(s)
}

/// The two files' contents for `m` as (urdf, toml); `stem` names the TOML in the URDF's comments.
pub(crate) fn render(m: &Model, stem: &Path) -> Result<(String, String), ModelError> {
    let toml_path = with_ext(stem, "toml");
    let toml_name = toml_path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let urdf = to_urdf(m, &toml_name);
    let urdf_name = toml_name.trim_end_matches(".toml").to_string() + ".urdf";
    let header = format!(
        "# tfa model `{}`: everything {urdf_name} cannot hold (format: crates/musculo/src/model/files.rs).\n\n",
        m.name.replace(['\n', '\r'], " ")
    );
    let toml = toml::to_string(&to_toml(m))
        .map(|t| header + &t)
        .map_err(|e| ModelError::Toml {
            path: toml_path.clone(),
            line: None,
            field: "(model)".into(),
            message: format!("cannot serialize: {e}"),
        })?;
    Ok((urdf, toml))
}

pub(super) fn write(m: &Model, stem: &Path) -> Result<(), ModelError> {
    m.validate()?;
    let (urdf, toml) = render(m, stem)?;
    let (urdf_path, toml_path) = (with_ext(stem, "urdf"), with_ext(stem, "toml"));
    if let Some(dir) = urdf_path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|error| ModelError::Io {
            path: dir.to_path_buf(),
            error,
        })?;
    }
    // Both or neither: a URDF beside the previous model's TOML would load as a wrong model.
    atomic_io::write_all_atomic(&[(&urdf_path, urdf), (&toml_path, toml)]).map_err(|e| {
        ModelError::Io {
            error: e.io_error(),
            path: e.path,
        }
    })
}

// ---------------------------------------------------------------------------------------------
// Load
// ---------------------------------------------------------------------------------------------

struct TomlCx<'a> {
    path: PathBuf,
    text: &'a str,
}

impl TomlCx<'_> {
    fn err(&self, field: impl Into<String>, message: impl Into<String>) -> ModelError {
        let field = field.into();
        ModelError::Toml {
            path: self.path.clone(),
            line: self.line_of(&field),
            field,
            message: message.into(),
        }
    }

    /// Best-effort line of a named entry: the line of `name = "<last name in the field path>"`.
    fn line_of(&self, field: &str) -> Option<usize> {
        // Only `<list>.<name>…` fields name an entry (e.g. `muscles.rect_fem_r.path[2].body`).
        let mut parts = field.split('.');
        let list = parts.next()?;
        if list.contains('[') {
            return None;
        }
        let name = parts.next()?.split('[').next()?;
        let needle = format!("name = \"{name}\"");
        self.text
            .find(&needle)
            .map(|off| formats::toml::line_at(self.text, off))
    }
}

/// The parameter structs are not `deny_unknown_fields` (other modules own them), so their tables
/// are checked here: every key must be a field of the struct.
fn check_param_keys(tc: &TomlCx<'_>) -> Result<(), ModelError> {
    // Syntax errors are reported (with their line) by the typed parse that follows.
    let Ok(doc) = tc.text.parse::<toml::Table>() else {
        return Ok(());
    };
    let keys = |v: toml::Value| -> Vec<String> {
        v.as_table()
            .map(|t| t.keys().cloned().collect())
            .unwrap_or_default()
    };
    let thelen = keys(to_value(&ThelenParams::OPENSIM_DEFAULTS));
    let actuator = keys(to_value(&CoordinateActuatorParams {
        optimal_force: 0.0,
        min_control: 0.0,
        max_control: 0.0,
        activation: Some(crate::forces::ActuatorActivation {
            activation_time_constant: 0.0,
            default_activation: 0.0,
        }),
    }));
    let activation = vec![
        "activation_time_constant".to_string(),
        "default_activation".to_string(),
    ];
    let limit = keys(to_value(&CoordinateLimitParams {
        upper_limit: 0.0,
        upper_stiffness: 0.0,
        lower_limit: 0.0,
        lower_stiffness: 0.0,
        damping: 0.0,
        transition: 0.0,
    }));
    let hc = keys(to_value(&HuntCrossleyParams {
        stiffness: 0.0,
        dissipation: 0.0,
        static_friction: 0.0,
        dynamic_friction: 0.0,
        viscous_friction: 0.0,
        transition_velocity: 0.0,
    }));
    let check =
        |field: String, table: Option<&toml::Value>, known: &[String]| -> Result<(), ModelError> {
            let Some(table) = table.and_then(|t| t.as_table()) else {
                return Ok(());
            };
            match table.keys().find(|k| !known.contains(k)) {
                Some(k) => {
                    let line = tc
                        .text
                        .find(&format!("\n{k} ="))
                        .map(|off| formats::toml::line_at(tc.text, off + 1));
                    Err(ModelError::Toml {
                        path: tc.path.clone(),
                        line,
                        field: format!("{field}.{k}"),
                        message: format!("unknown field (expected one of: {})", known.join(", ")),
                    })
                }
                None => Ok(()),
            }
        };
    let list = |key: &str| {
        doc.get(key)
            .and_then(|v| v.as_array())
            .cloned()
            .unwrap_or_default()
    };
    let name = |v: &toml::Value| {
        v.get("name")
            .and_then(|n| n.as_str())
            .unwrap_or("?")
            .to_string()
    };
    for m in list("muscles") {
        check(
            format!("muscles.{}.params", name(&m)),
            m.get("params"),
            &thelen,
        )?;
    }
    for a in list("actuators") {
        let p = a.get("params");
        check(format!("actuators.{}.params", name(&a)), p, &actuator)?;
        check(
            format!("actuators.{}.params.activation", name(&a)),
            p.and_then(|p| p.get("activation")),
            &activation,
        )?;
    }
    for l in list("limit_forces") {
        check(
            format!("limit_forces.{}.params", name(&l)),
            l.get("params"),
            &limit,
        )?;
    }
    for h in list("contact_forces") {
        for (k, c) in h
            .get("contacts")
            .and_then(|c| c.as_array())
            .cloned()
            .unwrap_or_default()
            .iter()
            .enumerate()
        {
            check(
                format!("contact_forces.{}.contacts[{k}].params", name(&h)),
                c.get("params"),
                &hc,
            )?;
        }
    }
    Ok(())
}

fn read(path: &Path) -> Result<String, ModelError> {
    std::fs::read_to_string(path).map_err(|source| ModelError::Io {
        path: path.to_path_buf(),
        error: source,
    })
}

/// URDF context: errors name the file, element and line.
struct UrdfCx {
    path: PathBuf,
}

impl UrdfCx {
    fn err(&self, el: &Element, message: impl Into<String>) -> ModelError {
        ModelError::Element {
            path: self.path.clone(),
            line: el.line,
            element: el.tag.clone(),
            name: el.name().to_string(),
            message: message.into(),
        }
    }

    fn attr<'e>(&self, el: &'e Element, key: &str) -> Result<&'e str, ModelError> {
        el.attribute(key)
            .ok_or_else(|| self.err(el, format!("missing attribute `{key}`")))
    }

    /// A finite number (a NaN or infinity is refused here, naming the URDF line, rather than by
    /// the model validation, which cannot tell which file a value came from).
    fn num(&self, el: &Element, key: &str) -> Result<f64, ModelError> {
        let t = self.attr(el, key)?;
        match t.trim().parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            Ok(_) => Err(self.err(
                el,
                format!("attribute `{key}` = `{t}` is not a finite number"),
            )),
            Err(_) => Err(self.err(el, format!("attribute `{key}` = `{t}` is not a number"))),
        }
    }

    fn vec3(&self, el: &Element, key: &str) -> Result<[f64; 3], ModelError> {
        let t = self.attr(el, key)?;
        let v: Vec<f64> = t
            .split_whitespace()
            .map(|x| x.parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|_| self.err(el, format!("attribute `{key}` = `{t}` is not 3 numbers")))?;
        if v.iter().any(|x| !x.is_finite()) {
            return Err(self.err(
                el,
                format!("attribute `{key}` = `{t}` is not 3 finite numbers"),
            ));
        }
        v.try_into()
            .map_err(|_| self.err(el, format!("attribute `{key}` = `{t}` is not 3 numbers")))
    }

    fn child<'e>(&self, el: &'e Element, tag: &str) -> Result<&'e Element, ModelError> {
        el.child(tag)
            .ok_or_else(|| self.err(el, format!("missing <{tag}>")))
    }

    /// `<origin xyz rpy>` child (identity when absent).
    fn origin(&self, el: &Element) -> Result<([f64; 3], [f64; 3]), ModelError> {
        match el.child("origin") {
            Some(o) => Ok((
                if o.attribute("xyz").is_some() {
                    self.vec3(o, "xyz")?
                } else {
                    [0.0; 3]
                },
                if o.attribute("rpy").is_some() {
                    self.vec3(o, "rpy")?
                } else {
                    [0.0; 3]
                },
            )),
            None => Ok(([0.0; 3], [0.0; 3])),
        }
    }
}

pub(super) fn load(stem: &Path) -> Result<Model, ModelError> {
    let urdf_path = with_ext(stem, "urdf");
    let toml_path = with_ext(stem, "toml");
    let toml_text = read(&toml_path)?;
    let urdf_text = read(&urdf_path)?;
    let tc = TomlCx {
        path: toml_path.clone(),
        text: &toml_text,
    };
    check_param_keys(&tc)?;
    let t: TomlModel =
        formats::toml::parse(&toml_text, &toml_path).map_err(|e| ModelError::Toml {
            path: e.file,
            line: e.line,
            field: e.field.unwrap_or_else(|| "(document)".into()),
            message: e.message,
        })?;
    if t.format != FORMAT {
        return Err(tc.err(
            "format",
            format!("`{}` is not supported (expected `{FORMAT}`)", t.format),
        ));
    }
    let uc = UrdfCx {
        path: urdf_path.clone(),
    };
    let root = xml::parse(&urdf_path, &urdf_text)?;
    if root.tag != "robot" {
        return Err(uc.err(&root, "expected the root element <robot>"));
    }
    let mut links: HashMap<&str, &Element> = HashMap::new();
    let mut urdf_joints: HashMap<&str, &Element> = HashMap::new();
    for c in &root.children {
        let map = match c.tag.as_str() {
            "link" => &mut links,
            "joint" => &mut urdf_joints,
            _ => return Err(uc.err(c, "unsupported element (expected link or joint)")),
        };
        let name = uc.attr(c, "name")?;
        if map.insert(name, c).is_some() {
            return Err(uc.err(c, "name used twice"));
        }
    }
    let s = Sources {
        tc,
        uc,
        t,
        links,
        urdf_joints,
        urdf_path: urdf_path.clone(),
        toml_path: toml_path.clone(),
        root: &root,
    };
    let bodies = load_bodies(&s)?;
    let mut model = load_skeleton(&s, bodies)?;
    load_chains(&s, &mut model)?;
    load_forces(&s, &mut model)?;
    load_contact(&s, &mut model)?;
    check_limits(&s, &model)?;
    model.validate().map_err(|e| e.in_file(toml_path.clone()))?;
    Ok(model)
}

/// Both files of a model, parsed, with their contexts for error messages.
struct Sources<'a> {
    tc: TomlCx<'a>,
    uc: UrdfCx,
    t: TomlModel,
    links: HashMap<&'a str, &'a Element>,
    urdf_joints: HashMap<&'a str, &'a Element>,
    urdf_path: PathBuf,
    toml_path: PathBuf,
    root: &'a Element,
}

fn name_index<'n>(names: impl Iterator<Item = &'n str>) -> HashMap<String, usize> {
    names.enumerate().map(|(i, n)| (n.to_string(), i)).collect()
}

/// Bodies: names and order from the TOML, inertials from the URDF links.
fn load_bodies(s: &Sources<'_>) -> Result<Vec<Body>, ModelError> {
    let Sources {
        tc,
        uc,
        t,
        links,
        urdf_path,
        ..
    } = s;
    // Bodies: names and order from the TOML, inertials from the URDF.
    let mut bodies = Vec::with_capacity(t.bodies.len());
    for (i, name) in t.bodies.iter().enumerate() {
        let link = links.get(name.as_str()).ok_or_else(|| {
            tc.err(
                format!("bodies[{i}]"),
                format!("body `{name}` has no <link> in {}", urdf_path.display()),
            )
        })?;
        let mut body = Body {
            name: name.clone(),
            mass: 0.0,
            mass_center: [0.0; 3],
            inertia: [0.0; 6],
        };
        if let Some(inertial) = link.child("inertial") {
            if i == 0 {
                return Err(uc.err(inertial, "the ground link has no inertial"));
            }
            body.mass_center = uc.origin(inertial)?.0;
            body.mass = uc.num(uc.child(inertial, "mass")?, "value")?;
            let ie = uc.child(inertial, "inertia")?;
            body.inertia = [
                uc.num(ie, "ixx")?,
                uc.num(ie, "iyy")?,
                uc.num(ie, "izz")?,
                uc.num(ie, "ixy")?,
                uc.num(ie, "ixz")?,
                uc.num(ie, "iyz")?,
            ];
        } else if i != 0 {
            return Err(uc.err(link, "missing <inertial> (every body link has one)"));
        }
        bodies.push(body);
    }
    Ok(bodies)
}

/// Coordinates and joint transforms from the TOML (parents, children and frames come later from the
/// URDF); motion types derived as OpenSim does.
fn load_skeleton(s: &Sources<'_>, bodies: Vec<Body>) -> Result<Model, ModelError> {
    let Sources { tc, t, .. } = s;
    // Coordinates (joint indices resolved below).
    let joint_index: HashMap<&str, usize> = t
        .joints
        .iter()
        .enumerate()
        .map(|(i, j)| (j.name.as_str(), i))
        .collect();
    let mut coordinates = Vec::with_capacity(t.coordinates.len());
    for (i, c) in t.coordinates.iter().enumerate() {
        let joint = *joint_index.get(c.joint.as_str()).ok_or_else(|| {
            tc.err(
                format!("coordinates[{i}].joint"),
                format!("joint `{}` does not exist", c.joint),
            )
        })?;
        coordinates.push(Coordinate {
            name: c.name.clone(),
            joint,
            motion_type: super::MotionType::Coupled,
            default_value: c.default_value,
            default_speed: c.default_speed,
            range: c.range,
            clamped: c.clamped,
            locked: c.locked,
        });
    }
    let coord_index: HashMap<&str, usize> = t
        .coordinates
        .iter()
        .enumerate()
        .map(|(i, c)| (c.name.as_str(), i))
        .collect();
    let coord_ref = |field: String, name: &str| -> Result<usize, ModelError> {
        coord_index
            .get(name)
            .copied()
            .ok_or_else(|| tc.err(field, format!("coordinate `{name}` does not exist")))
    };
    // Joints: kinds and transforms from the TOML; parent/child and frames from the URDF chain.
    let mut joints = Vec::with_capacity(t.joints.len());
    for (ji, tj) in t.joints.iter().enumerate() {
        let field = format!("joints.{}", tj.name);
        let own: Vec<usize> = (0..coordinates.len())
            .filter(|&c| coordinates[c].joint == ji)
            .collect();
        let kind = match tj.kind.as_str() {
            "custom" => JointKind::Custom,
            "pin" => JointKind::Pin,
            "weld" => JointKind::Weld,
            "free" => JointKind::Free,
            other => {
                return Err(tc.err(
                    format!("{field}.kind"),
                    format!("`{other}` is not a joint kind (expected custom, pin, weld or free)"),
                ));
            }
        };
        let transform = match kind {
            JointKind::Custom | JointKind::Free => {
                if tj.axes.len() != 6 {
                    return Err(tc.err(
                        format!("{field}.axes"),
                        format!(
                            "expected 6 axes (rotation1..translation3), found {}",
                            tj.axes.len()
                        ),
                    ));
                }
                let mut out = Vec::with_capacity(6);
                for (k, a) in tj.axes.iter().enumerate() {
                    if a.name != crate::osim::AXIS_NAMES[k] {
                        return Err(tc.err(
                            format!("{field}.axes[{k}].name"),
                            format!("expected `{}`", crate::osim::AXIS_NAMES[k]),
                        ));
                    }
                    let coordinates = match &a.coordinate {
                        Some(n) => vec![coord_ref(format!("{field}.axes[{k}].coordinate"), n)?],
                        None => vec![],
                    };
                    out.push(TransformAxis {
                        axis: a.axis,
                        coordinates,
                        function: function_from_toml(&a.function),
                    });
                }
                let mut it = out.into_iter();
                let mut next = || it.next().expect("six axes");
                SpatialTransform {
                    rotations: [next(), next(), next()],
                    translations: [next(), next(), next()],
                }
            }
            JointKind::Pin => {
                if own.len() != 1 {
                    return Err(tc.err(
                        field.clone(),
                        format!(
                            "a pin joint needs exactly one coordinate, found {}",
                            own.len()
                        ),
                    ));
                }
                crate::osim::fixed_axes(JointKind::Pin, Some(own[0]))
            }
            JointKind::Weld => crate::osim::fixed_axes(JointKind::Weld, None),
        };
        joints.push(Joint {
            name: tj.name.clone(),
            kind,
            parent: 0,
            child: 0,
            parent_frame: OffsetFrame::default(),
            child_frame: OffsetFrame::default(),
            transform,
            coordinates: own,
        });
    }
    let mut model = Model {
        name: t.name.clone(),
        gravity: t.gravity,
        bodies,
        joints,
        coordinates,
        muscles: Vec::new(),
        actuators: Vec::new(),
        limit_forces: Vec::new(),
        spring_forces: Vec::new(),
        contact_geometry: Vec::new(),
        contact_forces: Vec::new(),
    };
    for c in 0..model.coordinates.len() {
        let j = model.coordinates[c].joint;
        model.coordinates[c].motion_type = crate::osim::motion_type(&model.joints[j].transform, c);
    }
    Ok(model)
}

/// Walks each joint's URDF chain: parent and child bodies, parent and child frames; checks that the
/// chain has the stages the TOML transform implies and that no URDF joint or link is unexplained.
fn load_chains(s: &Sources<'_>, model: &mut Model) -> Result<(), ModelError> {
    let Sources {
        tc,
        uc,
        urdf_joints,
        urdf_path,
        toml_path,
        root,
        ..
    } = s;
    let body_index = name_index(model.bodies.iter().map(|b| b.name.as_str()));
    // Walk each joint's URDF chain.
    let mut expected_links: Vec<String> = model.bodies.iter().map(|b| b.name.clone()).collect();
    let mut seen_joints = 0;
    for ji in 0..model.joints.len() {
        // The child frame is needed to know whether a `J_child_frame` stage exists: read it first.
        let name = model.joints[ji].name.clone();
        let cf_name = format!("{name}_child_frame");
        if let Some(el) = urdf_joints.get(cf_name.as_str()) {
            let (xyz, rpy) = uc.origin(el)?;
            model.joints[ji].child_frame = frame_from_inverse(xyz, rpy);
            if model.joints[ji].child_frame == OffsetFrame::default() {
                return Err(uc.err(
                    el,
                    "an identity child frame is written without a child-frame joint",
                ));
            }
        }
        // Child: the last stage's child link; set provisionally so chain() can name it, then check.
        let stages = {
            let mut probe = model.joints[ji].clone();
            probe.child = 0;
            chain(model, &probe)
        };
        let first = urdf_joints.get(stages[0].joint.as_str()).ok_or_else(|| {
            tc.err(
                format!("joints.{name}"),
                format!(
                    "joint has no <joint name=\"{}\"> in {}",
                    stages[0].joint,
                    urdf_path.display()
                ),
            )
        })?;
        let parent_link = uc.attr(uc.child(first, "parent")?, "link")?;
        let parent = *body_index
            .get(parent_link)
            .ok_or_else(|| uc.err(first, format!("parent link `{parent_link}` is not a body")))?;
        let (xyz, rpy) = uc.origin(first)?;
        model.joints[ji].parent = parent;
        model.joints[ji].parent_frame = OffsetFrame {
            translation: xyz,
            orientation: body_xyz_from_rpy(rpy),
        };
        let mut prev = parent_link.to_string();
        for (n, st) in stages.iter().enumerate() {
            let el = urdf_joints.get(st.joint.as_str()).ok_or_else(|| {
                tc.err(
                    format!("joints.{name}"),
                    format!(
                        "expected URDF joint `{}` in {}",
                        st.joint,
                        urdf_path.display()
                    ),
                )
            })?;
            seen_joints += 1;
            let jtype = uc.attr(el, "type")?;
            if jtype != st.kind {
                return Err(uc.err(
                    el,
                    format!(
                        "type `{jtype}` disagrees with the TOML (expected `{}`)",
                        st.kind
                    ),
                ));
            }
            let p = uc.attr(uc.child(el, "parent")?, "link")?;
            if p != prev {
                return Err(uc.err(
                    el,
                    format!("parent link `{p}` breaks the chain (expected `{prev}`)"),
                ));
            }
            let c = uc.attr(uc.child(el, "child")?, "link")?;
            if n + 1 < stages.len() {
                if c != st.child {
                    return Err(uc.err(el, format!("child link `{c}` (expected `{}`)", st.child)));
                }
                expected_links.push(c.to_string());
            } else {
                let child = *body_index
                    .get(c)
                    .ok_or_else(|| uc.err(el, format!("child link `{c}` is not a body")))?;
                model.joints[ji].child = child;
            }
            if st.kind != "fixed" {
                let axis = uc.vec3(uc.child(el, "axis")?, "xyz")?;
                if axis != st.axis {
                    return Err(uc.err(
                        el,
                        format!(
                            "axis {} disagrees with the TOML ({})",
                            fmt3(axis),
                            fmt3(st.axis)
                        ),
                    ));
                }
            }
            prev = c.to_string();
        }
    }
    if seen_joints != urdf_joints.len() {
        return Err(ModelError::Toml {
            path: toml_path.clone(),
            line: None,
            field: "joints".into(),
            message: format!(
                "{} has {} URDF joints but the TOML's joints explain {seen_joints}",
                urdf_path.display(),
                urdf_joints.len()
            ),
        });
    }
    if let Some(l) = root.children.iter().filter(|c| c.tag == "link").find(|c| {
        !expected_links
            .iter()
            .any(|e| Some(e.as_str()) == c.attribute("name"))
    }) {
        return Err(uc.err(
            l,
            "link is neither a TOML body nor an intermediate link of a joint chain",
        ));
    }
    Ok(())
}

/// Muscles, actuators, limit forces and springs from the TOML.
fn load_forces(s: &Sources<'_>, model: &mut Model) -> Result<(), ModelError> {
    let Sources { tc, t, .. } = s;
    let body_index = name_index(model.bodies.iter().map(|b| b.name.as_str()));
    let coord_index = name_index(model.coordinates.iter().map(|c| c.name.as_str()));
    let body_ref = |field: String, name: &str| -> Result<usize, ModelError> {
        body_index
            .get(name)
            .copied()
            .ok_or_else(|| tc.err(field, format!("body `{name}` does not exist")))
    };
    let coord_ref = |field: String, name: &str| -> Result<usize, ModelError> {
        coord_index
            .get(name)
            .copied()
            .ok_or_else(|| tc.err(field, format!("coordinate `{name}` does not exist")))
    };
    // Muscles.
    for (i, mu) in t.muscles.iter().enumerate() {
        let field = format!("muscles.{}", mu.name);
        let params = mu.params;
        let mut path = Vec::with_capacity(mu.path.len());
        for (k, p) in mu.path.iter().enumerate() {
            let pf = format!("{field}.path[{k}]");
            let body = body_ref(format!("{pf}.body"), &p.body)?;
            let need_loc = || {
                p.location
                    .ok_or_else(|| tc.err(format!("{pf}.location"), "missing (expected [x, y, z])"))
            };
            let kind = match p.kind.as_str() {
                "fixed" => PathPointKind::Fixed {
                    location: need_loc()?,
                },
                "conditional" => PathPointKind::Conditional {
                    location: need_loc()?,
                    coordinate: coord_ref(
                        format!("{pf}.coordinate"),
                        p.coordinate
                            .as_deref()
                            .ok_or_else(|| tc.err(format!("{pf}.coordinate"), "missing"))?,
                    )?,
                    range: p.range.ok_or_else(|| {
                        tc.err(format!("{pf}.range"), "missing (expected [min, max])")
                    })?,
                },
                "moving" => {
                    let comp = |axis: &str,
                                m: &Option<TomlMoving>|
                     -> Result<MovingComponent, ModelError> {
                        let m = m.as_ref().ok_or_else(|| {
                            tc.err(
                                format!("{pf}.{axis}"),
                                "missing (expected { coordinate, function })",
                            )
                        })?;
                        Ok(MovingComponent {
                            coordinate: coord_ref(
                                format!("{pf}.{axis}.coordinate"),
                                &m.coordinate,
                            )?,
                            function: function_from_toml(&m.function),
                        })
                    };
                    PathPointKind::Moving {
                        components: [comp("x", &p.x)?, comp("y", &p.y)?, comp("z", &p.z)?],
                    }
                }
                other => {
                    return Err(tc.err(
                        format!("{pf}.kind"),
                        format!("`{other}` (expected fixed, conditional or moving)"),
                    ));
                }
            };
            path.push(PathPoint {
                name: p.name.clone(),
                body,
                kind,
            });
        }
        let _ = i;
        model.muscles.push(Muscle {
            name: mu.name.clone(),
            params,
            min_control: mu.min_control,
            max_control: mu.max_control,
            path,
        });
    }
    for a in &t.actuators {
        let field = format!("actuators.{}", a.name);
        model.actuators.push(CoordinateActuator {
            name: a.name.clone(),
            coordinate: coord_ref(format!("{field}.coordinate"), &a.coordinate)?,
            params: a.params.clone(),
        });
    }
    for l in &t.limit_forces {
        let field = format!("limit_forces.{}", l.name);
        model.limit_forces.push(CoordinateLimitForce {
            name: l.name.clone(),
            coordinate: coord_ref(format!("{field}.coordinate"), &l.coordinate)?,
            params: l.params,
        });
    }
    for s in &t.spring_forces {
        model.spring_forces.push(SpringGeneralizedForce {
            name: s.name.clone(),
            coordinate: coord_ref(
                format!("spring_forces.{}.coordinate", s.name),
                &s.coordinate,
            )?,
            stiffness: s.stiffness,
            rest_length: s.rest_length,
            viscosity: s.viscosity,
        });
    }
    Ok(())
}

/// Contact geometry (half-spaces from the TOML, spheres from the URDF collisions) and Hunt–Crossley
/// forces.
fn load_contact(s: &Sources<'_>, model: &mut Model) -> Result<(), ModelError> {
    let Sources {
        tc,
        uc,
        t,
        links,
        urdf_path,
        ..
    } = s;
    let body_index = name_index(model.bodies.iter().map(|b| b.name.as_str()));
    let body_ref = |field: String, name: &str| -> Result<usize, ModelError> {
        body_index
            .get(name)
            .copied()
            .ok_or_else(|| tc.err(field, format!("body `{name}` does not exist")))
    };
    // Contact geometry: half-spaces from the TOML, spheres from the URDF collisions.
    let mut spheres: HashMap<String, (usize, &Element)> = HashMap::new();
    for (bi, b) in t.bodies.iter().enumerate() {
        if let Some(link) = links.get(b.as_str()) {
            for c in link.children.iter().filter(|c| c.tag == "collision") {
                let name = uc.attr(c, "name")?;
                if spheres.insert(name.to_string(), (bi, c)).is_some() {
                    return Err(uc.err(c, "collision name used twice"));
                }
            }
        }
    }
    for g in &t.contact_geometry {
        let field = format!("contact_geometry.{}", g.name);
        let geometry = match g.shape.as_str() {
            "sphere" => {
                let (body, c) = spheres.remove(&g.name).ok_or_else(|| {
                    tc.err(
                        field.clone(),
                        format!(
                            "sphere has no <collision name=\"{}\"> in {}",
                            g.name,
                            urdf_path.display()
                        ),
                    )
                })?;
                let (xyz, rpy) = uc.origin(c)?;
                let sphere = uc.child(uc.child(c, "geometry")?, "sphere")?;
                ContactGeometry {
                    name: g.name.clone(),
                    body,
                    frame: OffsetFrame {
                        translation: xyz,
                        orientation: body_xyz_from_rpy(rpy),
                    },
                    shape: ContactShape::Sphere {
                        radius: uc.num(sphere, "radius")?,
                    },
                }
            }
            "half_space" => ContactGeometry {
                name: g.name.clone(),
                body: body_ref(
                    format!("{field}.body"),
                    g.body
                        .as_deref()
                        .ok_or_else(|| tc.err(format!("{field}.body"), "missing"))?,
                )?,
                frame: OffsetFrame {
                    translation: g
                        .location
                        .ok_or_else(|| tc.err(format!("{field}.location"), "missing"))?,
                    orientation: g
                        .orientation
                        .ok_or_else(|| tc.err(format!("{field}.orientation"), "missing"))?,
                },
                shape: ContactShape::HalfSpace,
            },
            other => {
                return Err(tc.err(
                    format!("{field}.shape"),
                    format!("`{other}` (expected sphere or half_space)"),
                ));
            }
        };
        model.contact_geometry.push(geometry);
    }
    if let Some((name, (_, c))) = spheres.iter().next() {
        return Err(uc.err(
            c,
            format!("collision `{name}` is not listed in the TOML's contact_geometry"),
        ));
    }
    for h in &t.contact_forces {
        let field = format!("contact_forces.{}", h.name);
        let mut contacts = Vec::new();
        for (k, c) in h.contacts.iter().enumerate() {
            let mut geometry = Vec::new();
            for n in &c.geometry {
                geometry.push(
                    model
                        .contact_geometry
                        .iter()
                        .position(|g| &g.name == n)
                        .ok_or_else(|| {
                            tc.err(
                                format!("{field}.contacts[{k}].geometry"),
                                format!("geometry `{n}` does not exist"),
                            )
                        })?,
                );
            }
            contacts.push(ContactParameters {
                geometry,
                params: c.params,
            });
        }
        model.contact_forces.push(HuntCrossleyForce {
            name: h.name.clone(),
            contacts,
        });
    }
    Ok(())
}

/// URDF limits of identity stages must equal the TOML coordinate ranges.
fn check_limits(s: &Sources<'_>, model: &Model) -> Result<(), ModelError> {
    let Sources {
        uc, urdf_joints, ..
    } = s;
    // URDF limits of identity stages must equal the TOML coordinate ranges.
    for j in &model.joints {
        for st in chain(model, j) {
            let Some(k) = st.axis_index else { continue };
            let a = axes(&j.transform)[k];
            let (Some(&c), true) = (
                a.coordinates.first(),
                a.function
                    == Function::Linear {
                        slope: 1.0,
                        intercept: 0.0,
                    },
            ) else {
                continue;
            };
            let el = urdf_joints[st.joint.as_str()];
            let limit = uc.child(el, "limit")?;
            let range = [uc.num(limit, "lower")?, uc.num(limit, "upper")?];
            if range != model.coordinates[c].range {
                return Err(uc.err(
                    limit,
                    format!(
                        "limit [{}, {}] disagrees with the TOML range of `{}`",
                        range[0], range[1], model.coordinates[c].name
                    ),
                ));
            }
        }
    }
    Ok(())
}
