//! Joint-space rigid-body dynamics in OpenSim's own generalized coordinates:
//! `M(q) q̈ + c(q, q̇) = τ`, with `c` the velocity-product (Coriolis, centripetal, gyroscopic) and
//! gravity forces.
//!
//! Both are assembled from the body Jacobians of [`crate::kinematics`] (OpenSim-exact joint
//! semantics, coupled translations included):
//!
//! - `M = Σ_b m_b J_v,bᵀ J_v,b + J_ω,bᵀ I_b J_ω,b` (J_v,b the Jacobian of the body's centre of mass,
//!   I_b its inertia about it in ground), evaluated as the composite-rigid-body algorithm of
//!   Featherstone (2008), *Rigid Body Dynamics Algorithms*, §6.2: a coordinate's Jacobian column is
//!   one rigid motion `s_j` of the subtree its joint moves, so `M_ij = s_iᵀ I^c s_j` with `I^c` the
//!   composite spatial inertia of the deeper coordinate's subtree (105 pairs for the thesis model
//!   instead of the ≈ 500 body–column pairs of the sum; the sum remains for models where one
//!   coordinate drives several joints);
//! - `c = Σ_b J_v,bᵀ m_b (a_b − g) + J_ω,bᵀ (I_b α_b + ω_b × I_b ω_b)` with the body accelerations
//!   `a_b = J̇_v,b q̇ (+ J_v,b q̈)`. The inverse dynamics ([`crate::inverse_dynamics`]) takes them by a
//!   central difference of the body velocities along the trajectory `q ± ε q̇` (ε = 10⁻⁶ s:
//!   truncation O(ε²) ≈ 10⁻¹⁰ relative, round-off ≈ 10⁻¹⁰; [`JointSpaceDynamics::inertial_forces`]).
//!   The simulator's bias ([`JointSpaceDynamics::bias_forces`]) is the recursive Newton–Euler
//!   algorithm (Featherstone 2008, §5.3) with the velocity-product accelerations written out from
//!   the joint functions' first and second derivatives
//!   ([`Kinematics::velocity_product_motion`]): no second kinematics pass, no difference error;
//!   it equals the central difference to 10⁻⁷ (unit test, the prosthetic ankle at 150 rad/s).
//!
//! Forward simulation and inverse dynamics thus share one definition of the model's inertia, each
//! checked against the other.

pub mod dense;

use nalgebra::{Matrix3, Vector3};

use crate::kinematics::{Kinematics, KinematicsState, SpatialVelocity};
use crate::model::{BodyIndex, CoordinateIndex, Model};

/// Time step (s) of the central difference along the trajectory that gives the body accelerations.
const CENTRAL_STEP: f64 = 1e-6;

/// Time step (s) of the forward difference along the trajectory (see the module documentation).
const FORWARD_STEP: f64 = 1e-7;

/// How [`JointSpaceDynamics::inertial_forces`] differentiates the body velocities along the
/// trajectory.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TrajectoryDifference {
    /// Central difference: two extra kinematics evaluations, ≈ 10⁻¹⁰ relative error.
    Central,
    /// Forward difference from the given state: one extra evaluation, ≈ 10⁻⁶ relative error.
    Forward,
}

/// A body with mass: its index, mass, centre of mass (body frame) and inertia about it (body frame).
#[derive(Debug, Clone)]
struct BodyInertia {
    body: BodyIndex,
    mass: f64,
    mass_center: Vector3<f64>,
    inertia: Matrix3<f64>,
}

/// The composite-rigid-body layout of the free coordinates (see the module documentation).
#[derive(Debug, Clone)]
struct CompositeLayout {
    /// Per free coordinate: the child body of its joint and the coordinate's column in that body's
    /// Jacobian.
    owner_column: Vec<(BodyIndex, usize)>,
    /// Per free coordinate j: the free coordinates i ≤ j of the same joint and those of every
    /// ancestor joint — the pairs (i, j) with a non-zero `M_ij` that j's subtree inertia gives.
    partners: Vec<Vec<usize>>,
    /// (parent, child) of every joint, parents first.
    joints: Vec<(BodyIndex, BodyIndex)>,
    /// The root body (the reference point of the spatial quantities, for round-off).
    root: BodyIndex,
}

/// A composite rigid body's inertia about a reference point O, in ground axes: mass m, first moment
/// `h = m (c − O)` and rotational inertia about O, `J = I_c + m (|r|² E − r rᵀ)` with r = c − O.
#[derive(Debug, Clone, Copy)]
struct CompositeInertia {
    mass: f64,
    first_moment: Vector3<f64>,
    rotational: Matrix3<f64>,
}

impl CompositeInertia {
    const ZERO: CompositeInertia = CompositeInertia {
        mass: 0.0,
        first_moment: Vector3::new(0.0, 0.0, 0.0),
        rotational: Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    };

    fn add(&mut self, other: &CompositeInertia) {
        self.mass += other.mass;
        self.first_moment += other.first_moment;
        self.rotational += other.rotational;
    }

    /// Momentum of the motion (ω, v_O): (angular momentum about O, linear momentum).
    fn momentum(&self, w: &Vector3<f64>, v: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
        (
            self.rotational * w + self.first_moment.cross(v),
            self.mass * v + w.cross(&self.first_moment),
        )
    }
}

/// Per-model joint-space dynamics data, built once. Evaluations do not allocate.
#[derive(Debug, Clone)]
pub struct JointSpaceDynamics {
    n_coordinates: usize,
    free: Vec<CoordinateIndex>,
    free_of: Vec<Option<usize>>,
    bodies: Vec<BodyInertia>,
    gravity: Vector3<f64>,
    composite: Option<CompositeLayout>,
}

