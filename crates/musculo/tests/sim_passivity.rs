//! No energy from nowhere (issue 14 part 3): a passivity test of the simulator.
//!
//! **System.** A test copy of the thesis model made conservative ([`passive_model`]): the 15 muscles
//! and the 2 prosthesis actuators removed, Hunt–Crossley dissipation and static, dynamic and viscous
//! friction 0, limit damping 0 (the limit springs stay: they store energy). With friction 0 each
//! sphere's force acts along the ground normal through the sphere centre, so its power is exactly
//! −f_H dδ/dt: the exact motion keeps E constant.
//!
//! **Cases.** 5 poses × 3 heights, zero speeds, zero controls, default [`SimConfig`] (10-ms control
//! steps, 5 × 2-ms substeps). Poses ([`release_poses`]): the imitation frames of `data/175-FIX.csv`
//! where the right foot is lowest (frame 108, 56 mm below the left), the left (prosthetic) foot is
//! lowest (frame 41, 76 mm), both are level (frame 333, 0.2 mm), and frame 333 with the pelvis
//! listed +10° (sideways) or tilted −15° (leaning back, heels first). Heights: 2, 5 and 10 cm
//! clearance of the lowest sphere.
//!
//! **Energy** after every control step, E = T + V_g + V_c + V_l ([`energy`]):
//! - T = Σ ½ m |v_com|² + ½ ωᵀ I ω from the model's body inertias and `Sim::data().body_velocities`;
//!   at every step it must equal ½ q̇ᵀ M q̇ with M of `SimPlan::dynamics` (10⁻⁹ relative);
//! - V_g = −Σ m g·(x_com − p₀), p₀ on the ground plane;
//! - V_c = Σ (8/15) k^(3/2) √R δ^(5/2) over the penetrating spheres (= ∫ f_H dδ, k the pair's
//!   combined stiffness of `forces::contact`);
//! - V_l = K Δ² P(x/Δ) per limit side, x the distance beyond the limit, P(t) = ∫₀ᵗ S(s) s ds =
//!   2t⁵ − 5/2 t⁶ + 6/7 t⁷ for t ≤ 1 and 5/14 + (t² − 1)/2 beyond (S the quintic step of
//!   `forces::limit_force`).
//!
//! Both potentials are checked against Simpson quadrature of the library's own force functions
//! (`limit_spring_potential_integrates_the_limit_force`, `hertz_potential_integrates_the_contact_force`),
//! so a change of either force law fails here instead of passing unnoticed.
//!
//! **Criterion.** max over the steps of E(t) − E₀ ≤ 0.5 % of E₀, with V_g measured from the ground
//! plane. The ground is the zero because it is the system's only physical reference (the contact
//! surface): E₀ = m g (centre-of-mass height + drop) + the limit springs' start energy is the energy
//! the fall can at most hand to the floor — 689–763 J here, so 0.5 % is 3.4–3.8 J, 5–27 % of the
//! drop energy m g h (13–66 J for 2–10 cm, m g ≈ 660 N). A zero tied to the world origin would make
//! the bound arbitrary. Relative to m g h alone the bound would be 11–53 times tighter: tfa would
//! still pass (worst 0.17 % of m g h), rapier would not (up to 6.9 %); the start energy is used
//! because the integration error scales with the energy the crumpling body exchanges between T, V_g
//! and V_l (T ≈ 250 J by the termination height), not with the drop's.
//!
//! **Domain.** Each drop runs up to 1 s and is asserted while the pelvis is at or above 0.6 m, the
//! thesis environment's termination height: the lifeless model crumples, so that is 27–33 control
//! steps, 9–19 of them with a sphere in the ground (the landing of every foot, limit impacts of
//! both ankles and the hips and in some cases a knee). Beyond it the pelvis falls through the floor (only the
//! feet carry contact spheres) and the ragdoll tumbles into states no episode reaches; those figures
//! are printed, not asserted (last column): in 3 of 15 cases the pelvis Euler angles reach their
//! gimbal lock (pelvis_list → ±90°, M singular) — +24 % and twice a non-finite state — and three
//! more reach +0.42–0.57 % (the one examined, left foot first from 10 cm: for one step, at a stiff
//! impact with the pelvis 0.39 m under the floor). The rapier backend (quaternion root, no such singularity) stays within its in-domain
//! figures over the whole second.
//!
//! **The check can fail.** `an_energy_producing_contact_fails_the_check` steps every control step
//! that starts with a sphere leaving the ground by a copy of the model with the contact modulus
//! doubled (Hertz force ×2 on the way out; through snapshot/restore): every case fails, 0.72–3.1 % of
//! E₀. The same bug put in the source (`sphere_half_space_force`: f_H ×2 when δ̇ < 0, every substep;
//! tried locally, not committed) fails every case too: tfa 2.5–19.9 %, rapier 1.6–4.8 %.
//!
//! **Measured** (worst E(t) − E₀ in % of E₀, and J; 2-core VM, the whole file runs in ≈ 1.5 s):
//!
//! | pose, drop | tfa (default) | rapier, 5 × 2 ms | injected fault (tfa) | tfa, whole 1 s |
//! |---|---|---|---|---|
//! | right foot first, 2 cm | 0.0001 % (0.000 J) | 0.055 % (0.39 J) | 0.97 % | 0.000 % |
//! | right foot first, 5 cm | 0.0002 % (0.002 J) | 0.007 % (0.05 J) | 3.14 % | 0.000 % |
//! | right foot first, 10 cm | 0.0005 % (0.004 J) | 0.025 % (0.19 J) | 0.72 % | 0.000 % |
//! | left foot first, 2 cm | 0.0006 % (0.004 J) | 0.063 % (0.44 J) | 0.80 % | 0.42 % |
//! | left foot first, 5 cm | 0.0008 % (0.005 J) | 0.068 % (0.49 J) | 0.76 % | 0.001 % |
//! | left foot first, 10 cm | 0.0016 % (0.012 J) | 0.039 % (0.30 J) | 0.72 % | 0.57 % |
//! | both feet, 2 cm | 0.0001 % (0.001 J) | 0.051 % (0.35 J) | 0.85 % | 0.000 % |
//! | both feet, 5 cm | 0.0000 % (0.000 J) | 0.047 % (0.33 J) | 1.31 % | 0.000 % |
//! | both feet, 10 cm | 0.0000 % (0.000 J) | 0.017 % (0.13 J) | 1.30 % | 24 % (gimbal lock) |
//! | pelvis list +10°, 2 cm | 0.0008 % (0.006 J) | 0.131 % (0.92 J) | 0.84 % | 0.44 % |
//! | pelvis list +10°, 5 cm | 0.0053 % (0.038 J) | 0.154 % (1.11 J) | 0.94 % | non-finite (step 98) |
//! | pelvis list +10°, 10 cm | 0.0019 % (0.015 J) | 0.107 % (0.81 J) | 1.30 % | non-finite (step 71) |
//! | pelvis tilt −15°, 2 cm | 0.0001 % (0.001 J) | 0.035 % (0.25 J) | 0.80 % | 0.000 % |
//! | pelvis tilt −15°, 5 cm | 0.0002 % (0.001 J) | 0.005 % (0.04 J) | 1.04 % | 0.000 % |
//! | pelvis tilt −15°, 10 cm | 0.0143 % (0.109 J) | 0.016 % (0.12 J) | 1.69 % | 0.014 % |
//!
//! Both backends pass at the default step (tfa worst 0.014 %, rapier worst 0.154 %). Energy lost
//! (E below E₀, e.g. at the stiff limit impacts) is not asserted: the issue asks for no energy from
//! nowhere.

