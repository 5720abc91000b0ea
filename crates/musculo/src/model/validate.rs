//! [`Model::validate`]: the invariants every other module may rely on, checked once after import or
//! load.

use std::path::PathBuf;

use super::{Function, Model, ModelError, PathPointKind, TransformAxis};

fn invalid(field: String, message: impl Into<String>) -> ModelError {
    ModelError::Invalid {
        path: PathBuf::new(),
        field,
        message: message.into(),
    }
}

fn finite(field: &str, name: &str, values: &[f64]) -> Result<(), ModelError> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(invalid(
            format!("{field} ({name})"),
            "expected finite numbers",
        ))
    }
}

fn positive(field: String, v: f64) -> Result<(), ModelError> {
    if v > 0.0 && v.is_finite() {
        Ok(())
    } else {
        Err(invalid(field, format!("{v} is not > 0")))
    }
}

fn ordered(field: String, lo: f64, hi: f64) -> Result<(), ModelError> {
    if lo <= hi {
        Ok(())
    } else {
        Err(invalid(
            field,
            format!("[{lo}, {hi}] is not ordered (expected min <= max)"),
        ))
    }
}

/// Checks a function: finite numbers, spline knots strictly increasing.
fn check_function(field: &str, f: &Function) -> Result<(), ModelError> {
    match f {
        Function::Constant(v) => finite(field, "Constant", &[*v]),
        Function::Linear { slope, intercept } => {
            finite(field, "LinearFunction", &[*slope, *intercept])
        }
        Function::SimmSpline { x, y } => {
            if x.len() != y.len() || x.len() < 2 {
                return Err(invalid(
                    field.into(),
                    format!(
                        "SimmSpline needs >= 2 knots and |x| = |y| (found {} and {})",
                        x.len(),
                        y.len()
                    ),
                ));
            }
            finite(field, "SimmSpline", x)?;
            finite(field, "SimmSpline", y)?;
            if let Some(i) = (1..x.len()).find(|&i| x[i] <= x[i - 1]) {
                return Err(invalid(
                    field.into(),
                    format!(
                        "SimmSpline x is not strictly increasing at knot {i} ({} after {})",
                        x[i],
                        x[i - 1]
                    ),
                ));
            }
            Ok(())
        }
        Function::Multiplier { scale, inner } => {
            finite(field, "MultiplierFunction", &[*scale])?;
            check_function(field, inner)
        }
    }
}

impl Model {
    /// Checks the model's invariants: indices in range, ground first, tree order, masses ≥ 0, inertias
    /// physically valid (diagonal ≥ 0 and triangle inequalities), positive muscle lengths/forces and time
    /// constants, ordered control bounds and ranges, unit axes, spline knots strictly increasing, unique
    /// names.
    pub fn validate(&self) -> Result<(), ModelError> {
        if self.bodies.first().map(|b| b.name.as_str()) != Some("ground") {
            return Err(invalid(
                "bodies[0]".into(),
                "expected the ground body `ground` first",
            ));
        }
        finite("gravity", "model", &self.gravity)?;
        unique("bodies", self.bodies.iter().map(|b| b.name.as_str()))?;
        unique("joints", self.joints.iter().map(|j| j.name.as_str()))?;
        unique(
            "coordinates",
            self.coordinates.iter().map(|c| c.name.as_str()),
        )?;
        unique("muscles", self.muscles.iter().map(|m| m.name.as_str()))?;
        unique("actuators", self.actuators.iter().map(|a| a.name.as_str()))?;
        unique(
            "contact_geometry",
            self.contact_geometry.iter().map(|g| g.name.as_str()),
        )?;
        self.validate_bodies()?;
        self.validate_joints()?;
        self.validate_coordinates()?;
        self.validate_muscles()?;
        self.validate_forces()?;
        self.validate_contact()
    }

