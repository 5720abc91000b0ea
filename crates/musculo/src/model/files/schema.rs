//! The TOML schema of `<stem>.toml` (serde structs keyed by OpenSim names) and the model → TOML
//! conversion.

use super::*;

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct TomlModel {
    pub(super) format: String,
    pub(super) name: String,
    pub(super) gravity: [f64; 3],
    pub(super) bodies: Vec<String>,
    pub(super) joints: Vec<TomlJoint>,
    pub(super) coordinates: Vec<TomlCoordinate>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub(super) muscles: Vec<TomlMuscle>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub(super) actuators: Vec<TomlActuator>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub(super) limit_forces: Vec<TomlLimitForce>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub(super) spring_forces: Vec<TomlSpring>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub(super) contact_geometry: Vec<TomlGeometry>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub(super) contact_forces: Vec<TomlHuntCrossley>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct TomlJoint {
    pub(super) name: String,
    /// custom | pin | weld | free
    pub(super) kind: String,
    /// rotation1..3, translation1..3 (custom and free joints only).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub(super) axes: Vec<TomlAxis>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct TomlAxis {
    pub(super) name: String,
    pub(super) axis: [f64; 3],
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) coordinate: Option<String>,
    pub(super) function: TomlFunction,
}

#[derive(Serialize, Deserialize, Clone)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub(super) enum TomlFunction {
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
pub(super) struct TomlCoordinate {
    pub(super) name: String,
    pub(super) joint: String,
    pub(super) default_value: f64,
    pub(super) default_speed: f64,
    pub(super) range: [f64; 2],
    pub(super) clamped: bool,
    pub(super) locked: bool,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct TomlMuscle {
    pub(super) name: String,
    pub(super) min_control: f64,
    pub(super) max_control: f64,
    pub(super) params: ThelenParams,
    pub(super) path: Vec<TomlPathPoint>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct TomlPathPoint {
    pub(super) name: String,
    pub(super) body: String,
    /// fixed | conditional | moving
    pub(super) kind: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) location: Option<[f64; 3]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) coordinate: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) range: Option<[f64; 2]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) x: Option<TomlMoving>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) y: Option<TomlMoving>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) z: Option<TomlMoving>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct TomlMoving {
    pub(super) coordinate: String,
    pub(super) function: TomlFunction,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct TomlActuator {
    pub(super) name: String,
    pub(super) coordinate: String,
    pub(super) params: CoordinateActuatorParams,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct TomlLimitForce {
    pub(super) name: String,
    pub(super) coordinate: String,
    pub(super) params: CoordinateLimitParams,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct TomlSpring {
    pub(super) name: String,
    pub(super) coordinate: String,
    pub(super) stiffness: f64,
    pub(super) rest_length: f64,
    pub(super) viscosity: f64,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct TomlGeometry {
    pub(super) name: String,
    /// sphere (geometry in the URDF) | half_space
    pub(super) shape: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) body: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) location: Option<[f64; 3]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) orientation: Option<[f64; 3]>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct TomlHuntCrossley {
    pub(super) name: String,
    pub(super) contacts: Vec<TomlContact>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct TomlContact {
    pub(super) geometry: Vec<String>,
    pub(super) params: HuntCrossleyParams,
}

pub(super) fn function_to_toml(f: &Function) -> TomlFunction {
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

pub(super) fn function_from_toml(f: &TomlFunction) -> Function {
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

pub(super) fn kind_name(k: JointKind) -> &'static str {
    match k {
        JointKind::Custom => "custom",
        JointKind::Pin => "pin",
        JointKind::Weld => "weld",
        JointKind::Free => "free",
    }
}

pub(super) fn to_value<T: Serialize>(v: &T) -> toml::Value {
    toml::Value::try_from(v).expect("parameter structs serialize to TOML")
}

pub(super) fn to_toml(m: &Model) -> TomlModel {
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

pub(super) fn axes(t: &SpatialTransform) -> [&TransformAxis; 6] {
    [
        &t.rotations[0],
        &t.rotations[1],
        &t.rotations[2],
        &t.translations[0],
        &t.translations[1],
        &t.translations[2],
    ]
}