mod common;

use common::{repo, shared, thesis_model};
use musculo::Model;
use musculo::forces::contact::{SphereState, penetration_depth, sphere_half_space_force};
use musculo::forces::{CoordinateLimitParams, limit_force};
use musculo::kinematics::KinematicsState;
use musculo::motion::Motion;
use musculo::sim::{
    DynamicsBackend, InitialState, Sim, SimConfig, SimPlan, StepScheme, StepStatus,
};
use nalgebra::{Matrix3, Vector3};

/// Largest allowed rise of the total mechanical energy above its start, as a fraction of the start
/// energy measured from the ground plane (see the module doc).
const ALLOWED_EXCESS: f64 = 0.005;

/// Control steps of every drop (1 s at the default 10-ms control step).
const STEPS: usize = 100;

/// Drop heights (m): clearance of the lowest contact sphere above the ground at release.
const HEIGHTS: [f64; 3] = [0.02, 0.05, 0.10];

/// Pelvis height (m) below which the thesis environment terminates an episode
/// (`gait-env` `EpisodeConfig::min_pelvis_height`): no policy ever sees a state below it.
const MIN_PELVIS_HEIGHT: f64 = 0.6;

/// Sideways tilt (added to pelvis_list, rad) of one tilted-pelvis pose.
const PELVIS_LIST: f64 = 10.0 * std::f64::consts::PI / 180.0;
/// Backward lean (added to pelvis_tilt, rad) of the other tilted-pelvis pose.
const PELVIS_LEAN: f64 = -15.0 * std::f64::consts::PI / 180.0;