    /// Masses, centres of mass and inertias.
    fn validate_bodies(&self) -> Result<(), ModelError> {
        for (i, b) in self.bodies.iter().enumerate() {
            let f = format!("bodies[{i}] ({})", b.name);
            finite(
                &f,
                "mass, mass_center, inertia",
                &[&[b.mass][..], &b.mass_center, &b.inertia].concat(),
            )?;
            if b.mass < 0.0 {
                return Err(invalid(
                    format!("{f}.mass"),
                    format!("{} is negative (expected >= 0)", b.mass),
                ));
            }
            let [xx, yy, zz, ..] = b.inertia;
            let tol = 1e-12 * (xx.abs() + yy.abs() + zz.abs());
            if xx < 0.0
                || yy < 0.0
                || zz < 0.0
                || xx + yy + tol < zz
                || yy + zz + tol < xx
                || xx + zz + tol < yy
            {
                return Err(invalid(
                    format!("{f}.inertia"),
                    "principal moments must be >= 0 and satisfy the triangle inequality",
                ));
            }
            // With products of inertia the principal moments are the eigenvalues of the tensor
            // (an indefinite tensor, e.g. Ixy = 2 with unit moments, would pass the checks above).
            let [.., xy, xz, yz] = b.inertia;
            if [xy, xz, yz] != [0.0; 3] {
                let tensor = nalgebra::Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz);
                let p = tensor.symmetric_eigenvalues();
                let tol = 1e-9 * (p[0].abs() + p[1].abs() + p[2].abs());
                if p.iter().any(|&m| m < -tol)
                    || p[0] + p[1] + tol < p[2]
                    || p[1] + p[2] + tol < p[0]
                    || p[0] + p[2] + tol < p[1]
                {
                    return Err(invalid(
                        format!("{f}.inertia"),
                        format!(
                            "principal moments {:.4e}, {:.4e}, {:.4e} (of the tensor with its \
                             products) must be >= 0 and satisfy the triangle inequality",
                            p[0], p[1], p[2]
                        ),
                    ));
                }
            }
            if i == 0 && (b.mass != 0.0 || b.inertia != [0.0; 6]) {
                return Err(invalid(f, "the ground must have zero mass and inertia"));
            }
        }
        Ok(())
    }

    /// Tree order, frames, owned coordinates and transform axes.
    fn validate_joints(&self) -> Result<(), ModelError> {
        let nb = self.bodies.len();
        let nc = self.coordinates.len();
        let mut is_child = vec![false; nb];
        is_child[0] = true;
        for (ji, j) in self.joints.iter().enumerate() {
            let f = format!("joints[{ji}] ({})", j.name);
            if j.parent >= nb || j.child >= nb {
                return Err(invalid(f, "parent/child body index out of range"));
            }
            if !is_child[j.parent] {
                return Err(invalid(
                    format!("{f}.parent"),
                    "parent must be ground or the child of an earlier joint",
                ));
            }
            if j.child == 0 || std::mem::replace(&mut is_child[j.child], true) {
                return Err(invalid(
                    format!("{f}.child"),
                    "each body but ground must be the child of exactly one joint",
                ));
            }
            for frame in [&j.parent_frame, &j.child_frame] {
                finite(
                    &f,
                    "frame",
                    &[&frame.translation[..], &frame.orientation].concat(),
                )?;
            }
            for &c in &j.coordinates {
                if c >= nc || self.coordinates[c].joint != ji {
                    return Err(invalid(
                        format!("{f}.coordinates"),
                        format!("coordinate index {c} is out of range or owned by another joint"),
                    ));
                }
            }
            let axes: Vec<&TransformAxis> = j
                .transform
                .rotations
                .iter()
                .chain(j.transform.translations.iter())
                .collect();
            for (k, a) in axes.iter().enumerate() {
                let af = format!("{f}.transform.{}", crate::osim::AXIS_NAMES[k]);
                let n = a.axis.iter().map(|v| v * v).sum::<f64>().sqrt();
                if (n - 1.0).abs().is_nan() || (n - 1.0).abs() >= 1e-12 {
                    return Err(invalid(af, "axis is not a unit vector"));
                }
                if a.coordinates.iter().any(|c| !j.coordinates.contains(c)) {
                    return Err(invalid(
                        af,
                        "axis reads a coordinate its joint does not own",
                    ));
                }
                if a.coordinates.len() > 1
                    || (a.coordinates.is_empty() && !matches!(a.function, Function::Constant(_)))
                {
                    return Err(invalid(
                        af,
                        "expected one coordinate, or none with a Constant function",
                    ));
                }
                check_function(&af, &a.function)?;
            }
            if let Some(&c) = j
                .coordinates
                .iter()
                .find(|c| !axes.iter().any(|a| a.coordinates.contains(c)))
            {
                return Err(invalid(
                    format!("{f}.coordinates"),
                    format!(
                        "coordinate `{}` moves no transform axis of its joint",
                        self.coordinates[c].name
                    ),
                ));
            }
        }
        if let Some(b) = is_child.iter().position(|c| !c) {
            return Err(invalid(
                format!("bodies[{b}] ({})", self.bodies[b].name),
                "body is not the child of any joint",
            ));
        }
        Ok(())
    }

    /// Coordinate ownership, finite values, ordered ranges.
    fn validate_coordinates(&self) -> Result<(), ModelError> {
        for (i, c) in self.coordinates.iter().enumerate() {
            let f = format!("coordinates[{i}] ({})", c.name);
            if c.joint >= self.joints.len() || !self.joints[c.joint].coordinates.contains(&i) {
                return Err(invalid(
                    format!("{f}.joint"),
                    "joint index out of range or joint does not list it",
                ));
            }
            finite(
                &f,
                "default_value, default_speed, range",
                &[c.default_value, c.default_speed, c.range[0], c.range[1]],
            )?;
            ordered(format!("{f}.range"), c.range[0], c.range[1])?;
        }
        Ok(())
    }

    /// A coordinate index must be in range.
    fn check_coordinate(&self, field: String, c: usize) -> Result<(), ModelError> {
        if c < self.coordinates.len() {
            Ok(())
        } else {
            Err(invalid(field, format!("coordinate index {c} out of range")))
        }
    }

    /// Muscle parameters and paths.
    fn validate_muscles(&self) -> Result<(), ModelError> {
        let nb = self.bodies.len();
        let coord = |field: String, c: usize| self.check_coordinate(field, c);
        for (i, m) in self.muscles.iter().enumerate() {
            let f = format!("muscles[{i}] ({})", m.name);
            let p = &m.params;
            // Every property's range is the muscle model's own (OpenSim Thelen2003Muscle's, plus
            // finiteness): checked once, in `ThelenMuscle::new`, and reported here with the field.
            if let Err(e) = crate::muscle::ThelenMuscle::new(*p) {
                return Err(invalid(
                    format!("{f}.params.{}", e.field),
                    format!("{} (expected {})", e.value, e.expected),
                ));
            }
            finite(
                &f,
                "min_control, max_control",
                &[m.min_control, m.max_control],
            )?;
            ordered(
                format!("{f}.min_control/max_control"),
                m.min_control,
                m.max_control,
            )?;
            if m.path.len() < 2 {
                return Err(invalid(
                    format!("{f}.path"),
                    format!("expected at least 2 path points, found {}", m.path.len()),
                ));
            }
            for (k, pt) in m.path.iter().enumerate() {
                let pf = format!("{f}.path[{k}] ({})", pt.name);
                if pt.body >= nb {
                    return Err(invalid(format!("{pf}.body"), "body index out of range"));
                }
                match &pt.kind {
                    PathPointKind::Fixed { location } => finite(&pf, "location", location)?,
                    PathPointKind::Conditional {
                        location,
                        coordinate,
                        range,
                    } => {
                        finite(
                            &pf,
                            "location, range",
                            &[&location[..], &range[..]].concat(),
                        )?;
                        coord(format!("{pf}.coordinate"), *coordinate)?;
                        ordered(format!("{pf}.range"), range[0], range[1])?;
                    }
                    PathPointKind::Moving { components } => {
                        for c in components {
                            coord(format!("{pf}.coordinate"), c.coordinate)?;
                            check_function(&pf, &c.function)?;
                        }
                    }
                }
            }
        }
        Ok(())
    }

    /// Actuators, limit forces and springs.
    fn validate_forces(&self) -> Result<(), ModelError> {
        let coord = |field: String, c: usize| self.check_coordinate(field, c);
        for (i, a) in self.actuators.iter().enumerate() {
            let f = format!("actuators[{i}] ({})", a.name);
            coord(format!("{f}.coordinate"), a.coordinate)?;
            if !a.params.optimal_force.is_finite() {
                return Err(invalid(
                    format!("{f}.params.optimal_force"),
                    "expected a finite number",
                ));
            }
            ordered(
                format!("{f}.params.min_control/max_control"),
                a.params.min_control,
                a.params.max_control,
            )?;
            if let Some(act) = &a.params.activation {
                positive(
                    format!("{f}.params.activation.activation_time_constant"),
                    act.activation_time_constant,
                )?;
                finite(&f, "default_activation", &[act.default_activation])?;
            }
        }
        for (i, l) in self.limit_forces.iter().enumerate() {
            let f = format!("limit_forces[{i}] ({})", l.name);
            coord(format!("{f}.coordinate"), l.coordinate)?;
            let p = &l.params;
            finite(
                &f,
                "params",
                &[
                    p.upper_limit,
                    p.upper_stiffness,
                    p.lower_limit,
                    p.lower_stiffness,
                    p.damping,
                    p.transition,
                ],
            )?;
            ordered(
                format!("{f}.params.lower_limit/upper_limit"),
                p.lower_limit,
                p.upper_limit,
            )?;
            if p.upper_stiffness < 0.0 || p.lower_stiffness < 0.0 || p.damping < 0.0 {
                return Err(invalid(
                    format!("{f}.params"),
                    "stiffness and damping must be >= 0",
                ));
            }
            positive(format!("{f}.params.transition"), p.transition)?;
        }
        for (i, s) in self.spring_forces.iter().enumerate() {
            let f = format!("spring_forces[{i}] ({})", s.name);
            coord(format!("{f}.coordinate"), s.coordinate)?;
            finite(
                &f,
                "stiffness, rest_length, viscosity",
                &[s.stiffness, s.rest_length, s.viscosity],
            )?;
        }
        Ok(())
    }

    /// Contact geometry and Hunt–Crossley forces.
    fn validate_contact(&self) -> Result<(), ModelError> {
        let nb = self.bodies.len();
        for (i, g) in self.contact_geometry.iter().enumerate() {
            let f = format!("contact_geometry[{i}] ({})", g.name);
            if g.body >= nb {
                return Err(invalid(format!("{f}.body"), "body index out of range"));
            }
            finite(
                &f,
                "frame",
                &[&g.frame.translation[..], &g.frame.orientation].concat(),
            )?;
            if let super::ContactShape::Sphere { radius } = g.shape {
                positive(format!("{f}.radius"), radius)?;
            }
        }
        for (i, h) in self.contact_forces.iter().enumerate() {
            let f = format!("contact_forces[{i}] ({})", h.name);
            for (k, c) in h.contacts.iter().enumerate() {
                if let Some(g) = c
                    .geometry
                    .iter()
                    .find(|&&g| g >= self.contact_geometry.len())
                {
                    return Err(invalid(
                        format!("{f}.contacts[{k}].geometry"),
                        format!("geometry index {g} out of range"),
                    ));
                }
                let p = &c.params;
                finite(
                    &f,
                    "params",
                    &[
                        p.stiffness,
                        p.dissipation,
                        p.static_friction,
                        p.dynamic_friction,
                        p.viscous_friction,
                        p.transition_velocity,
                    ],
                )?;
                if p.stiffness < 0.0
                    || p.dissipation < 0.0
                    || p.static_friction < 0.0
                    || p.dynamic_friction < 0.0
                    || p.viscous_friction < 0.0
                {
                    return Err(invalid(
                        format!("{f}.contacts[{k}]"),
                        "stiffness, dissipation and friction must be >= 0",
                    ));
                }
                positive(
                    format!("{f}.contacts[{k}].transition_velocity"),
                    p.transition_velocity,
                )?;
            }
        }
        Ok(())
    }
}

fn unique<'a>(what: &str, names: impl Iterator<Item = &'a str>) -> Result<(), ModelError> {
    let mut seen = std::collections::HashSet::new();
    for n in names {
        if n.is_empty() {
            return Err(invalid(what.into(), "empty name"));
        }
        if !seen.insert(n) {
            return Err(invalid(what.into(), format!("name `{n}` used twice")));
        }
    }
    Ok(())
}
