//! The in-memory model: bodies, joints, coordinates, muscles, actuators, limit forces and contact, with
//! every cross-reference resolved to an index. Built once (by `tfa model import` or `Model::load`),
//! validated once, then immutable and shared behind an `Arc` (MuJoCo's mjModel). Everything that changes
//! during simulation lives elsewhere (the simulator's data).
//!
//! Conventions are OpenSim's: Y up, X forward, Z to the right; SI units (m, kg, s, rad, N); frame
//! orientations are body-fixed X-Y-Z Euler angles; inertia about the body's centre of mass in the body frame.

use crate::forces::{CoordinateActuatorParams, CoordinateLimitParams, HuntCrossleyParams};
use crate::muscle::ThelenParams;

/// Index into [`Model::bodies`]; body 0 is always `ground`.
pub type BodyIndex = usize;
/// Index into [`Model::coordinates`].
pub type CoordinateIndex = usize;
/// Index into [`Model::contact_geometry`].
pub type ContactGeometryIndex = usize;

/// A whole musculoskeletal model.
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    /// Model name (OpenSim `Model name`).
    pub name: String,
    /// Gravity in ground (m/s²).
    pub gravity: [f64; 3],
    /// Bodies; index 0 is `ground` (mass 0).
    pub bodies: Vec<Body>,
    /// Joints in topological order: a joint's parent body is ground or the child of an earlier joint.
    /// Every body but ground is the child of exactly one joint.
    pub joints: Vec<Joint>,
    /// All coordinates, grouped by joint in joint order and, within a joint, in the file's order.
    pub coordinates: Vec<Coordinate>,
    /// Muscles in file order.
    pub muscles: Vec<Muscle>,
    /// Coordinate actuators (plain or with activation dynamics) in file order.
    pub actuators: Vec<CoordinateActuator>,
    /// Coordinate limit forces in file order.
    pub limit_forces: Vec<CoordinateLimitForce>,
    /// Linear generalized springs (OpenSim `SpringGeneralizedForce`) in file order.
    pub spring_forces: Vec<SpringGeneralizedForce>,
    /// Contact geometry (spheres and half-spaces) in file order.
    pub contact_geometry: Vec<ContactGeometry>,
    /// Hunt–Crossley contact forces in file order.
    pub contact_forces: Vec<HuntCrossleyForce>,
}

/// A rigid body.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    /// OpenSim body name.
    pub name: String,
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass in the body frame (m).
    pub mass_center: [f64; 3],
    /// Inertia about the centre of mass in the body frame, `[Ixx, Iyy, Izz, Ixy, Ixz, Iyz]` (kg·m²).
    pub inertia: [f64; 6],
}

/// A fixed frame on a body: `translation` (m) and body-fixed X-Y-Z Euler `orientation` (rad) of the frame
/// relative to the body's origin frame (OpenSim `PhysicalOffsetFrame`, or OpenSim 3's
/// `location_in_parent`/`orientation_in_parent` and `location`/`orientation`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct OffsetFrame {
    /// Frame origin in the body frame (m).
    pub translation: [f64; 3],
    /// Body-fixed X-Y-Z Euler angles of the frame relative to the body (rad).
    pub orientation: [f64; 3],
}

/// The joint types the importer reads; all are represented by a [`SpatialTransform`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// OpenSim `CustomJoint` (3 rotations then 3 translations, each a function of coordinates).
    Custom,
    /// OpenSim `PinJoint`: one rotation about the joint frame's Z axis.
    Pin,
    /// OpenSim `WeldJoint`: no motion.
    Weld,
    /// The implicit free joint between ground and the root in OpenSim 3 files (`FreeJoint`).
    Free,
}

/// A joint: the child body's joint frame moves relative to the parent body's joint frame by
/// `transform(q)`. Pose of the child: `X_ground_child = X_ground_parent · parent_frame · transform(q) ·
/// child_frame⁻¹`.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// OpenSim joint name.
    pub name: String,
    /// Which OpenSim joint type it came from.
    pub kind: JointKind,
    /// Parent body.
    pub parent: BodyIndex,
    /// Child body.
    pub child: BodyIndex,
    /// Joint frame on the parent body.
    pub parent_frame: OffsetFrame,
    /// Joint frame on the child body.
    pub child_frame: OffsetFrame,
    /// The joint's motion as a function of coordinates (a `PinJoint` becomes rotation 1 about Z,
    /// a `WeldJoint` all-constant zero).
    pub transform: SpatialTransform,
    /// The coordinates this joint owns (indices into [`Model::coordinates`]).
    pub coordinates: Vec<CoordinateIndex>,
}