/// The thesis model with nothing that does or dissipates work except conservative forces: muscles and
/// prosthesis actuators removed, Hunt–Crossley dissipation and friction 0, limit damping 0 (the limit
/// springs stay: they store energy). `contact_scale` multiplies the contact modulus E (1 for the
/// passive model; the fault-injection test uses 2, which doubles every Hertz force).
fn passive_model(contact_scale: f64) -> Model {
    let mut model = thesis_model();
    model.muscles.clear();
    model.actuators.clear();
    for force in &mut model.contact_forces {
        for contact in &mut force.contacts {
            let p = &mut contact.params;
            p.stiffness *= contact_scale;
            p.dissipation = 0.0;
            p.static_friction = 0.0;
            p.dynamic_friction = 0.0;
            p.viscous_friction = 0.0;
        }
    }
    for limit in &mut model.limit_forces {
        limit.params.damping = 0.0;
    }
    model
}

/// ∫₀ᵗ S(s) s ds of Simbody's quintic step S(s) = 10s³ − 15s⁴ + 6s⁵ (0 below 0, 1 above 1), the
/// dimensionless potential of a limit spring whose stiffness ramps in with S.
fn ramp_potential(t: f64) -> f64 {
    if t <= 0.0 {
        0.0
    } else if t < 1.0 {
        t.powi(5) * (2.0 + t * (-2.5 + t * 6.0 / 7.0))
    } else {
        // 2 − 5/2 + 6/7 = 5/14 at t = 1, then the plain spring ½ t²
        5.0 / 14.0 + 0.5 * (t * t - 1.0)
    }
}

/// Potential energy (J) of the spring part of a `CoordinateLimitForce` at `q`: V with −dV/dq =
/// τ(q, 0) of [`limit_force`]. Above the upper limit τ = −K S(x/Δ) x with x = q − q_up, so
/// V = K Δ² P(x/Δ), P = [`ramp_potential`]; below the lower limit the same with x = q_low − q
/// (1 − S(1 − u) = S(u)). Zero inside the range.
fn limit_potential(p: &CoordinateLimitParams, q: f64) -> f64 {
    let d2 = p.transition * p.transition;
    p.upper_stiffness * d2 * ramp_potential((q - p.upper_limit) / p.transition)
        + p.lower_stiffness * d2 * ramp_potential((p.lower_limit - q) / p.transition)
}

/// Elastic energy (J) of a Hertz contact at penetration δ: ∫₀^δ f_H = (8/15) k^(3/2) √R δ^(5/2)
/// for f_H = (4/3) k δ √(R k δ) (`forces::contact`, k the pair's combined stiffness).
fn hertz_potential(stiffness: f64, radius: f64, depth: f64) -> f64 {
    if depth <= 0.0 {
        0.0
    } else {
        8.0 / 15.0 * stiffness.powf(1.5) * radius.sqrt() * depth.powf(2.5)
    }
}

