#![doc = include_str!("README.md")]

pub mod commands;
pub mod critical;
pub mod exceedance;
pub mod loads;
pub mod magnet;
pub mod params;
pub mod scenario;
pub mod state_matrix;
pub mod stochastic;