/// OpenSim `SpatialTransform`: `rotations[0..3]` applied in order about their (successively rotated,
/// body-fixed) axes, then `translations[0..3]` along their axes expressed in the parent joint frame.
#[derive(Debug, Clone, PartialEq)]
pub struct SpatialTransform {
    /// rotation1, rotation2, rotation3.
    pub rotations: [TransformAxis; 3],
    /// translation1, translation2, translation3.
    pub translations: [TransformAxis; 3],
}

/// One axis of a [`SpatialTransform`]: the amount (rad or m) along `axis` is `function(coordinates)`.
#[derive(Debug, Clone, PartialEq)]
pub struct TransformAxis {
    /// Unit axis, in the joint frame (as written in the file; normalised by the importer).
    pub axis: [f64; 3],
    /// The coordinate(s) the function reads; empty for a constant axis.
    pub coordinates: Vec<CoordinateIndex>,
    /// The function of those coordinates.
    pub function: Function,
}

/// The OpenSim functions the importer supports (of one variable).
#[derive(Debug, Clone, PartialEq)]
pub enum Function {
    /// `Constant`: f(x) = value.
    Constant(f64),
    /// `LinearFunction`: f(x) = slope·x + intercept.
    Linear {
        /// Slope.
        slope: f64,
        /// Intercept.
        intercept: f64,
    },
    /// `SimmSpline`: OpenSim's interpolating cubic spline through the knots (x strictly increasing), with
    /// the end conditions of OpenSim's `SimmSpline::calcCoefficients`.
    SimmSpline {
        /// Knot abscissae.
        x: Vec<f64>,
        /// Knot values.
        y: Vec<f64>,
    },
    /// `MultiplierFunction`: f(x) = scale · inner(x).
    Multiplier {
        /// Scale factor.
        scale: f64,
        /// The wrapped function.
        inner: Box<Function>,
    },
}

/// How a coordinate moves its joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MotionType {
    /// Angle (rad).
    Rotational,
    /// Distance (m).
    Translational,
    /// Used by several axes with different units (OpenSim `Coupled`).
    Coupled,
}

/// A generalized coordinate.
#[derive(Debug, Clone, PartialEq)]
pub struct Coordinate {
    /// OpenSim coordinate name.
    pub name: String,
    /// The joint that owns it (index into [`Model::joints`]).
    pub joint: usize,
    /// Rotational or translational.
    pub motion_type: MotionType,
    /// `default_value` (rad or m).
    pub default_value: f64,
    /// `default_speed` (rad/s or m/s).
    pub default_speed: f64,
    /// `range` [min, max].
    pub range: [f64; 2],
    /// `clamped`: values are kept inside `range`.
    pub clamped: bool,
    /// `locked`: held at `default_value` with zero speed.
    pub locked: bool,
}

/// A Thelen-2003 muscle with its path.
#[derive(Debug, Clone, PartialEq)]
pub struct Muscle {
    /// OpenSim muscle name.
    pub name: String,
    /// Every `Thelen2003Muscle` property the dynamics use (OpenSim 4 defaults filled in).
    pub params: ThelenParams,
    /// Lower bound of the excitation (`min_control`; OpenSim default `minimum_activation`).
    pub min_control: f64,
    /// Upper bound of the excitation (`max_control`; default 1).
    pub max_control: f64,
    /// Path points in order from origin to insertion (wrap objects are not supported; the importer
    /// rejects a non-empty `PathWrapSet`).
    pub path: Vec<PathPoint>,
}

/// A muscle path point on a body.
#[derive(Debug, Clone, PartialEq)]
pub struct PathPoint {
    /// OpenSim point name.
    pub name: String,
    /// Body the point is fixed to.
    pub body: BodyIndex,
    /// Fixed, conditional or moving.
    pub kind: PathPointKind,
}