/// The parts of the total mechanical energy (J).
#[derive(Debug, Clone, Copy)]
struct Energy {
    kinetic: f64,
    gravity: f64,
    contact: f64,
    limits: f64,
}

impl Energy {
    fn total(&self) -> f64 {
        self.kinetic + self.gravity + self.contact + self.limits
    }
}

/// A sphere's world state at the kinematics of `state`.
fn sphere_state(plan: &SimPlan, state: &KinematicsState, k: usize) -> SphereState {
    let sphere = &plan.spheres[k];
    let pose = state.pose(sphere.body);
    SphereState {
        centre: pose.transform_point(&sphere.centre_in_body).into(),
        velocity: [0.0; 3],
        angular_velocity: [0.0; 3],
        radius: sphere.radius,
    }
}

/// Total mechanical energy of the simulator's current state. Kinetic: Σ ½ m |v_com|² + ½ ωᵀ I ω from
/// the model's body inertias and the body velocities of `Sim::data()`; gravity: −Σ m g·(x_com − p)
/// with p on the ground plane (the zero is the contact surface); contact: Hertz potential of every
/// penetrating sphere; limits: spring potential of every limit force.
fn energy(sim: &Sim) -> Energy {
    let plan = sim.plan();
    let model = sim.model();
    let data = sim.data();
    let gravity = Vector3::from(model.gravity);
    let ground = Vector3::from(plan.spheres[0].half_space.point);
    let (mut kinetic, mut potential) = (0.0, 0.0);
    for (b, body) in model.bodies.iter().enumerate().skip(1) {
        let pose = data.kinematics.pose(b);
        let com_offset = pose.rotation * Vector3::from(body.mass_center);
        let v = &data.body_velocities[b];
        let v_com = v.linear + v.angular.cross(&com_offset);
        let [xx, yy, zz, xy, xz, yz] = body.inertia;
        let inertia = pose.rotation * Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz);
        let inertia = inertia * pose.rotation.transpose();
        kinetic +=
            0.5 * body.mass * v_com.norm_squared() + 0.5 * v.angular.dot(&(inertia * v.angular));
        potential -= body.mass * gravity.dot(&(pose.translation + com_offset - ground));
    }
    let contact = plan
        .spheres
        .iter()
        .enumerate()
        .map(|(k, s)| {
            let depth = penetration_depth(&sphere_state(plan, &data.kinematics, k), &s.half_space);
            hertz_potential(s.contact.stiffness, s.radius, depth)
        })
        .sum();
    let limits = plan
        .limits
        .iter()
        .map(|l| limit_potential(&l.params, data.q[l.coordinate]))
        .sum();
    Energy {
        kinetic,
        gravity: potential,
        contact,
        limits,
    }
}

/// Per foot (index of `SimPlan::feet`), the smallest clearance (m) of its spheres above the ground.
fn foot_clearances(plan: &SimPlan, state: &KinematicsState) -> Vec<f64> {
    let mut clearance = vec![f64::INFINITY; plan.feet.len()];
    for (k, s) in plan.spheres.iter().enumerate() {
        let gap = -penetration_depth(&sphere_state(plan, state, k), &s.half_space);
        clearance[s.foot] = clearance[s.foot].min(gap);
    }
    clearance
}

/// A release pose.
struct ReleasePose {
    name: String,
    coordinates: Vec<f64>,
}

