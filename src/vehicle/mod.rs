//! Vehicles behind one interface (model-vfife.md §3–4).
//!
//! Contract (§4): force points ride at x_i(t) = x_ref(t) + s_i with fixed offsets s_i (forward
//! positive, front point first); given the rail at the points at step n (deflection w = u_y,
//! slope ∂w/∂x, irregularity r and r′, all upward positive) a vehicle returns the **downward force
//! magnitudes** F_i on the guideway (applied as P_y = −F_i) and then advances its own state by one
//! central-difference step. Rates are backward differences over Δt, so they contain the
//! convective terms v∂w/∂x and v r′ automatically (§3.5).

pub mod maglev_car;
pub mod magnet;
pub mod mass_excitation;
pub mod moving_force;
pub mod sprung_mass;

pub use maglev_car::{MaglevCar, MaglevCarParams};
pub use magnet::{MagnetParams, PdMagnet};
pub use mass_excitation::{BodyForces, SampledBodyForces, band_limited_white_noise};
pub use moving_force::MovingForces;
pub use sprung_mass::{SprungMass, SprungMassParams};

use crate::error::Result;

/// The rail at one force point at step n.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RailSample {
    /// Track position x [m].
    pub x_m: f64,
    /// Guideway deflection w = u_y [m] (upward positive; 0 on rigid ground).
    pub w_m: f64,
    /// Guideway slope ∂w/∂x [1].
    pub slope: f64,
    /// Irregularity r [m] (upward positive).
    pub r_m: f64,
    /// Irregularity slope r′ [1].
    pub r_slope: f64,
}

/// An output channel: name (conventions: unit suffix) and unit string.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ChannelSpec {
    /// Channel name, e.g. `magnet1_force_n`.
    pub name: String,
    /// Unit string (conventions.md §1.4).
    pub unit: &'static str,
}

impl ChannelSpec {
    /// A channel.
    pub fn new(name: impl Into<String>, unit: &'static str) -> Self {
        Self {
            name: name.into(),
            unit,
        }
    }
}

/// Kind of a non-fatal event counted during a passage.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EventKind {
    /// PD current clamped at 0 A.
    CurrentClampedAtZero,
    /// PD current clamped at `max_current_a`.
    CurrentClampedAtMax,
    /// Sprung-mass contact force P_c < 0 (§4.2).
    LossOfContact,
}

impl EventKind {
    /// Human-readable name.
    pub fn as_str(self) -> &'static str {
        match self {
            EventKind::CurrentClampedAtZero => "current clamped at 0 A",
            EventKind::CurrentClampedAtMax => "current clamped at max_current_a",
            EventKind::LossOfContact => "loss of contact",
        }
    }
}

/// A counted warning: how often, and where it first happened.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Event {
    /// What happened.
    pub kind: EventKind,
    /// Force point (magnet) number, 1-based in travel order.
    pub point: usize,
    /// Number of steps in which it happened.
    pub count: u64,
    /// Time of the first occurrence [s].
    pub first_time_s: f64,
    /// Track position of the point at the first occurrence [m].
    pub first_station_m: f64,
}

/// Counts events per (kind, point) without allocating after the first occurrence.
#[derive(Debug, Clone, Default)]
pub struct EventLog {
    events: Vec<Event>,
}

impl EventLog {
    /// Records one occurrence.
    pub fn record(&mut self, kind: EventKind, point: usize, t_s: f64, x_m: f64) {
        if let Some(e) = self
            .events
            .iter_mut()
            .find(|e| e.kind == kind && e.point == point)
        {
            e.count += 1;
        } else {
            self.events.push(Event {
                kind,
                point,
                count: 1,
                first_time_s: t_s,
                first_station_m: x_m,
            });
        }
    }

    /// All events so far, in order of first occurrence.
    pub fn events(&self) -> &[Event] {
        &self.events
    }

    /// Forgets everything.
    pub fn clear(&mut self) {
        self.events.clear();
    }
}

/// A vehicle that loads the guideway at moving force points.
pub trait Vehicle {
    /// Offsets s_i of the force points from the reference point [m], forward positive, front
    /// point first.
    fn point_offsets_m(&self) -> &[f64];

    /// Resets the vehicle to its initial state (static equilibrium on rigid ground, at rest) for
    /// a run with time step `dt_s`.
    fn prepare(&mut self, dt_s: f64) -> Result<()>;

    /// From the state at step n (time `t_s`) and the rail at the points, writes the downward force
    /// magnitudes on the guideway into `force_n`. Errors on magnet contact.
    fn compute_forces(&mut self, t_s: f64, rail: &[RailSample], force_n: &mut [f64]) -> Result<()>;

    /// Advances the internal state n → n+1 with the forces of the last
    /// [`compute_forces`](Vehicle::compute_forces). Errors if the state became non-finite.
    fn advance(&mut self, t_s: f64) -> Result<()>;

    /// The vehicle's output channels.
    fn channels(&self) -> Vec<ChannelSpec>;

    /// Writes the channel values of step n (same order as [`channels`](Vehicle::channels));
    /// called after [`advance`](Vehicle::advance) of step n.
    fn record(&self, out: &mut [f64]);

    /// Non-fatal events counted so far.
    fn events(&self) -> &[Event];
}
