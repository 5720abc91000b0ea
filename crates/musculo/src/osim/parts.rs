//! Parts shared by the OpenSim 3 and 4 readers: functions, the `ForceSet` (muscles, actuators, limit
//! forces, springs, Hunt–Crossley forces) and the `ContactGeometrySet`. The dialects differ only in how
//! a path point names its body and coordinate ([`Dialect`]).

use crate::forces::{
    ActuatorActivation, CoordinateActuatorParams, CoordinateLimitParams, HuntCrossleyParams,
};
use crate::model::{
    BodyIndex, ContactGeometry, ContactParameters, ContactShape, CoordinateActuator,
    CoordinateIndex, CoordinateLimitForce, Function, HuntCrossleyForce, Model, ModelError,
    MotionType, MovingComponent, Muscle, OffsetFrame, PathPoint, PathPointKind,
    SpringGeneralizedForce,
};
use crate::muscle::ThelenParams;

use super::Cx;
use super::xml::Element;

/// Which OpenSim file format is being read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Dialect {
    /// OpenSim 3.x, with the document `Version`.
    V3(u32),
    /// OpenSim 4.x.
    V4,
}

/// Element names of the supported functions.
const FUNCTIONS: &[&str] = &[
    "LinearFunction",
    "Constant",
    "SimmSpline",
    "MultiplierFunction",
];

/// Reads one function element (`LinearFunction`, `Constant`, `SimmSpline` or `MultiplierFunction`).
pub(crate) fn read_function(cx: &Cx, el: &Element) -> Result<Function, ModelError> {
    match el.tag.as_str() {
        "LinearFunction" => {
            cx.check_children(el, &["coefficients"])?;
            let [slope, intercept] = cx.array::<2>(cx.req(el, "coefficients")?)?;
            Ok(Function::Linear { slope, intercept })
        }
        "Constant" => {
            cx.check_children(el, &["value"])?;
            Ok(Function::Constant(cx.f64_or(el, "value", 0.0)?))
        }
        "SimmSpline" => {
            cx.check_children(el, &["x", "y"])?;
            let x = cx.numbers(cx.req(el, "x")?)?;
            let y = cx.numbers(cx.req(el, "y")?)?;
            if x.len() != y.len() || x.len() < 2 {
                return Err(cx.err(
                    el,
                    &format!(
                        "expected x and y of equal length >= 2, found {} and {}",
                        x.len(),
                        y.len()
                    ),
                ));
            }
            Ok(Function::SimmSpline { x, y })
        }
        "MultiplierFunction" => {
            cx.check_children(
                el,
                &["function", "scale"]
                    .iter()
                    .chain(FUNCTIONS)
                    .copied()
                    .collect::<Vec<_>>(),
            )?;
            let scale = cx.f64_or(el, "scale", 1.0)?;
            let inner = match cx.opt(el, "function")? {
                Some(wrapper) => read_wrapped_function(cx, wrapper)?,
                None => read_named_function(cx, el)?,
            };
            Ok(Function::Multiplier {
                scale,
                inner: Box::new(inner),
            })
        }
        _ => Err(cx.err(
            el,
            &format!(
                "unsupported function type (expected one of: {})",
                FUNCTIONS.join(", ")
            ),
        )),
    }
}

/// The single function element inside a wrapper such as `<function>` or `<x_location>`.
pub(crate) fn read_wrapped_function(cx: &Cx, wrapper: &Element) -> Result<Function, ModelError> {
    match wrapper.children.as_slice() {
        [f] => read_function(cx, f),
        _ => Err(cx.err(
            wrapper,
            &format!(
                "expected exactly one function element, found {}",
                wrapper.children.len()
            ),
        )),
    }
}