/// Scratch space of [`JointSpaceDynamics`] evaluations (one per simulator).
#[derive(Debug, Clone)]
pub struct DynamicsScratch {
    shifted: KinematicsState,
    shifted_velocities: Vec<SpatialVelocity>,
    q_shift: Vec<f64>,
    qdot_shift: Vec<f64>,
    /// Per massive body: (centre-of-mass velocity, angular velocity) at `q + ε q̇` and at `q − ε q̇`
    /// (central) or `q` (forward).
    forward: Vec<(Vector3<f64>, Vector3<f64>)>,
    backward: Vec<(Vector3<f64>, Vector3<f64>)>,
    /// Centre-of-mass Jacobian columns of one body.
    columns: Vec<Vector3<f64>>,
    /// Composite inertia of each body's subtree.
    composites: Vec<CompositeInertia>,
    /// Spatial inertia of each massive body (`JointSpaceDynamics::bodies` order) about the reference
    /// point, shared by the mass matrix and the bias of one configuration.
    body_spatial: Vec<CompositeInertia>,
    /// Per free coordinate: its rigid motion (ω, v_O) about the reference point.
    motions: Vec<(Vector3<f64>, Vector3<f64>)>,
    /// Per body: spatial velocity and velocity-product acceleration about the reference point.
    spatial_velocities: Vec<SpatialVelocity>,
    spatial_accelerations: Vec<SpatialVelocity>,
    /// Per body: (moment about the reference point, force) of its subtree's bias.
    subtree_forces: Vec<(Vector3<f64>, Vector3<f64>)>,
}

/// Some rows of the joint-space equations: the rows of `M` and the entries of the bias `c` at a set
/// of free coordinates, with only the bodies and joints those rows depend on
/// ([`JointSpaceDynamics::partial_rows`], [`JointSpaceDynamics::add_rows_of_mass_matrix_and_bias_forces`]).
/// Row r of `M` needs the composite inertias of the subtree that r's joint moves, and `c_r` that
/// subtree's Newton–Euler forces; the multirate step's prosthesis sub-pieces need only the
/// prosthesis rows (two bodies of twelve).
#[derive(Debug, Clone, PartialEq)]
pub struct PartialRows {
    /// Per free coordinate: whether its row is wanted.
    is_row: Vec<bool>,
    /// The wanted rows' free indices, ascending.
    rows: Vec<usize>,
    /// The bodies of the rows' subtrees.
    subtree: Vec<BodyIndex>,
    /// Indices into [`JointSpaceDynamics::bodies`] of the massive bodies among them, in that order.
    massive: Vec<usize>,
    /// The joints (parent, child) inside the subtrees, parents first.
    joints: Vec<(BodyIndex, BodyIndex)>,
    /// Per column j with an entry in a wanted row: (j, its partners i of the full algorithm whose
    /// pair (i, j) touches a wanted row).
    columns: Vec<(usize, Vec<usize>)>,
}

impl CompositeLayout {
    /// The layout, or `None` where a coordinate drives more than one joint or a free coordinate no
    /// joint (the body sum is used then).
    fn new(kinematics: &Kinematics, free: &[CoordinateIndex]) -> Option<CompositeLayout> {
        let owners = kinematics.coordinate_owners()?;
        let owner_column = free
            .iter()
            .map(|&c| {
                let body = owners[c]?;
                let column = kinematics
                    .body_coordinates(body)
                    .iter()
                    .position(|&x| x == c)?;
                Some((body, column))
            })
            .collect::<Option<Vec<_>>>()?;
        let is_ancestor_or_self = |ancestor: BodyIndex, mut body: BodyIndex| loop {
            if body == ancestor {
                return true;
            }
            match kinematics.parent(body) {
                Some(p) => body = p,
                None => return false,
            }
        };
        let partners = (0..free.len())
            .map(|j| {
                let owner = owner_column[j].0;
                (0..free.len())
                    .filter(|&i| {
                        let other = owner_column[i].0;
                        if other == owner {
                            i <= j
                        } else {
                            is_ancestor_or_self(other, owner)
                        }
                    })
                    .collect()
            })
            .collect();
        let joints: Vec<_> = kinematics.joint_bodies().collect();
        let root = joints.first().map_or(0, |&(_, child)| child);
        Some(CompositeLayout {
            owner_column,
            partners,
            joints,
            root,
        })
    }
}

