#![doc = include_str!("README.md")]

pub mod critical;
pub mod exceedance;
pub mod loads;
pub mod magnet;
pub mod params;
pub mod response;
pub mod scenario;
pub mod stability;
pub mod state_matrix;
pub mod stochastic;
