//! Foot placement targets of the end-effector reward term (a walking lever; DeepMimic's r_e).
//!
//! ```text
//! e_feet(q, f) = Σ_s ‖ (c_s(q) − p(q)) − (c_s(q̂(f)) − p(q̂(f))) ‖²        (m²)
//! r_feet       = exp(−k · e_feet)
//! ```
//!
//! c_s is the world position of contact sphere s's centre (every sphere of every foot: the thesis model's
//! heel and two toe spheres per foot), p the pelvis origin (`pelvis_tx`, `pelvis_ty`, `pelvis_tz`) and
//! q̂(f) the reference's coordinates at frame f; both positions come from the model's own forward
//! kinematics, so the reference's sphere positions are what the model would show in the reference pose.
//! Relative to the pelvis (Peng et al. 2018, §5: "end-effector positions … relative to the root"), so a
//! pelvis that lags the reference is the goal term's concern, not this one's.
//!
//! Why: none of the thesis's terms sees the feet. Joint angles alone let a policy keep the intact foot on
//! its toes (heel 11–15 cm up, the ankle error small against the summed joint error) and drag it with
//! the pelvis — the stance foot then stays where it is *relative to the pelvis*, while the reference's
//! planted foot moves backwards under it at walking speed. Both show here: 10 cm of heel height costs
//! 0.01 m², a dragged foot 30 cm off its reference place 0.09 m² per sphere.

use musculo::kinematics::Pose;
use musculo::sim::SimPlan;
use nalgebra::Vector3;

use crate::imitation::Imitation;

/// Per imitation frame, each contact sphere's centre relative to the pelvis origin (m, world axes) in
/// the reference pose.
#[derive(Debug, Clone, PartialEq)]
pub struct FootTargets {
    /// `n_frames × n_spheres`, frame-major.
    relative: Vec<Vector3<f64>>,
    n_spheres: usize,
    /// Model indices of `pelvis_tx`, `pelvis_ty`, `pelvis_tz`.
    pelvis: [usize; 3],
}

impl FootTargets {
    /// The targets of every frame of `imitation`, by the forward kinematics of `plan`'s model.
    pub fn of_imitation(imitation: &Imitation, plan: &SimPlan) -> FootTargets {
        let mut poses = vec![Pose::IDENTITY; plan.model.bodies.len()];
        let pelvis = imitation.pelvis_indices();
        let n_spheres = plan.spheres.len();
        let mut relative = Vec::with_capacity(imitation.n_frames() * n_spheres);
        for f in 0..imitation.n_frames() {
            relative.extend(sphere_offsets(
                plan,
                pelvis,
                imitation.coordinates(f),
                &mut poses,
            ));
        }
        FootTargets {
            relative,
            n_spheres,
            pelvis,
        }
    }

    /// Number of frames.
    pub fn n_frames(&self) -> usize {
        self.relative.len().checked_div(self.n_spheres).unwrap_or(0)
    }

    /// The targets of `frame` (clamped to the last frame), one per contact sphere (plan order).
    pub fn frame(&self, frame: usize) -> &[Vector3<f64>] {
        let f = frame.min(self.n_frames().saturating_sub(1));
        &self.relative[f * self.n_spheres..(f + 1) * self.n_spheres]
    }

    /// e_feet: Σ over the spheres of the squared distance (m²) between the model's sphere offsets at
    /// `q` and the targets of `frame`. `poses` is scratch (one per body).
    pub fn squared_error(
        &self,
        plan: &SimPlan,
        q: &[f64],
        frame: usize,
        poses: &mut [Pose],
    ) -> f64 {
        sphere_offsets(plan, self.pelvis, q, poses)
            .zip(self.frame(frame))
            .map(|(c, t)| (c - t).norm_squared())
            .sum()
    }
}

/// Each sphere's centre minus the pelvis origin at coordinates `q` (world axes).
fn sphere_offsets<'a>(
    plan: &'a SimPlan,
    pelvis: [usize; 3],
    q: &[f64],
    poses: &'a mut [Pose],
) -> impl Iterator<Item = Vector3<f64>> + 'a {
    let origin = Vector3::new(q[pelvis[0]], q[pelvis[1]], q[pelvis[2]]);
    sphere_centres(plan, q, poses).map(move |c| c - origin)
}

/// Each contact sphere's centre (world, m; plan order) at coordinates `q`, by the model's forward
/// kinematics. `poses` is scratch (one per body).
pub(crate) fn sphere_centres<'a>(
    plan: &'a SimPlan,
    q: &[f64],
    poses: &'a mut [Pose],
) -> impl Iterator<Item = Vector3<f64>> + 'a {
    plan.kinematics.body_poses(q, poses);
    plan.spheres
        .iter()
        .map(move |s| poses[s.body].transform_point(&s.centre_in_body))
}