impl JointSpaceDynamics {
    /// Prepares the dynamics of `model`; locked coordinates are not degrees of freedom.
    pub fn new(model: &Model, kinematics: &Kinematics) -> Self {
        let free: Vec<CoordinateIndex> = (0..model.coordinates.len())
            .filter(|&c| !model.coordinates[c].locked)
            .collect();
        let mut free_of = vec![None; model.coordinates.len()];
        for (i, &c) in free.iter().enumerate() {
            free_of[c] = Some(i);
        }
        let bodies = model
            .bodies
            .iter()
            .enumerate()
            .skip(1)
            .filter(|(_, b)| b.mass != 0.0 || b.inertia.iter().any(|&x| x != 0.0))
            .map(|(index, b)| {
                let [xx, yy, zz, xy, xz, yz] = b.inertia;
                BodyInertia {
                    body: index,
                    mass: b.mass,
                    mass_center: Vector3::from(b.mass_center),
                    inertia: Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz),
                }
            })
            .collect();
        debug_assert_eq!(kinematics.n_coordinates(), model.coordinates.len());
        let composite = CompositeLayout::new(kinematics, &free);
        JointSpaceDynamics {
            n_coordinates: model.coordinates.len(),
            free,
            free_of,
            bodies,
            gravity: Vector3::from(model.gravity),
            composite,
        }
    }

    /// The degrees of freedom: unlocked coordinates, model order.
    pub fn free_coordinates(&self) -> &[CoordinateIndex] {
        &self.free
    }

    /// Position of coordinate `c` among [`Self::free_coordinates`], `None` if it is locked.
    pub fn free_index(&self, c: CoordinateIndex) -> Option<usize> {
        self.free_of[c]
    }

    /// Number of degrees of freedom.
    pub fn n_free(&self) -> usize {
        self.free.len()
    }

    /// Preallocated scratch space.
    pub fn new_scratch(&self, kinematics: &Kinematics) -> DynamicsScratch {
        let n = self.bodies.len();
        DynamicsScratch {
            shifted: kinematics.new_state(),
            shifted_velocities: vec![SpatialVelocity::default(); kinematics.n_bodies()],
            q_shift: vec![0.0; self.n_coordinates],
            qdot_shift: vec![0.0; self.n_coordinates],
            forward: vec![(Vector3::zeros(), Vector3::zeros()); n],
            backward: vec![(Vector3::zeros(), Vector3::zeros()); n],
            columns: vec![Vector3::zeros(); self.n_coordinates],
            composites: vec![CompositeInertia::ZERO; kinematics.n_bodies()],
            body_spatial: vec![CompositeInertia::ZERO; n],
            motions: vec![(Vector3::zeros(), Vector3::zeros()); self.free.len()],
            spatial_velocities: vec![SpatialVelocity::default(); kinematics.n_bodies()],
            spatial_accelerations: vec![SpatialVelocity::default(); kinematics.n_bodies()],
            subtree_forces: vec![(Vector3::zeros(), Vector3::zeros()); kinematics.n_bodies()],
        }
    }

    /// Adds the joint-space mass matrix at the configuration of `state` to `out` (row-major,
    /// `n_free × n_free`, free-coordinate order).
    ///
    /// # Panics
    /// If `out` has the wrong length.
    pub fn add_mass_matrix(
        &self,
        kinematics: &Kinematics,
        state: &KinematicsState,
        scratch: &mut DynamicsScratch,
        out: &mut [f64],
    ) {
        let n = self.free.len();
        assert_eq!(out.len(), n * n, "add_mass_matrix: wrong matrix size");
        match &self.composite {
            Some(layout) => {
                self.body_spatial_inertias(layout, state, scratch);
                self.add_composite_mass_matrix(layout, kinematics, state, scratch, out);
            }
            None => self.add_body_sum_mass_matrix(kinematics, state, scratch, out),
        }
    }

    /// [`Self::add_mass_matrix`] into `mass` and [`Self::bias_forces`] into `bias` at one state, the
    /// bodies' spatial inertias computed once for both (what the simulator's dynamics stage calls).
    ///
    /// # Panics
    /// If a slice has the wrong length.
    #[allow(clippy::too_many_arguments)]
    pub fn add_mass_matrix_and_bias_forces(
        &self,
        kinematics: &Kinematics,
        q: &[f64],
        qdot: &[f64],
        state: &KinematicsState,
        velocities: &[SpatialVelocity],
        scratch: &mut DynamicsScratch,
        mass: &mut [f64],
        bias: &mut [f64],
    ) {
        let n = self.free.len();
        assert_eq!(mass.len(), n * n, "add_mass_matrix: wrong matrix size");
        let Some(layout) = &self.composite else {
            self.add_mass_matrix(kinematics, state, scratch, mass);
            self.bias_forces(kinematics, q, qdot, state, velocities, scratch, bias);
            return;
        };
        self.body_spatial_inertias(layout, state, scratch);
        self.add_composite_mass_matrix(layout, kinematics, state, scratch, mass);
        self.recursive_bias_forces(layout, kinematics, qdot, state, scratch, bias);
    }

    /// The rows `rows` (free indices) of the joint-space equations, or `None` for a model whose
    /// mass matrix is the body sum (a coordinate that drives several joints).
    pub fn partial_rows(&self, kinematics: &Kinematics, rows: &[usize]) -> Option<PartialRows> {
        let layout = self.composite.as_ref()?;
        let n = self.free.len();
        let mut is_row = vec![false; n];
        for &r in rows {
            is_row[r] = true;
        }
        let owners: Vec<BodyIndex> = (0..n)
            .filter(|&r| is_row[r])
            .map(|r| layout.owner_column[r].0)
            .collect();
        let in_subtree = |mut body: BodyIndex| loop {
            if owners.contains(&body) {
                return true;
            }
            match kinematics.parent(body) {
                Some(p) => body = p,
                None => return false,
            }
        };
        let subtree: Vec<BodyIndex> = (0..kinematics.n_bodies())
            .filter(|&b| in_subtree(b))
            .collect();
        let columns = (0..n)
            .filter_map(|j| {
                let partners: Vec<usize> = layout.partners[j]
                    .iter()
                    .copied()
                    .filter(|&i| is_row[i] || is_row[j])
                    .collect();
                (!partners.is_empty()).then_some((j, partners))
            })
            .collect();
        Some(PartialRows {
            rows: (0..n).filter(|&r| is_row[r]).collect(),
            is_row,
            massive: (0..self.bodies.len())
                .filter(|&k| subtree.contains(&self.bodies[k].body))
                .collect(),
            joints: layout
                .joints
                .iter()
                .copied()
                .filter(|(parent, child)| subtree.contains(parent) && subtree.contains(child))
                .collect(),
            subtree,
            columns,
        })
    }

    /// The rows `rows` of [`Self::add_mass_matrix_and_bias_forces`]: adds `M_rj` for every wanted row
    /// r and every j to `mass` (`n_free × n_free`; the other rows are untouched) and sets `bias` at
    /// the rows' coordinates (the others untouched), bit for bit as the whole evaluation gives them
    /// (the same sums in the same order, over the rows' subtrees only).
    ///
    /// # Panics
    /// If a slice has the wrong length or `rows` is of another model.
    #[allow(clippy::too_many_arguments)]
    pub fn add_rows_of_mass_matrix_and_bias_forces(
        &self,
        rows: &PartialRows,
        kinematics: &Kinematics,
        qdot: &[f64],
        state: &KinematicsState,
        scratch: &mut DynamicsScratch,
        mass: &mut [f64],
        bias: &mut [f64],
    ) {
        let n = self.free.len();
        assert_eq!(mass.len(), n * n, "add_rows: wrong matrix size");
        assert_eq!(
            bias.len(),
            self.n_coordinates,
            "add_rows: wrong bias length"
        );
        assert_eq!(rows.is_row.len(), n, "add_rows: rows of another model");
        let layout = self
            .composite
            .as_ref()
            .expect("partial rows exist only with a composite layout");
        let origin = state.pose(layout.root).translation;
        for &k in &rows.massive {
            scratch.body_spatial[k] = self.body_spatial_inertia(&self.bodies[k], state, &origin);
        }
        for &b in &rows.subtree {
            scratch.composites[b] = CompositeInertia::ZERO;
        }
        self.accumulate_composites(rows.massive.iter().copied(), &rows.joints, scratch);
        self.joint_motions(layout, kinematics, state, &origin, &mut scratch.motions);
        for (j, partners) in &rows.columns {
            let (w, v) = scratch.motions[*j];
            let (angular, linear) = scratch.composites[layout.owner_column[*j].0].momentum(&w, &v);
            for &i in partners {
                let (wi, vi) = &scratch.motions[i];
                let m = wi.dot(&angular) + vi.dot(&linear);
                if rows.is_row[i] {
                    mass[i * n + j] += m;
                }
                if i != *j && rows.is_row[*j] {
                    mass[*j * n + i] += m;
                }
            }
        }
        kinematics.velocity_product_motion(
            qdot,
            state,
            &origin,
            &mut scratch.spatial_velocities,
            &mut scratch.spatial_accelerations,
        );
        for &b in &rows.subtree {
            scratch.subtree_forces[b] = (Vector3::zeros(), Vector3::zeros());
        }
        self.accumulate_subtree_forces(rows.massive.iter().copied(), &rows.joints, scratch);
        for &r in &rows.rows {
            bias[self.free[r]] = self.joint_force(layout, kinematics, state, &origin, r, scratch);
        }
    }

    /// Adds the spatial inertias of the massive bodies `massive` (indices into `self.bodies`) to
    /// their slots of `scratch.composites`, then each joint's child slot to its parent's, last joint
    /// first: the composite inertias of the subtrees `joints` span (the slots start zeroed).
    fn accumulate_composites(
        &self,
        massive: impl Iterator<Item = usize>,
        joints: &[(BodyIndex, BodyIndex)],
        scratch: &mut DynamicsScratch,
    ) {
        for k in massive {
            let spatial = scratch.body_spatial[k];
            scratch.composites[self.bodies[k].body].add(&spatial);
        }
        for (parent, child) in joints.iter().rev() {
            let child_inertia = scratch.composites[*child];
            scratch.composites[*parent].add(&child_inertia);
        }
    }

    /// [`Self::accumulate_composites`] for the Newton–Euler wrenches: each listed body's into
    /// `scratch.subtree_forces`, then the subtrees' sums (the slots start zeroed).
    fn accumulate_subtree_forces(
        &self,
        massive: impl Iterator<Item = usize>,
        joints: &[(BodyIndex, BodyIndex)],
        scratch: &mut DynamicsScratch,
    ) {
        for k in massive {
            let body = &self.bodies[k];
            let (moment, force) = self.newton_euler_force(body, &scratch.body_spatial[k], scratch);
            let total = &mut scratch.subtree_forces[body.body];
            total.0 += moment;
            total.1 += force;
        }
        for (parent, child) in joints.iter().rev() {
            let (moment, force) = scratch.subtree_forces[*child];
            let total = &mut scratch.subtree_forces[*parent];
            total.0 += moment;
            total.1 += force;
        }
    }

    /// Each massive body's spatial inertia about the root body's origin (ground axes) into
    /// `scratch.body_spatial`: mass, first moment m (c − O) and J = I_c + m (|r|² E − r rᵀ).
    fn body_spatial_inertias(
        &self,
        layout: &CompositeLayout,
        state: &KinematicsState,
        scratch: &mut DynamicsScratch,
    ) {
        let origin = state.pose(layout.root).translation;
        for (spatial, body) in scratch.body_spatial.iter_mut().zip(&self.bodies) {
            *spatial = self.body_spatial_inertia(body, state, &origin);
        }
    }

    /// One body's spatial inertia about `origin` (see [`Self::body_spatial_inertias`]).
    #[inline]
    fn body_spatial_inertia(
        &self,
        body: &BodyInertia,
        state: &KinematicsState,
        origin: &Vector3<f64>,
    ) -> CompositeInertia {
        let pose = state.pose(body.body);
        let r = pose.translation + pose.rotation * body.mass_center - origin;
        let inertia = pose.rotation * body.inertia * pose.rotation.transpose();
        let parallel_axis = Matrix3::from_diagonal_element(r.norm_squared()) - r * r.transpose();
        CompositeInertia {
            mass: body.mass,
            first_moment: body.mass * r,
            rotational: inertia + body.mass * parallel_axis,
        }
    }

    /// Each free coordinate's rigid motion (ω, v_O) about `origin` into `motions`.
    #[inline]
    fn joint_motions(
        &self,
        layout: &CompositeLayout,
        kinematics: &Kinematics,
        state: &KinematicsState,
        origin: &Vector3<f64>,
        motions: &mut [(Vector3<f64>, Vector3<f64>)],
    ) {
        for (motion, &(body, column)) in motions.iter_mut().zip(&layout.owner_column) {
            let jacobian = state.jacobian(kinematics, body);
            let w = jacobian.angular[column];
            let lever = state.pose(body).translation - origin;
            *motion = (w, jacobian.linear[column] - w.cross(&lever));
        }
    }

    /// A massive body's Newton–Euler wrench (moment about the reference point, force):
    /// f = I A + V ×* (I V) − the gravity wrench (m g at the centre of mass), from the spatial
    /// velocity and velocity-product acceleration in `scratch`.
    #[inline]
    fn newton_euler_force(
        &self,
        body: &BodyInertia,
        spatial: &CompositeInertia,
        scratch: &DynamicsScratch,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let v = &scratch.spatial_velocities[body.body];
        let a = &scratch.spatial_accelerations[body.body];
        let (l_a, p_a) = spatial.momentum(&a.angular, &a.linear);
        let (l, p) = spatial.momentum(&v.angular, &v.linear);
        let moment = l_a + v.angular.cross(&l) + v.linear.cross(&p)
            - spatial.first_moment.cross(&self.gravity);
        let force = p_a + v.angular.cross(&p) - body.mass * self.gravity;
        (moment, force)
    }

    /// The generalized force of free coordinate `r` from its subtree's wrench in `scratch`.
    #[inline]
    fn joint_force(
        &self,
        layout: &CompositeLayout,
        kinematics: &Kinematics,
        state: &KinematicsState,
        origin: &Vector3<f64>,
        r: usize,
        scratch: &DynamicsScratch,
    ) -> f64 {
        let (body, column) = layout.owner_column[r];
        let jacobian = state.jacobian(kinematics, body);
        let w = jacobian.angular[column];
        let v = jacobian.linear[column] - w.cross(&(state.pose(body).translation - origin));
        let (moment, force) = &scratch.subtree_forces[body];
        w.dot(moment) + v.dot(force)
    }

    /// The bias `c(q, q̇)` (velocity-product and gravity forces; `inertial_forces` with `q̈ = 0`) into
    /// `out` (model coordinate order, 0 for locked coordinates): the recursive Newton–Euler algorithm
    /// (Featherstone 2008, §5.3) with the analytic velocity-product accelerations of
    /// [`Kinematics::velocity_product_motion`], about the root body's origin. Falls back to
    /// [`Self::inertial_forces`] (forward difference) for models where a coordinate drives several
    /// joints. `state` must be the kinematics at `q`.
    ///
    /// # Panics
    /// If a slice has the wrong length.
    #[allow(clippy::too_many_arguments)]
    pub fn bias_forces(
        &self,
        kinematics: &Kinematics,
        q: &[f64],
        qdot: &[f64],
        state: &KinematicsState,
        velocities: &[SpatialVelocity],
        scratch: &mut DynamicsScratch,
        out: &mut [f64],
    ) {
        let Some(layout) = &self.composite else {
            self.inertial_forces(
                kinematics,
                q,
                qdot,
                None,
                TrajectoryDifference::Forward,
                state,
                velocities,
                scratch,
                out,
            );
            return;
        };
        self.body_spatial_inertias(layout, state, scratch);
        self.recursive_bias_forces(layout, kinematics, qdot, state, scratch, out);
    }

    /// The recursive Newton–Euler evaluation of [`Self::bias_forces`], with the bodies' spatial
    /// inertias already in `scratch` ([`Self::body_spatial_inertias`] at `state`).
    fn recursive_bias_forces(
        &self,
        layout: &CompositeLayout,
        kinematics: &Kinematics,
        qdot: &[f64],
        state: &KinematicsState,
        scratch: &mut DynamicsScratch,
        out: &mut [f64],
    ) {
        assert_eq!(out.len(), self.n_coordinates, "bias_forces: wrong length");
        let origin = state.pose(layout.root).translation;
        kinematics.velocity_product_motion(
            qdot,
            state,
            &origin,
            &mut scratch.spatial_velocities,
            &mut scratch.spatial_accelerations,
        );
        scratch
            .subtree_forces
            .fill((Vector3::zeros(), Vector3::zeros()));
        self.accumulate_subtree_forces(0..self.bodies.len(), &layout.joints, scratch);
        out.fill(0.0);
        for (r, &c) in self.free.iter().enumerate() {
            out[c] = self.joint_force(layout, kinematics, state, &origin, r, scratch);
        }
    }

    /// The composite-rigid-body evaluation of [`Self::add_mass_matrix`], with the bodies' spatial
    /// inertias already in `scratch` ([`Self::body_spatial_inertias`] at `state`).
    fn add_composite_mass_matrix(
        &self,
        layout: &CompositeLayout,
        kinematics: &Kinematics,
        state: &KinematicsState,
        scratch: &mut DynamicsScratch,
        out: &mut [f64],
    ) {
        let n = self.free.len();
        let origin = state.pose(layout.root).translation;
        scratch.composites.fill(CompositeInertia::ZERO);
        self.accumulate_composites(0..self.bodies.len(), &layout.joints, scratch);
        self.joint_motions(layout, kinematics, state, &origin, &mut scratch.motions);
        for (j, partners) in layout.partners.iter().enumerate() {
            let (w, v) = scratch.motions[j];
            let (angular, linear) = scratch.composites[layout.owner_column[j].0].momentum(&w, &v);
            for &i in partners {
                let (wi, vi) = &scratch.motions[i];
                let m = wi.dot(&angular) + vi.dot(&linear);
                out[i * n + j] += m;
                if i != j {
                    out[j * n + i] += m;
                }
            }
        }
    }

    /// [`Self::add_mass_matrix`] as the sum over bodies (any joint structure).
    fn add_body_sum_mass_matrix(
        &self,
        kinematics: &Kinematics,
        state: &KinematicsState,
        scratch: &mut DynamicsScratch,
        out: &mut [f64],
    ) {
        let n = self.free.len();
        for body in &self.bodies {
            let pose = state.pose(body.body);
            let com = pose.rotation * body.mass_center;
            let inertia = pose.rotation * body.inertia * pose.rotation.transpose();
            let jacobian = state.jacobian(kinematics, body.body);
            for (i, column) in scratch.columns[..jacobian.coordinates.len()]
                .iter_mut()
                .enumerate()
            {
                *column = jacobian.linear[i] + jacobian.angular[i].cross(&com);
            }
            for (i, &ci) in jacobian.coordinates.iter().enumerate() {
                let Some(fi) = self.free_of[ci] else { continue };
                let (vi, wi) = (scratch.columns[i], jacobian.angular[i]);
                let iwi = inertia * wi;
                for (j, &cj) in jacobian.coordinates.iter().enumerate().take(i + 1) {
                    let Some(fj) = self.free_of[cj] else { continue };
                    let m = body.mass * vi.dot(&scratch.columns[j]) + iwi.dot(&jacobian.angular[j]);
                    out[fi * n + fj] += m;
                    if fi != fj {
                        out[fj * n + fi] += m;
                    }
                }
            }
        }
    }

    /// The diagonal entry `M_cc` of the joint-space mass matrix at the configuration of `state`: the
    /// inertia coordinate `c` sees with every other coordinate held (kg·m² or kg).
    pub fn diagonal_inertia(
        &self,
        kinematics: &Kinematics,
        state: &KinematicsState,
        c: CoordinateIndex,
    ) -> f64 {
        let mut total = 0.0;
        for body in &self.bodies {
            let jacobian = state.jacobian(kinematics, body.body);
            let Some(i) = jacobian.coordinates.iter().position(|&x| x == c) else {
                continue;
            };
            let pose = state.pose(body.body);
            let w_body = pose.rotation.transpose() * jacobian.angular[i];
            let v =
                jacobian.linear[i] + jacobian.angular[i].cross(&(pose.rotation * body.mass_center));
            total += body.mass * v.norm_squared() + w_body.dot(&(body.inertia * w_body));
        }
        total
    }

    /// Writes the generalized inertial and gravity forces `M(q) q̈ + c(q, q̇)` (model coordinate
    /// order; `q̈ = None` for zero, which gives the bias `c`) into `out`. `state` and `velocities`
    /// must be the kinematics and body velocities at (`q`, `qdot`).
    ///
    /// # Panics
    /// If a slice has the wrong length.
    #[allow(clippy::too_many_arguments)]
    pub fn inertial_forces(
        &self,
        kinematics: &Kinematics,
        q: &[f64],
        qdot: &[f64],
        qddot: Option<&[f64]>,
        difference: TrajectoryDifference,
        state: &KinematicsState,
        velocities: &[SpatialVelocity],
        scratch: &mut DynamicsScratch,
        out: &mut [f64],
    ) {
        let nc = self.n_coordinates;
        assert!(
            q.len() == nc && qdot.len() == nc && out.len() == nc,
            "inertial_forces: wrong lengths"
        );
        let (steps, epsilon, divisor): (&[f64], f64, f64) = match difference {
            TrajectoryDifference::Central => (&[1.0, -1.0], CENTRAL_STEP, 2.0 * CENTRAL_STEP),
            TrajectoryDifference::Forward => (&[1.0], FORWARD_STEP, FORWARD_STEP),
        };
        if difference == TrajectoryDifference::Forward {
            for (k, body) in self.bodies.iter().enumerate() {
                let pose = state.pose(body.body);
                let com = pose.rotation * body.mass_center;
                let v = &velocities[body.body];
                scratch.backward[k] = (v.linear + v.angular.cross(&com), v.angular);
            }
        }
        for &sign in steps {
            let forward = sign > 0.0;
            for c in 0..nc {
                scratch.q_shift[c] = q[c] + sign * epsilon * qdot[c];
                scratch.qdot_shift[c] = match qddot {
                    Some(a) => qdot[c] + sign * epsilon * a[c],
                    None => qdot[c],
                };
            }
            kinematics.update(&scratch.q_shift, &mut scratch.shifted);
            kinematics.body_velocities(
                &scratch.shifted,
                &scratch.qdot_shift,
                &mut scratch.shifted_velocities,
            );
            let target = if forward {
                &mut scratch.forward
            } else {
                &mut scratch.backward
            };
            for (k, body) in self.bodies.iter().enumerate() {
                let pose = scratch.shifted.pose(body.body);
                let com = pose.rotation * body.mass_center;
                let v = &scratch.shifted_velocities[body.body];
                target[k] = (v.linear + v.angular.cross(&com), v.angular);
            }
        }
        out.fill(0.0);
        for (k, body) in self.bodies.iter().enumerate() {
            let pose = state.pose(body.body);
            let com = pose.rotation * body.mass_center;
            let inertia = pose.rotation * body.inertia * pose.rotation.transpose();
            let a = (scratch.forward[k].0 - scratch.backward[k].0) / divisor;
            let alpha = (scratch.forward[k].1 - scratch.backward[k].1) / divisor;
            let w = velocities[body.body].angular;
            let force = body.mass * (a - self.gravity);
            let moment = inertia * alpha + w.cross(&(inertia * w));
            let jacobian = state.jacobian(kinematics, body.body);
            for (i, &c) in jacobian.coordinates.iter().enumerate() {
                let jw = jacobian.angular[i];
                let jv = jacobian.linear[i] + jw.cross(&com);
                out[c] += jv.dot(&force) + jw.dot(&moment);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::test_model::{TEST_Q, TEST_QDOT, test_model};

    /// The composite-rigid-body mass matrix equals the body sum (the definition) to round-off.
    fn assert_composite_matches_body_sum(model: &Model, q: &[f64]) {
        let kinematics = Kinematics::new(model).expect("kinematics");
        let dynamics = JointSpaceDynamics::new(model, &kinematics);
        let layout = dynamics
            .composite
            .as_ref()
            .expect("one joint per coordinate");
        let mut state = kinematics.new_state();
        kinematics.update(q, &mut state);
        let mut scratch = dynamics.new_scratch(&kinematics);
        let n = dynamics.n_free();
        let (mut composite, mut sum) = (vec![0.0; n * n], vec![0.0; n * n]);
        dynamics.body_spatial_inertias(layout, &state, &mut scratch);
        dynamics.add_composite_mass_matrix(
            layout,
            &kinematics,
            &state,
            &mut scratch,
            &mut composite,
        );
        dynamics.add_body_sum_mass_matrix(&kinematics, &state, &mut scratch, &mut sum);
        let scale = sum.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        for (k, (a, b)) in composite.iter().zip(&sum).enumerate() {
            assert!(
                (a - b).abs() <= 1e-12 * scale,
                "M[{}][{}]: composite {a}, body sum {b}",
                k / n,
                k % n
            );
        }
    }

    /// The recursive bias equals the central trajectory difference (≈ 10⁻¹⁰ relative) to 10⁻⁷.
    fn assert_recursive_bias_matches_difference(model: &Model, q: &[f64], qdot: &[f64]) {
        let kinematics = Kinematics::new(model).expect("kinematics");
        let dynamics = JointSpaceDynamics::new(model, &kinematics);
        assert!(dynamics.composite.is_some());
        let mut state = kinematics.new_state();
        kinematics.update(q, &mut state);
        let mut velocities = vec![SpatialVelocity::default(); kinematics.n_bodies()];
        kinematics.body_velocities(&state, qdot, &mut velocities);
        let mut scratch = dynamics.new_scratch(&kinematics);
        let nc = model.coordinates.len();
        let (mut recursive, mut difference) = (vec![0.0; nc], vec![0.0; nc]);
        dynamics.bias_forces(
            &kinematics,
            q,
            qdot,
            &state,
            &velocities,
            &mut scratch,
            &mut recursive,
        );
        dynamics.inertial_forces(
            &kinematics,
            q,
            qdot,
            None,
            TrajectoryDifference::Central,
            &state,
            &velocities,
            &mut scratch,
            &mut difference,
        );
        let scale = difference.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        for &c in dynamics.free_coordinates() {
            assert!(
                (recursive[c] - difference[c]).abs() <= 1e-7 * scale,
                "{}: recursive {}, difference {}",
                model.coordinates[c].name,
                recursive[c],
                difference[c]
            );
        }
    }

    #[test]
    fn recursive_bias_matches_the_trajectory_difference() {
        let mut model = test_model();
        for (k, body) in model.bodies.iter_mut().enumerate().skip(1) {
            let x = k as f64;
            body.mass = 0.5 + 0.3 * x;
            body.mass_center = [0.02 * x, -0.1 + 0.01 * x, 0.03];
            body.inertia = [0.02 * x, 0.015, 0.01 + 0.002 * x, 0.001, -0.002, 0.0005 * x];
        }
        assert_recursive_bias_matches_difference(&model, &TEST_Q, &TEST_QDOT);
        let thesis = thesis_model();
        let (q, qdot) = thesis_state(&thesis);
        assert_recursive_bias_matches_difference(&thesis, &q, &qdot);
    }

    fn thesis_model() -> Model {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../models/osim/OS4_gait14dof15musc_2act_LTFP_VR_DynAct.osim");
        Model::from_osim_file(&path).expect("thesis model")
    }

    /// A pose far from the origin with every coordinate away from zero, and fast speeds (the
    /// prosthetic ankle at 150 rad/s).
    fn thesis_state(model: &Model) -> (Vec<f64>, Vec<f64>) {
        let q = model
            .coordinates
            .iter()
            .enumerate()
            .map(|(k, c)| match c.name.as_str() {
                "pelvis_tx" => 7.5,
                "pelvis_ty" => 0.95,
                "pelvis_tz" => -0.4,
                _ if c.locked => c.default_value,
                _ => 0.3 * ((k as f64) * 1.7).sin(),
            })
            .collect();
        let qdot = model
            .coordinates
            .iter()
            .enumerate()
            .map(|(k, c)| match c.name.as_str() {
                _ if c.locked => 0.0,
                "ankle_angle_l" => 150.0,
                _ => 3.0 * ((k as f64) * 0.9).cos(),
            })
            .collect();
        (q, qdot)
    }

    #[test]
    fn composite_mass_matrix_matches_the_body_sum_on_the_test_model() {
        let mut model = test_model();
        // Off-centre masses and full inertia tensors, so every term of the composite inertia counts.
        for (k, body) in model.bodies.iter_mut().enumerate().skip(1) {
            let x = k as f64;
            body.mass = 0.5 + 0.3 * x;
            body.mass_center = [0.02 * x, -0.1 + 0.01 * x, 0.03];
            body.inertia = [0.02 * x, 0.015, 0.01 + 0.002 * x, 0.001, -0.002, 0.0005 * x];
        }
        assert_composite_matches_body_sum(&model, &TEST_Q);
    }

    /// The thesis model's dynamics at [`thesis_state`], kinematics and body velocities evaluated.
    struct ThesisAtState {
        model: Model,
        q: Vec<f64>,
        qdot: Vec<f64>,
        kinematics: Kinematics,
        dynamics: JointSpaceDynamics,
        state: KinematicsState,
        velocities: Vec<SpatialVelocity>,
        scratch: DynamicsScratch,
    }

    impl ThesisAtState {
        fn new() -> ThesisAtState {
            let model = thesis_model();
            let (q, qdot) = thesis_state(&model);
            let kinematics = Kinematics::new(&model).expect("kinematics");
            let dynamics = JointSpaceDynamics::new(&model, &kinematics);
            let mut state = kinematics.new_state();
            kinematics.update(&q, &mut state);
            let mut velocities = vec![SpatialVelocity::default(); kinematics.n_bodies()];
            kinematics.body_velocities(&state, &qdot, &mut velocities);
            let scratch = dynamics.new_scratch(&kinematics);
            ThesisAtState {
                model,
                q,
                qdot,
                kinematics,
                dynamics,
                state,
                velocities,
                scratch,
            }
        }

        /// The whole evaluation: M (free × free) and c (model coordinates).
        fn whole(&mut self) -> (Vec<f64>, Vec<f64>) {
            let (n, nc) = (self.dynamics.n_free(), self.model.coordinates.len());
            let (mut mass, mut bias) = (vec![0.0; n * n], vec![0.0; nc]);
            self.dynamics.add_mass_matrix_and_bias_forces(
                &self.kinematics,
                &self.q,
                &self.qdot,
                &self.state,
                &self.velocities,
                &mut self.scratch,
                &mut mass,
                &mut bias,
            );
            (mass, bias)
        }
    }

    #[test]
    fn combined_mass_and_bias_equal_the_separate_evaluations_bit_for_bit() {
        let mut t = ThesisAtState::new();
        let (n, nc) = (t.dynamics.n_free(), t.model.coordinates.len());
        let (mut mass, mut bias) = (vec![0.0; n * n], vec![0.0; nc]);
        t.dynamics
            .add_mass_matrix(&t.kinematics, &t.state, &mut t.scratch, &mut mass);
        t.dynamics.bias_forces(
            &t.kinematics,
            &t.q,
            &t.qdot,
            &t.state,
            &t.velocities,
            &mut t.scratch,
            &mut bias,
        );
        let (mass_both, bias_both) = t.whole();
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&mass), bits(&mass_both));
        assert_eq!(bits(&bias), bits(&bias_both));
        assert!(mass.iter().any(|&m| m != 0.0) && bias.iter().any(|&b| b != 0.0));
    }

    /// Every choice of rows tried (each single row, the prosthesis, a hip and its foot's rows, all
    /// rows) gives exactly the whole evaluation's rows of M and entries of c, and leaves the rest.
    #[test]
    fn partial_rows_equal_the_whole_evaluation_bit_for_bit() {
        let mut t = ThesisAtState::new();
        let (mass, bias) = t.whole();
        let ThesisAtState {
            model,
            qdot,
            kinematics,
            dynamics,
            state,
            mut scratch,
            ..
        } = t;
        let (n, nc) = (dynamics.n_free(), model.coordinates.len());
        let free_of = |name: &str| {
            let c = model.coordinates.iter().position(|c| c.name == name);
            dynamics.free_index(c.expect(name)).expect(name)
        };
        let mut choices: Vec<Vec<usize>> = (0..n).map(|r| vec![r]).collect();
        choices.push(vec![free_of("knee_angle_l"), free_of("ankle_angle_l")]);
        choices.push(vec![free_of("hip_flexion_r"), free_of("ankle_angle_r")]);
        choices.push((0..n).collect());
        let bits = |x: f64| x.to_bits();
        for rows in choices {
            let partial = dynamics.partial_rows(&kinematics, &rows).expect("layout");
            let (mut mass_rows, mut bias_rows) = (vec![7.0; n * n], vec![7.0; nc]);
            for &r in &rows {
                mass_rows[r * n..(r + 1) * n].fill(0.0);
            }
            dynamics.add_rows_of_mass_matrix_and_bias_forces(
                &partial,
                &kinematics,
                &qdot,
                &state,
                &mut scratch,
                &mut mass_rows,
                &mut bias_rows,
            );
            for i in 0..n {
                let wanted = rows.contains(&i);
                for j in 0..n {
                    let expected = if wanted { mass[i * n + j] } else { 7.0 };
                    assert_eq!(
                        bits(mass_rows[i * n + j]),
                        bits(expected),
                        "rows {rows:?}: M[{i}][{j}]"
                    );
                }
                let c = dynamics.free_coordinates()[i];
                let expected = if wanted { bias[c] } else { 7.0 };
                assert_eq!(bits(bias_rows[c]), bits(expected), "rows {rows:?}: c[{c}]");
            }
        }
    }

    #[test]
    fn composite_mass_matrix_matches_the_body_sum_on_the_thesis_model() {
        let model = thesis_model();
        let (q, _) = thesis_state(&model);
        assert_composite_matches_body_sum(&model, &q);
    }
}