/// The child function element with attribute `name="function"` (OpenSim 4 style); the only function
/// child if none is named.
pub(crate) fn read_named_function(cx: &Cx, el: &Element) -> Result<Function, ModelError> {
    let candidates: Vec<&Element> = el
        .children
        .iter()
        .filter(|c| FUNCTIONS.contains(&c.tag.as_str()) || c.name() == "function")
        .collect();
    match candidates.as_slice() {
        [f] => read_function(cx, f),
        [] => Err(cx.err(el, "missing function (expected LinearFunction, Constant, SimmSpline or MultiplierFunction)")),
        _ => Err(cx.err(el, "more than one function given")),
    }
}

/// Looks up a body by name (`ground` is body 0).
fn body_by_name(cx: &Cx, model: &Model, el: &Element, name: &str) -> Result<BodyIndex, ModelError> {
    model
        .body_index(name)
        .ok_or_else(|| cx.err(el, &format!("body `{name}` does not exist")))
}

/// Resolves an OpenSim 4 frame path (`/ground`, `/bodyset/<body>`) to a body.
pub(crate) fn body_by_path(
    cx: &Cx,
    model: &Model,
    el: &Element,
    path: &str,
) -> Result<BodyIndex, ModelError> {
    let name = if path == "/ground" || path == "ground" {
        "ground"
    } else if let Some(rest) = path.strip_prefix("/bodyset/") {
        rest
    } else {
        return Err(cx.err(
            el,
            &format!("frame `{path}` is not supported (expected /ground or /bodyset/<body>)"),
        ));
    };
    body_by_name(cx, model, el, name)
}

/// Resolves a coordinate reference: a name, or an OpenSim 4 path `/jointset/<joint>/<coordinate>`
/// (the joint must own the coordinate).
fn coordinate_ref(
    cx: &Cx,
    model: &Model,
    el: &Element,
    text: &str,
) -> Result<CoordinateIndex, ModelError> {
    let (joint, name) = match text.rsplit_once('/') {
        Some((head, name)) => (head.strip_prefix("/jointset/"), name),
        None => (None, text),
    };
    if text.contains('/') && joint.is_none() {
        return Err(cx.err(el, &format!("coordinate path `{text}` is not supported (expected /jointset/<joint>/<coordinate>)")));
    }
    let c = model
        .coordinate_index(name)
        .ok_or_else(|| cx.err(el, &format!("coordinate `{name}` does not exist")))?;
    if let Some(joint) = joint
        && model.joints[model.coordinates[c].joint].name != joint
    {
        return Err(cx.err(
            el,
            &format!("coordinate `{name}` does not belong to joint `{joint}`"),
        ));
    }
    Ok(c)
}

/// Reads the `ForceSet` into `model`.
pub(crate) fn read_force_set(
    cx: &Cx,
    model: &mut Model,
    set: &Element,
    dialect: Dialect,
) -> Result<(), ModelError> {
    for f in cx.objects(set)? {
        match f.tag.as_str() {
            "Thelen2003Muscle" => {
                let m = read_muscle(cx, model, f, dialect)?;
                model.muscles.push(m);
            }
            "CoordinateActuator" | "ActivationCoordinateActuator" => {
                let a = read_actuator(cx, model, f)?;
                model.actuators.push(a);
            }
            "CoordinateLimitForce" => {
                let l = read_limit_force(cx, model, f)?;
                model.limit_forces.push(l);
            }
            "SpringGeneralizedForce" => {
                cx.check_children(
                    f,
                    &[
                        "appliesForce",
                        "isDisabled",
                        "coordinate",
                        "stiffness",
                        "rest_length",
                        "viscosity",
                    ],
                )?;
                cx.require_enabled(f)?;
                let coordinate = coordinate_ref(cx, model, f, cx.req_text(f, "coordinate")?)?;
                model.spring_forces.push(SpringGeneralizedForce {
                    name: f.name().to_string(),
                    coordinate,
                    stiffness: cx.f64_or(f, "stiffness", 0.0)?,
                    rest_length: cx.f64_or(f, "rest_length", 0.0)?,
                    viscosity: cx.f64_or(f, "viscosity", 0.0)?,
                });
            }
            "HuntCrossleyForce" => {
                // Geometry is read after forces; resolve names later.
                pending_hunt_crossley(cx, f)?;
            }
            _ => {
                return Err(cx.err(
                    f,
                    "unsupported force (expected Thelen2003Muscle, CoordinateActuator, ActivationCoordinateActuator, \
                     CoordinateLimitForce, SpringGeneralizedForce or HuntCrossleyForce)",
                ));
            }
        }
    }
    Ok(())
}

