//! The pseudo-excitation method (PEM, Lin Jiahao et al.; methods.md §2): the exact time-varying
//! variance σ²(t) of a linear(ised) vehicle–guideway passage over a Gaussian irregularity, with
//! no sampling error, at the cost of two deterministic passages per frequency line.
//!
//! - [`lines`]: the synthesiser's cells grouped into lines, refined at critical frequencies;
//! - [`critical`]: those frequencies (span and vehicle modes, load-passing lines);
//! - [`engine`]: the cosine/sine pseudo-profiles, the passages (parallel over lines, summed in
//!   line order) and σ(t), σ_ẏ(t), the evolutionary PSD;
//! - [`gaussian`]: what follows from σ(t) for a Gaussian response (ν₀⁺(t), the probability of a
//!   clamped current).
//!
//! Exact when the system is linear and the input Gaussian; the maglev car is linearised about its
//! levitation equilibrium ([`crate::vehicle::MaglevCar::linearised`]), so current clamping and the
//! curvature of F = K_e(I/h)² are neglected.

pub mod critical;
pub mod engine;
pub mod gaussian;
pub mod lines;

pub use engine::{
    PemOptions, PemResponse, PemSystem, Quadrature, VehicleFactory, central_rate, pseudo_excitation,
};
pub use lines::{CriticalFrequency, Line, group_lines, lines_for_count};

#[cfg(test)]
mod tests;
