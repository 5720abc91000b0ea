//! musculo — the musculoskeletal simulator of tfa: OpenSim model import, kinematics and muscle path
//! geometry, Thelen-2003 muscles, activation actuators, limit forces and Hunt–Crossley foot contact,
//! stepped by tfa's own joint-space dynamics in OpenSim's generalized coordinates (the default) or on
//! a rapier3d-f64 multibody (`DynamicsBackend::Rapier`); inverse dynamics and static optimization.
#![forbid(unsafe_code)]

pub mod dynamics;
pub mod forces;
pub mod geometry;
pub mod inverse_dynamics;
pub mod kinematics;
pub mod model;
pub mod motion;
pub mod multibody;
pub mod muscle;
pub mod osim;
pub mod sim;
pub mod static_opt;

pub use model::{Model, ModelError};