fn pending_hunt_crossley(cx: &Cx, f: &Element) -> Result<(), ModelError> {
    cx.check_children(
        f,
        &[
            "appliesForce",
            "isDisabled",
            "HuntCrossleyForce::ContactParametersSet",
            "transition_velocity",
        ],
    )?;
    cx.require_enabled(f)
}

/// Reads the `HuntCrossleyForce`s of the force set (after contact geometry is known).
pub(crate) fn read_hunt_crossley(
    cx: &Cx,
    model: &mut Model,
    set: &Element,
) -> Result<(), ModelError> {
    for f in cx
        .objects(set)?
        .iter()
        .filter(|f| f.tag == "HuntCrossleyForce")
    {
        let transition_velocity = cx.f64_or(f, "transition_velocity", 0.01)?;
        let mut contacts = Vec::new();
        if let Some(params_set) = cx.opt(f, "HuntCrossleyForce::ContactParametersSet")? {
            for p in cx.objects(params_set)? {
                if p.tag != "HuntCrossleyForce::ContactParameters" {
                    return Err(cx.err(
                        p,
                        "unsupported element (expected HuntCrossleyForce::ContactParameters)",
                    ));
                }
                cx.check_children(
                    p,
                    &[
                        "geometry",
                        "stiffness",
                        "dissipation",
                        "static_friction",
                        "dynamic_friction",
                        "viscous_friction",
                    ],
                )?;
                let mut geometry = Vec::new();
                let names = cx.opt_text(p, "geometry")?.unwrap_or("");
                for n in names.split_whitespace() {
                    let g = model
                        .contact_geometry
                        .iter()
                        .position(|g| g.name == n)
                        .ok_or_else(|| {
                            cx.err(p, &format!("contact geometry `{n}` does not exist"))
                        })?;
                    geometry.push(g);
                }
                contacts.push(ContactParameters {
                    geometry,
                    params: HuntCrossleyParams {
                        stiffness: cx.f64_or(p, "stiffness", 0.0)?,
                        dissipation: cx.f64_or(p, "dissipation", 0.0)?,
                        static_friction: cx.f64_or(p, "static_friction", 0.0)?,
                        dynamic_friction: cx.f64_or(p, "dynamic_friction", 0.0)?,
                        viscous_friction: cx.f64_or(p, "viscous_friction", 0.0)?,
                        transition_velocity,
                    },
                });
            }
        }
        model.contact_forces.push(HuntCrossleyForce {
            name: f.name().to_string(),
            contacts,
        });
    }
    Ok(())
}