/// The release poses: imitation frames of `data/175-FIX.csv` where the right foot, the left
/// (prosthetic) foot or both are lowest, and the both-feet frame with the pelvis tilted sideways and
/// leaning back.
fn release_poses(plan: &SimPlan) -> Vec<ReleasePose> {
    let model = &plan.model;
    let motion = Motion::read(&repo().join("data/175-FIX.csv"), model).expect("imitation data");
    let mut state = plan.kinematics.new_state();
    let right = plan
        .feet
        .iter()
        .position(|f| f == "foot_r")
        .expect("foot_r");
    let left = plan
        .feet
        .iter()
        .position(|f| f == "foot_l")
        .expect("foot_l");
    // (frame, right clearance − left clearance)
    let lead: Vec<(usize, f64)> = (0..motion.n_frames())
        .map(|frame| {
            plan.kinematics.update(motion.frame(frame), &mut state);
            let c = foot_clearances(plan, &state);
            (frame, c[right] - c[left])
        })
        .collect();
    let by = |key: &dyn Fn(f64) -> f64| {
        lead.iter()
            .copied()
            .min_by(|a, b| key(a.1).total_cmp(&key(b.1)))
            .expect("frames")
    };
    let (right_first, right_lead) = by(&|d| d);
    let (left_first, left_lead) = by(&|d| -d);
    let (both, both_lead) = by(&|d| d.abs());
    let frame = |f: usize| motion.frame(f).to_vec();
    let list = model.coordinate_index("pelvis_list").expect("pelvis_list");
    let tilt = model.coordinate_index("pelvis_tilt").expect("pelvis_tilt");
    let mut listed = frame(both);
    listed[list] += PELVIS_LIST;
    let mut leaning = frame(both);
    leaning[tilt] += PELVIS_LEAN;
    vec![
        ReleasePose {
            name: format!(
                "right foot first (frame {right_first}, {:.0} mm)",
                -right_lead * 1e3
            ),
            coordinates: frame(right_first),
        },
        ReleasePose {
            name: format!(
                "left foot first (frame {left_first}, {:.0} mm)",
                left_lead * 1e3
            ),
            coordinates: frame(left_first),
        },
        ReleasePose {
            name: format!("both feet (frame {both}, {:.1} mm)", both_lead.abs() * 1e3),
            coordinates: frame(both),
        },
        ReleasePose {
            name: format!(
                "frame {both}, pelvis list {:+.0}°",
                PELVIS_LIST.to_degrees()
            ),
            coordinates: listed,
        },
        ReleasePose {
            name: format!(
                "frame {both}, pelvis tilt {:+.0}°",
                PELVIS_LEAN.to_degrees()
            ),
            coordinates: leaning,
        },
    ]
}

/// Outcome of one drop.
#[derive(Debug, Clone, Copy)]
struct Drop {
    /// E₀ (J, gravity measured from the ground plane).
    start: f64,
    /// Largest E(t) − E₀ (J) while the pelvis is at or above [`MIN_PELVIS_HEIGHT`] (asserted).
    excess: f64,
    /// Control steps until the pelvis fell below [`MIN_PELVIS_HEIGHT`] (or [`STEPS`]).
    steps_in_domain: usize,
    /// Of those, steps with a sphere in the ground.
    contact_steps: usize,
    /// Largest E(t) − E₀ (J) over the whole run, pelvis below the floor included (reported only).
    excess_whole_run: f64,
    /// Step at which the state became non-finite, if it did (reported only).
    non_finite_at: Option<usize>,
}

/// The release state of `pose` dropped from `height`: the pelvis raised until the lowest sphere clears
/// the ground by `height`, every speed zero.
fn release_state(plan: &SimPlan, pose: &[f64], height: f64) -> InitialState {
    let ty = plan.model.coordinate_index("pelvis_ty").expect("pelvis_ty");
    let mut state = plan.kinematics.new_state();
    plan.kinematics.update(pose, &mut state);
    let lowest = foot_clearances(plan, &state)
        .into_iter()
        .fold(f64::INFINITY, f64::min);
    let mut coordinates = pose.to_vec();
    coordinates[ty] += height - lowest;
    InitialState {
        coordinates,
        speeds: vec![0.0; pose.len()],
    }
}