/// The OpenSim path point types.
#[derive(Debug, Clone, PartialEq)]
pub enum PathPointKind {
    /// `PathPoint`: fixed location in the body frame (m).
    Fixed {
        /// Location in the body frame (m).
        location: [f64; 3],
    },
    /// `ConditionalPathPoint`: active only while `coordinate` ∈ `range` (inclusive).
    Conditional {
        /// Location in the body frame (m).
        location: [f64; 3],
        /// The coordinate the condition reads.
        coordinate: CoordinateIndex,
        /// Active range [min, max].
        range: [f64; 2],
    },
    /// `MovingPathPoint`: each component of the location is a function of a coordinate.
    Moving {
        /// x, y and z components (m, in the body frame).
        components: [MovingComponent; 3],
    },
}

/// One component of a `MovingPathPoint` location.
#[derive(Debug, Clone, PartialEq)]
pub struct MovingComponent {
    /// The coordinate the function reads.
    pub coordinate: CoordinateIndex,
    /// Location component (m) as a function of the coordinate.
    pub function: Function,
}

/// A coordinate actuator (OpenSim `CoordinateActuator` or `ActivationCoordinateActuator`).
#[derive(Debug, Clone, PartialEq)]
pub struct CoordinateActuator {
    /// OpenSim actuator name.
    pub name: String,
    /// Coordinate it drives.
    pub coordinate: CoordinateIndex,
    /// Force scale, control bounds and optional activation dynamics.
    pub params: CoordinateActuatorParams,
}

/// An OpenSim `CoordinateLimitForce` (stored in SI; see [`CoordinateLimitParams`]).
#[derive(Debug, Clone, PartialEq)]
pub struct CoordinateLimitForce {
    /// OpenSim force name.
    pub name: String,
    /// Coordinate it acts on.
    pub coordinate: CoordinateIndex,
    /// Limits, stiffness, damping, transition (SI).
    pub params: CoordinateLimitParams,
}

/// An OpenSim `SpringGeneralizedForce`: generalized force
/// `−stiffness·(q − rest_length) − viscosity·q̇` on one coordinate (opensim-core
/// `OpenSim/Actuators/SpringGeneralizedForce.cpp`; all properties default to 0). Used by the osim-rl
/// prosthesis model's `ankleSpring`.
#[derive(Debug, Clone, PartialEq)]
pub struct SpringGeneralizedForce {
    /// OpenSim force name.
    pub name: String,
    /// Coordinate it acts on.
    pub coordinate: CoordinateIndex,
    /// Stiffness (N·m/rad for a rotational coordinate, N/m for a translational one).
    pub stiffness: f64,
    /// Coordinate value at which the spring force is zero (rad or m).
    pub rest_length: f64,
    /// Viscosity (N·m·s/rad or N·s/m).
    pub viscosity: f64,
}

/// Contact geometry shapes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ContactShape {
    /// `ContactSphere` of this radius (m).
    Sphere {
        /// Radius (m).
        radius: f64,
    },
    /// `ContactHalfSpace`: Simbody's half-space occupies x > 0 of its own frame, so its outward normal is
    /// the frame's −X axis (the thesis model's `platform`, rotated −90° about Z, has normal +Y).
    HalfSpace,
}

/// A contact geometry fixed to a body.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactGeometry {
    /// OpenSim geometry name.
    pub name: String,
    /// Body (or ground) it is attached to.
    pub body: BodyIndex,
    /// Frame of the geometry on the body (`location`, `orientation`).
    pub frame: OffsetFrame,
    /// Sphere or half-space.
    pub shape: ContactShape,
}

/// An OpenSim `HuntCrossleyForce`: one or more parameter sets, each listing the geometry it pairs.
#[derive(Debug, Clone, PartialEq)]
pub struct HuntCrossleyForce {
    /// OpenSim force name.
    pub name: String,
    /// Its `ContactParametersSet`.
    pub contacts: Vec<ContactParameters>,
}

/// One `HuntCrossleyForce::ContactParameters` (OpenSim's name; the simulator's combined pair material is
/// `forces::HuntCrossleyContact`): every sphere in `geometry` touches every half-space in it.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactParameters {
    /// Geometry in this set.
    pub geometry: Vec<ContactGeometryIndex>,
    /// Stiffness, dissipation, friction (transition velocity copied from the force).
    pub params: HuntCrossleyParams,
}