/// Reads a `Thelen2003Muscle`.
fn read_muscle(
    cx: &Cx,
    model: &Model,
    f: &Element,
    dialect: Dialect,
) -> Result<Muscle, ModelError> {
    cx.check_children(
        f,
        &[
            "appliesForce",
            "isDisabled",
            "components",
            "min_control",
            "max_control",
            "GeometryPath",
            "optimal_force",
            "max_isometric_force",
            "optimal_fiber_length",
            "tendon_slack_length",
            "pennation_angle_at_optimal",
            "max_contraction_velocity",
            "ignore_tendon_compliance",
            "ignore_activation_dynamics",
            "default_activation",
            "default_fiber_length",
            "FmaxTendonStrain",
            "FmaxMuscleStrain",
            "KshapeActive",
            "KshapePassive",
            "Af",
            "Flen",
            "fv_linear_extrap_threshold",
            "maximum_pennation_angle",
            "activation_time_constant",
            "deactivation_time_constant",
            "minimum_activation",
        ],
    )?;
    cx.require_enabled(f)?;
    require_no_components(cx, f)?;
    for flag in ["ignore_tendon_compliance", "ignore_activation_dynamics"] {
        if cx.opt_bool(f, flag)? == Some(true) {
            return Err(cx.err(f, &format!("{flag} true is not supported (expected false)")));
        }
    }
    let d = ThelenParams::OPENSIM_DEFAULTS;
    let params = ThelenParams {
        max_isometric_force: cx.req_f64(f, "max_isometric_force")?,
        optimal_fiber_length: cx.req_f64(f, "optimal_fiber_length")?,
        tendon_slack_length: cx.req_f64(f, "tendon_slack_length")?,
        pennation_angle_at_optimal: cx.f64_or(
            f,
            "pennation_angle_at_optimal",
            d.pennation_angle_at_optimal,
        )?,
        max_contraction_velocity: cx.f64_or(
            f,
            "max_contraction_velocity",
            d.max_contraction_velocity,
        )?,
        activation_time_constant: cx.f64_or(
            f,
            "activation_time_constant",
            d.activation_time_constant,
        )?,
        deactivation_time_constant: cx.f64_or(
            f,
            "deactivation_time_constant",
            d.deactivation_time_constant,
        )?,
        fmax_tendon_strain: cx.f64_or(f, "FmaxTendonStrain", d.fmax_tendon_strain)?,
        fmax_muscle_strain: cx.f64_or(f, "FmaxMuscleStrain", d.fmax_muscle_strain)?,
        kshape_active: cx.f64_or(f, "KshapeActive", d.kshape_active)?,
        kshape_passive: cx.f64_or(f, "KshapePassive", d.kshape_passive)?,
        af: cx.f64_or(f, "Af", d.af)?,
        flen: cx.f64_or(f, "Flen", d.flen)?,
        fv_linear_extrap_threshold: cx.f64_or(
            f,
            "fv_linear_extrap_threshold",
            d.fv_linear_extrap_threshold,
        )?,
        maximum_pennation_angle: cx.f64_or(
            f,
            "maximum_pennation_angle",
            d.maximum_pennation_angle,
        )?,
        minimum_activation: cx.f64_or(f, "minimum_activation", d.minimum_activation)?,
        default_activation: cx.f64_or(f, "default_activation", d.default_activation)?,
    };
    let mut min_control = cx.opt_f64(f, "min_control")?;
    let mut max_control = cx.opt_f64(f, "max_control")?;
    if let Dialect::V3(version) = dialect {
        // opensim-core Muscle::updateFromXMLNode, versionNumber < 30513.
        if version < 30513 {
            min_control = min_control.filter(|&v| v != 0.0);
            max_control = max_control.filter(|&v| v != 1.0);
        }
    }
    let path_el = cx.req(f, "GeometryPath")?;
    Ok(Muscle {
        name: f.name().to_string(),
        params,
        min_control: min_control.unwrap_or(params.minimum_activation),
        max_control: max_control.unwrap_or(1.0),
        path: read_path(cx, model, path_el, dialect)?,
    })
}

fn require_no_components(cx: &Cx, f: &Element) -> Result<(), ModelError> {
    if let Some(c) = cx.opt(f, "components")?
        && let Some(first) = c.children.first()
    {
        return Err(cx.err(
            first,
            "unsupported subcomponent (expected <components> to be empty)",
        ));
    }
    Ok(())
}