/// Drops `pose` from `height` with zero controls for [`STEPS`] control steps and measures the energy
/// after every one (also checking the kinetic energy against ½ q̇ᵀ M q̇ of `crate::dynamics`). With
/// `fault`, every control step that starts with a penetrating sphere moving out of the ground is
/// stepped by `fault` instead (same state, through snapshot/restore): an injected energy-producing bug.
/// (`Sim::restore` is documented for simulators of one plan; the two plans differ only in the contact
/// modulus, so every state vector has the same layout.)
fn release_and_measure(
    sim: &mut Sim,
    mut fault: Option<&mut Sim>,
    pose: &[f64],
    height: f64,
) -> Drop {
    let plan = sim.plan().clone();
    let ty = plan.model.coordinate_index("pelvis_ty").expect("pelvis_ty");
    sim.reset(&release_state(&plan, pose, height))
        .expect("reset");
    let start = energy(sim).total();
    let controls = vec![0.0; plan.n_controls()];
    let mut scratch = plan.dynamics.new_scratch(&plan.kinematics);
    let mut result = Drop {
        start,
        excess: 0.0,
        steps_in_domain: 0,
        contact_steps: 0,
        excess_whole_run: 0.0,
        non_finite_at: None,
    };
    let mut in_domain = true;
    for step in 0..STEPS {
        let status = match fault.as_deref_mut() {
            Some(faulty) if leaving_ground(sim) => {
                faulty.restore(&sim.snapshot()).expect("same layout");
                let status = faulty.step(&controls).expect("step");
                sim.restore(&faulty.snapshot()).expect("same layout");
                status
            }
            _ => sim.step(&controls).expect("step"),
        };
        if status != StepStatus::Ok {
            assert!(
                !in_domain,
                "non-finite state at step {step} above the termination height"
            );
            result.non_finite_at = Some(step);
            break;
        }
        in_domain &= sim.data().q[ty] >= MIN_PELVIS_HEIGHT;
        let e = energy(sim);
        let excess = e.total() - start;
        result.excess_whole_run = result.excess_whole_run.max(excess);
        if in_domain {
            result.excess = result.excess.max(excess);
            result.steps_in_domain += 1;
            result.contact_steps += usize::from(e.contact > 0.0);
            let quadratic = mass_matrix_kinetic_energy(sim, &mut scratch);
            assert!(
                (e.kinetic - quadratic).abs() <= 1e-9 * quadratic.max(1.0),
                "step {step}: Σ body kinetic energies {} J ≠ ½ q̇ᵀ M q̇ {quadratic} J",
                e.kinetic
            );
        }
    }
    result
}

/// ½ q̇ᵀ M q̇ (J) with the joint-space mass matrix of `SimPlan::dynamics` at the current state.
fn mass_matrix_kinetic_energy(sim: &Sim, scratch: &mut musculo::dynamics::DynamicsScratch) -> f64 {
    let plan = sim.plan();
    let data = sim.data();
    let free = plan.dynamics.free_coordinates();
    let n = free.len();
    let mut mass = vec![0.0; n * n];
    plan.dynamics
        .add_mass_matrix(&plan.kinematics, &data.kinematics, scratch, &mut mass);
    let mut sum = 0.0;
    for (i, &ci) in free.iter().enumerate() {
        for (j, &cj) in free.iter().enumerate() {
            sum += data.qdot[ci] * mass[i * n + j] * data.qdot[cj];
        }
    }
    0.5 * sum
}

/// Whether a penetrating sphere is moving out of the ground (its centre's normal speed > 0).
fn leaving_ground(sim: &Sim) -> bool {
    let plan = sim.plan();
    let data = sim.data();
    plan.spheres.iter().enumerate().any(|(k, s)| {
        let pose = data.kinematics.pose(s.body);
        let centre = pose.transform_point(&s.centre_in_body);
        let velocity = data.body_velocities[s.body].point_velocity(&pose.translation, &centre);
        let depth = penetration_depth(&sphere_state(plan, &data.kinematics, k), &s.half_space);
        depth > 0.0 && velocity.dot(&Vector3::from(s.half_space.normal)) > 0.0
    })
}

