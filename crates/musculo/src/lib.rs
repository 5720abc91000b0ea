//! musculo — the musculoskeletal simulator of tfa: OpenSim model import, kinematics and muscle path
//! geometry, Thelen-2003 muscles, activation actuators, limit forces and Hunt–Crossley foot contact on a
//! rapier3d multibody.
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