/// Reads a `GeometryPath` (no wrapping).
fn read_path(
    cx: &Cx,
    model: &Model,
    path_el: &Element,
    dialect: Dialect,
) -> Result<Vec<PathPoint>, ModelError> {
    cx.check_children(path_el, &["PathPointSet", "PathWrapSet", "components"])?;
    if let Some(wrap) = cx.opt(path_el, "PathWrapSet")? {
        cx.require_empty_set(wrap)?;
    }
    let points = cx.req(path_el, "PathPointSet")?;
    let mut path = Vec::new();
    for p in cx.objects(points)? {
        let body_of = |p: &Element| -> Result<BodyIndex, ModelError> {
            match dialect {
                Dialect::V4 => body_by_path(cx, model, p, cx.req_text(p, "socket_parent_frame")?),
                Dialect::V3(_) => body_by_name(cx, model, p, cx.req_text(p, "body")?),
            }
        };
        let location = |p: &Element| -> Result<[f64; 3], ModelError> {
            cx.opt_vec3(p, "location")?
                .ok_or_else(|| cx.err(p, "missing <location>"))
        };
        let kind = match p.tag.as_str() {
            "PathPoint" => {
                cx.check_children(p, &["socket_parent_frame", "body", "location"])?;
                PathPointKind::Fixed {
                    location: location(p)?,
                }
            }
            "ConditionalPathPoint" => {
                cx.check_children(
                    p,
                    &[
                        "socket_parent_frame",
                        "body",
                        "location",
                        "socket_coordinate",
                        "coordinate",
                        "range",
                    ],
                )?;
                let coord_tag = if dialect == Dialect::V4 {
                    "socket_coordinate"
                } else {
                    "coordinate"
                };
                let coordinate = coordinate_ref(cx, model, p, cx.req_text(p, coord_tag)?)?;
                PathPointKind::Conditional {
                    location: location(p)?,
                    coordinate,
                    range: cx.array::<2>(cx.req(p, "range")?)?,
                }
            }
            "MovingPathPoint" => {
                cx.check_children(
                    p,
                    &[
                        "socket_parent_frame",
                        "body",
                        "location",
                        "socket_x_coordinate",
                        "socket_y_coordinate",
                        "socket_z_coordinate",
                        "x_coordinate",
                        "y_coordinate",
                        "z_coordinate",
                        "x_location",
                        "y_location",
                        "z_location",
                    ],
                )?;
                let component = |axis: &str| -> Result<MovingComponent, ModelError> {
                    let coord_tag = if dialect == Dialect::V4 {
                        format!("socket_{axis}_coordinate")
                    } else {
                        format!("{axis}_coordinate")
                    };
                    let coordinate = coordinate_ref(cx, model, p, cx.req_text(p, &coord_tag)?)?;
                    let function =
                        read_wrapped_function(cx, cx.req(p, &format!("{axis}_location"))?)?;
                    Ok(MovingComponent {
                        coordinate,
                        function,
                    })
                };
                PathPointKind::Moving {
                    components: [component("x")?, component("y")?, component("z")?],
                }
            }
            _ => {
                return Err(cx.err(p, "unsupported path point (expected PathPoint, ConditionalPathPoint or MovingPathPoint)"));
            }
        };
        path.push(PathPoint {
            name: p.name().to_string(),
            body: body_of(p)?,
            kind,
        });
    }
    Ok(path)
}

/// Reads a `CoordinateActuator` or `ActivationCoordinateActuator`.
fn read_actuator(cx: &Cx, model: &Model, f: &Element) -> Result<CoordinateActuator, ModelError> {
    let activated = f.tag == "ActivationCoordinateActuator";
    let mut allowed = vec![
        "appliesForce",
        "isDisabled",
        "components",
        "min_control",
        "max_control",
        "coordinate",
        "optimal_force",
    ];
    if activated {
        allowed.extend(["activation_time_constant", "default_activation"]);
    }
    cx.check_children(f, &allowed)?;
    cx.require_enabled(f)?;
    require_no_components(cx, f)?;
    let coordinate = coordinate_ref(cx, model, f, cx.req_text(f, "coordinate")?)?;
    let activation = if activated {
        // ActivationCoordinateActuator::constructProperties: tau 0.01 s, default_activation 0.5.
        Some(ActuatorActivation {
            activation_time_constant: cx.f64_or(f, "activation_time_constant", 0.01)?,
            default_activation: cx.f64_or(f, "default_activation", 0.5)?,
        })
    } else {
        None
    };
    Ok(CoordinateActuator {
        name: f.name().to_string(),
        coordinate,
        params: CoordinateActuatorParams {
            optimal_force: cx.f64_or(f, "optimal_force", 1.0)?,
            min_control: cx.f64_or(f, "min_control", f64::NEG_INFINITY)?,
            max_control: cx.f64_or(f, "max_control", f64::INFINITY)?,
            activation,
        },
    })
}