/// Every pose from every height with `config` (and with `fault`, see [`release_and_measure`]); prints one line per
/// case and returns every case's in-domain worst excess relative to E₀.
fn drop_every_case(config: SimConfig, fault: Option<SimConfig>) -> Vec<f64> {
    drop_every_case_of(passive_model(1.0), config, fault)
}

/// [`drop_every_case`] with another conservative model than [`passive_model`].
fn drop_every_case_of(model: Model, config: SimConfig, fault: Option<SimConfig>) -> Vec<f64> {
    let mut sim = Sim::new(shared(model), config).expect("builds");
    let mut faulty = fault.map(|c| Sim::new(shared(passive_model(2.0)), c).expect("builds"));
    let label = match (config.dynamics, fault.is_some()) {
        (_, true) => "fault: Hertz force ×2 while leaving the ground",
        (DynamicsBackend::Tfa, false) => "tfa",
        (DynamicsBackend::Rapier, false) => "rapier",
    };
    let mut excesses = Vec::new();
    for pose in release_poses(sim.plan()) {
        for &height in &HEIGHTS {
            let d = release_and_measure(&mut sim, faulty.as_mut(), &pose.coordinates, height);
            let relative = d.excess / d.start;
            excesses.push(relative);
            let beyond = match d.non_finite_at {
                Some(step) => format!("non-finite at step {step}"),
                None => format!("{:+.3} %", 100.0 * d.excess_whole_run / d.start),
            };
            println!(
                "{label}: {}, {:.0} cm: E₀ {:.1} J, worst excess {:+.4} % of E₀ ({:+.3} J) over \
                 {} steps ({} in contact); whole 1 s, pelvis under the floor included: {beyond}",
                pose.name,
                height * 100.0,
                d.start,
                100.0 * relative,
                d.excess,
                d.steps_in_domain,
                d.contact_steps,
            );
        }
    }
    let worst = excesses.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    println!("{label}: worst excess {:+.4} % of E₀", 100.0 * worst);
    excesses
}

/// The spring potential integrates the limit force: V(q) = −∫ τ(q, 0) dq from inside the range,
/// for every limit of the thesis model, through the transition and beyond (Simpson's rule).
#[test]
fn limit_spring_potential_integrates_the_limit_force() {
    let model = passive_model(1.0);
    for limit in &model.limit_forces {
        let p = &limit.params;
        let middle = 0.5 * (p.upper_limit + p.lower_limit);
        for target in [
            p.upper_limit + 0.3 * p.transition,
            p.upper_limit + 2.0 * p.transition,
            p.lower_limit - 0.7 * p.transition,
            p.lower_limit - 3.0 * p.transition,
        ] {
            let integral = simpson(|q| limit_force(p, q, 0.0), middle, target);
            let v = limit_potential(p, target);
            assert!(v > 0.0);
            assert!(
                (v + integral).abs() <= 1e-8 * v,
                "{} at {target}: V {v} vs −∫τ {}",
                limit.name,
                -integral
            );
        }
    }
}

/// ∫ₐᵇ f by Simpson's rule on 2000 intervals.
fn simpson(f: impl Fn(f64) -> f64, a: f64, b: f64) -> f64 {
    let n = 2000;
    let h = (b - a) / n as f64;
    let weighted: f64 = (0..=n)
        .map(|i| {
            let weight = if i == 0 || i == n {
                1.0
            } else if i % 2 == 1 {
                4.0
            } else {
                2.0
            };
            weight * f(a + i as f64 * h)
        })
        .sum();
    weighted * h / 3.0
}