/// Reads a `CoordinateLimitForce`, converting degrees to radians for rotational coordinates.
fn read_limit_force(
    cx: &Cx,
    model: &Model,
    f: &Element,
) -> Result<CoordinateLimitForce, ModelError> {
    cx.check_children(
        f,
        &[
            "appliesForce",
            "isDisabled",
            "coordinate",
            "upper_stiffness",
            "upper_limit",
            "lower_stiffness",
            "lower_limit",
            "damping",
            "transition",
            "compute_dissipation_energy",
        ],
    )?;
    cx.require_enabled(f)?;
    let coordinate = coordinate_ref(cx, model, f, cx.req_text(f, "coordinate")?)?;
    // CoordinateLimitForce::extendConnectToModel: _w = SimTK_DEGREE_TO_RADIAN for Rotational only.
    let w = if model.coordinates[coordinate].motion_type == MotionType::Rotational {
        std::f64::consts::PI / 180.0
    } else {
        1.0
    };
    // Defaults from CoordinateLimitForce::constructProperties.
    Ok(CoordinateLimitForce {
        name: f.name().to_string(),
        coordinate,
        params: CoordinateLimitParams {
            upper_limit: w * cx.f64_or(f, "upper_limit", 0.0)?,
            upper_stiffness: cx.f64_or(f, "upper_stiffness", 1.0)? / w,
            lower_limit: w * cx.f64_or(f, "lower_limit", 0.0)?,
            lower_stiffness: cx.f64_or(f, "lower_stiffness", 1.0)? / w,
            damping: cx.f64_or(f, "damping", 0.001)? / w,
            transition: w * cx.f64_or(f, "transition", 0.1)?,
        },
    })
}

/// Reads the `ContactGeometrySet` into `model`.
pub(crate) fn read_contact_geometry(
    cx: &Cx,
    model: &mut Model,
    set: &Element,
    dialect: Dialect,
) -> Result<(), ModelError> {
    for g in cx.objects(set)? {
        let shape = match g.tag.as_str() {
            "ContactSphere" => {
                cx.check_children(
                    g,
                    &[
                        "socket_frame",
                        "body_name",
                        "location",
                        "orientation",
                        "radius",
                        "display_preference",
                    ],
                )?;
                ContactShape::Sphere {
                    radius: cx.req_f64(g, "radius")?,
                }
            }
            "ContactHalfSpace" => {
                cx.check_children(
                    g,
                    &[
                        "socket_frame",
                        "body_name",
                        "location",
                        "orientation",
                        "display_preference",
                    ],
                )?;
                ContactShape::HalfSpace
            }
            _ => {
                return Err(cx.err(
                    g,
                    "unsupported contact geometry (expected ContactSphere or ContactHalfSpace)",
                ));
            }
        };
        let body = match dialect {
            Dialect::V4 => body_by_path(cx, model, g, cx.req_text(g, "socket_frame")?)?,
            Dialect::V3(_) => body_by_name(cx, model, g, cx.req_text(g, "body_name")?)?,
        };
        let frame = OffsetFrame {
            translation: cx.opt_vec3(g, "location")?.unwrap_or([0.0; 3]),
            orientation: cx.opt_vec3(g, "orientation")?.unwrap_or([0.0; 3]),
        };
        if model.contact_geometry.iter().any(|c| c.name == g.name()) {
            return Err(cx.err(g, "contact geometry name used twice"));
        }
        model.contact_geometry.push(ContactGeometry {
            name: g.name().to_string(),
            body,
            frame,
            shape,
        });
    }
    Ok(())
}