/// The Hertz potential integrates the contact force: (8/15) k^(3/2) √R δ^(5/2) = ∫₀^δ f dδ of
/// `sphere_half_space_force` at rest, for every sphere of the thesis model (Simpson's rule).
#[test]
fn hertz_potential_integrates_the_contact_force() {
    let sim = Sim::new(shared(passive_model(1.0)), common::default_config()).expect("builds");
    for s in &sim.plan().spheres {
        let normal = Vector3::from(s.half_space.normal);
        let surface = Vector3::from(s.half_space.point);
        let force_at = |depth: f64| {
            let centre = surface + normal * (s.radius - depth);
            let state = SphereState {
                centre: centre.into(),
                velocity: [0.0; 3],
                angular_velocity: [0.0; 3],
                radius: s.radius,
            };
            Vector3::from(sphere_half_space_force(&s.contact, &state, &s.half_space).force)
                .dot(&normal)
        };
        for depth in [0.002, 0.01, 0.03] {
            let integral = simpson(force_at, 0.0, depth);
            let v = hertz_potential(s.contact.stiffness, s.radius, depth);
            // f ∝ δ^(3/2) is not smooth at δ = 0, so Simpson's rule converges slower than h⁴ there;
            // 2000 intervals keep it well within 10⁻⁶ relative.
            assert!(
                (v - integral).abs() <= 1e-6 * v,
                "{} at {depth} m: V {v} vs ∫f {integral}",
                s.name
            );
        }
    }
}

/// The default simulator (tfa backend, 5 × 2-ms substeps) creates no energy.
#[test]
fn passive_drops_create_no_energy() {
    let worst = drop_every_case(common::default_config(), None)
        .into_iter()
        .fold(f64::NEG_INFINITY, f64::max);
    assert!(
        worst <= ALLOWED_EXCESS,
        "the energy rose {:.3} % above its start (allowed {:.1} %)",
        100.0 * worst,
        100.0 * ALLOWED_EXCESS
    );
}

/// The passive model with the two prosthesis actuators kept idle (activation 0 from the start, controls
/// 0, so they apply no force): the simulator sees actuated coordinates no muscle crosses, which
/// [`StepScheme::Multirate`] sub-cycles; with either step scheme no energy is created.
#[test]
fn passive_drops_create_no_energy_with_idle_prosthesis_actuators() {
    let mut model = passive_model(1.0);
    model.actuators = thesis_model().actuators;
    for actuator in &mut model.actuators {
        if let Some(activation) = &mut actuator.params.activation {
            activation.default_activation = 0.0;
        }
    }
    for step in [StepScheme::Dyadic, StepScheme::Multirate] {
        let config = SimConfig {
            step,
            ..common::default_config()
        };
        let sim = Sim::new(shared(model.clone()), config).expect("builds");
        assert_eq!(
            sim.plan().multirate.fast_coordinates.len(),
            2,
            "the prosthetic knee and ankle are the fast coordinates"
        );
        let worst = drop_every_case_of(model.clone(), config, None)
            .into_iter()
            .fold(f64::NEG_INFINITY, f64::max);
        assert!(
            worst <= ALLOWED_EXCESS,
            "{step:?}: the energy rose {:.3} % above its start (allowed {:.1} %)",
            100.0 * worst,
            100.0 * ALLOWED_EXCESS
        );
    }
}

/// The rapier backend at the same default step creates no energy.
#[test]
fn passive_drops_create_no_energy_rapier() {
    let config = SimConfig {
        dynamics: DynamicsBackend::Rapier,
        ..common::default_config()
    };
    let worst = drop_every_case(config, None)
        .into_iter()
        .fold(f64::NEG_INFINITY, f64::max);
    assert!(
        worst <= ALLOWED_EXCESS,
        "rapier: the energy rose {:.3} % above its start (allowed {:.1} %)",
        100.0 * worst,
        100.0 * ALLOWED_EXCESS
    );
}

/// The check can fail: with the Hertz force doubled whenever a sphere leaves the ground (the contact
/// gives back more than it stored) every case fails the check.
#[test]
fn an_energy_producing_contact_fails_the_check() {
    let excesses = drop_every_case(common::default_config(), Some(common::default_config()));
    for (case, excess) in excesses.into_iter().enumerate() {
        assert!(
            excess > ALLOWED_EXCESS,
            "case {case}: the injected fault raised the energy only {:.3} %",
            100.0 * excess
        );
    }
}
