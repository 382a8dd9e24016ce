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
pub use magnet::{MagnetLaw, MagnetParams, PdMagnet, TangentMagnet};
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
    /// Guideway slope ∂w/∂x [1] (0 for a vehicle that does not ask for slopes,
    /// [`Vehicle::needs_rail_slopes`]).
    pub slope: f64,
    /// Irregularity r [m] (upward positive).
    pub r_m: f64,
    /// Irregularity slope r′ [1] (0 unless the vehicle asks for slopes).
    pub r_slope: f64,
}

/// The rail at every force point at step n, structure of arrays: entry i of each field is point
/// i, in the order of [`Vehicle::point_offsets_m`] (the fields of [`RailSample`]). The passage
/// fills each field for all points in one vectorised pass, and a vehicle reads them the same way.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Rail {
    /// Track positions x [m].
    pub x_m: Vec<f64>,
    /// Guideway deflections w = u_y [m] (upward positive; 0 on rigid ground).
    pub w_m: Vec<f64>,
    /// Guideway slopes ∂w/∂x [1] (0 for a vehicle that does not ask for slopes).
    pub slope: Vec<f64>,
    /// Irregularity r [m] (upward positive).
    pub r_m: Vec<f64>,
    /// Irregularity slopes r′ [1] (0 unless the vehicle asks for slopes).
    pub r_slope: Vec<f64>,
}

impl Rail {
    /// `points` points, all fields 0.
    pub fn zeros(points: usize) -> Self {
        let z = || vec![0.0; points];
        Self {
            x_m: z(),
            w_m: z(),
            slope: z(),
            r_m: z(),
            r_slope: z(),
        }
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.x_m.len()
    }

    /// Whether there are no points.
    pub fn is_empty(&self) -> bool {
        self.x_m.is_empty()
    }

    /// Point `i`.
    #[inline]
    pub fn at(&self, i: usize) -> RailSample {
        RailSample {
            x_m: self.x_m[i],
            w_m: self.w_m[i],
            slope: self.slope[i],
            r_m: self.r_m[i],
            r_slope: self.r_slope[i],
        }
    }
}

/// An output channel: name (conventions: unit suffix), unit string and role.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ChannelSpec {
    /// Channel name, e.g. `magnet1_force_n`.
    pub name: String,
    /// Unit string (conventions.md §1.4).
    pub unit: &'static str,
    /// What the channel is for beyond being recorded, declared by the model that owns it.
    pub role: ChannelRole,
}

/// What a channel is for beyond being recorded, declared by the model that owns it (the
/// guideway, the vehicle), so that the analyses need no list of channel names.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ChannelRole {
    /// A headline channel, analysed by `maglev run` and `maglev sweep` when the scenario names
    /// none (the comfort points follow these; analysis.md §16).
    pub analysed_by_default: bool,
    /// The carriage-floor ride-comfort point this vertical acceleration is (`centre`, `front`,
    /// `rear`; analysis.md §12.1): its Sperling and ISO 2631 indices are reported, and it is
    /// analysed by default.
    pub comfort_point: Option<&'static str>,
}

impl ChannelSpec {
    /// A channel with no role beyond being recorded.
    pub fn new(name: impl Into<String>, unit: &'static str) -> Self {
        Self {
            name: name.into(),
            unit,
            role: ChannelRole::default(),
        }
    }

    /// The same channel, analysed by default.
    pub fn analysed_by_default(mut self) -> Self {
        self.role.analysed_by_default = true;
        self
    }

    /// The same channel as the comfort point `point`.
    pub fn comfort_point(mut self, point: &'static str) -> Self {
        self.role.comfort_point = Some(point);
        self
    }
}

/// The channels analysed when a scenario names none: the headline channels, then the comfort
/// points that are not among them, each group in the order of `channels`.
pub fn default_analysis_channels(channels: &[ChannelSpec]) -> Vec<String> {
    let headline = channels.iter().filter(|c| c.role.analysed_by_default);
    let comfort = channels
        .iter()
        .filter(|c| c.role.comfort_point.is_some() && !c.role.analysed_by_default);
    headline.chain(comfort).map(|c| c.name.clone()).collect()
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
///
/// Only the force points and their forces are required; every other method has the default of a
/// load without internal state (nothing to reset, advance, record or report; no step limit), so
/// a load model such as [`MovingForces`] implements two methods and a dynamic vehicle overrides
/// the rest.
pub trait Vehicle {
    /// Offsets s_i of the force points from the reference point [m], forward positive, front
    /// point first.
    fn point_offsets_m(&self) -> &[f64];

    /// From the state at step n (time `t_s`) and the rail at the points, writes the downward force
    /// magnitudes on the guideway into `force_n`. Errors on magnet contact (or a non-finite
    /// state); after an error the vehicle's state and `force_n` are unspecified, and the passage
    /// ends.
    fn compute_forces(&mut self, t_s: f64, rail: &Rail, force_n: &mut [f64]) -> Result<()>;

    /// Resets the vehicle to its initial state (static equilibrium on rigid ground, at rest) for
    /// a run with time step `dt_s`. Default: checks the step (no state).
    fn prepare(&mut self, dt_s: f64) -> Result<()> {
        check_time_step(dt_s).map(|_| ())
    }

    /// Advances the internal state n → n+1 with the forces of the last
    /// [`compute_forces`](Vehicle::compute_forces). Errors if the state became non-finite.
    /// Default: nothing to advance.
    fn advance(&mut self, _t_s: f64) -> Result<()> {
        Ok(())
    }

    /// The vehicle's output channels. Default: none.
    fn channels(&self) -> Vec<ChannelSpec> {
        Vec::new()
    }

    /// Writes the channel values of step n (same order as [`channels`](Vehicle::channels));
    /// called after [`advance`](Vehicle::advance) of step n. Default: nothing (no channels).
    fn record(&self, _out: &mut [f64]) {}

    /// Non-fatal events counted so far. Default: none.
    fn events(&self) -> &[Event] {
        &[]
    }

    /// Whether [`compute_forces`](Vehicle::compute_forces) reads the slopes ∂w/∂x and r′ of the
    /// rail (else the passage leaves them 0 and saves their interpolation). Rates from backward
    /// differences (§3.5) need none. Default: true (safe; say false to save the work).
    fn needs_rail_slopes(&self) -> bool {
        true
    }

    /// Largest time step at which this vehicle alone, on rigid ground, stays stable: the smallest
    /// [`lagged_damping_step_limit_s`] of its modes, linearised about equilibrium. `None` if it
    /// has no dynamics (a coarser step would save nothing), the default.
    fn rigid_ground_step_limit_s(&self) -> Option<f64> {
        None
    }

    /// Makes the next step n → n+1 (the next [`advance`](Vehicle::advance)) and those after it
    /// `dt_s` long; called between `advance` and [`compute_forces`](Vehicle::compute_forces).
    /// The backward differences of step n still span the step before; that advance takes the
    /// non-uniform central difference of [`central_difference_step`]. Default: checks the step
    /// (no state).
    fn change_time_step(&mut self, dt_s: f64) -> Result<()> {
        check_time_step(dt_s).map(|_| ())
    }
}

/// Stability limit of central differences for one mode with stiffness rate ω² = k/m and a damping
/// rate γ = c/m acting on a backward-difference (lagged) velocity:
/// x_{n+1} − 2x_n + x_{n−1} + γΔt (x_n − x_{n−1}) + ω²Δt² x_n = 0 has both roots in the unit disc
/// iff 0 < γΔt and 2γΔt + ω²Δt² < 4 (Jury), i.e. Δt < 4/(γ + √(γ² + 4ω²)): 2/ω for γ = 0 and
/// 2/γ for ω = 0 (model-vfife.md §2.9: 2m_b/(4c_m) ≈ 9e-4 s for a bogie on its magnets).
pub fn lagged_damping_step_limit_s(omega2_per_s2: f64, gamma_per_s: f64) -> f64 {
    4.0 / (gamma_per_s + (gamma_per_s * gamma_per_s + 4.0 * omega2_per_s2).sqrt())
}

/// y_{n+1} of a central-difference step of length `dt_next_s` after one of length `dt_s`, for
/// generalised force `q` on inertia `m`. Non-uniform leapfrog: v_{n+½} = v_{n−½} + (Q/M)(Δt_n +
/// Δt_{n+1})/2, y_{n+1} = y_n + Δt_{n+1} v_{n+½}; for equal steps the classical
/// 2y_n − y_{n−1} + Δt² Q/M (model-vfife.md §3.6 step 5), evaluated as before, bit for bit.
#[inline(always)]
pub(crate) fn central_difference_step(
    y: f64,
    y_prev: f64,
    q: f64,
    m: f64,
    dt_s: f64,
    dt_next_s: f64,
) -> f64 {
    if dt_next_s.to_bits() == dt_s.to_bits() {
        2.0 * y - y_prev + dt_s * dt_s * q / m
    } else {
        y + (dt_next_s / dt_s) * (y - y_prev) + 0.5 * dt_next_s * (dt_s + dt_next_s) * q / m
    }
}

/// Checks a time step given to [`Vehicle::prepare`] or [`Vehicle::change_time_step`].
fn check_time_step(dt_s: f64) -> Result<f64> {
    if !(dt_s.is_finite() && dt_s > 0.0) {
        return Err(crate::error::Error::invalid(
            "time_step_s",
            dt_s,
            "must be > 0 s",
        ));
    }
    Ok(dt_s)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The recursion x_{n+1} = 2x_n − x_{n−1} − γΔt(x_n − x_{n−1}) − ω²Δt² x_n itself, from
    /// x₀ = x₋₁ = 1: bounded just below the limit, growing just above it, for a damping-governed,
    /// an undamped and a mixed mode (the bogie on its magnets, §2.9).
    #[test]
    fn lagged_damping_limit_separates_bounded_from_growing() {
        let peak = |omega2: f64, gamma: f64, dt: f64| {
            let (mut x, mut x_prev, mut peak) = (1.0f64, 1.0f64, 1.0f64);
            for _ in 0..20_000 {
                let next = 2.0 * x - x_prev - gamma * dt * (x - x_prev) - omega2 * dt * dt * x;
                (x_prev, x) = (x, next);
                peak = peak.max(x.abs());
            }
            peak
        };
        for (omega2, gamma) in [(100.0, 1e4), (1e4, 0.0), (9.14e4, 2219.0)] {
            let limit = lagged_damping_step_limit_s(omega2, gamma);
            assert!(peak(omega2, gamma, 0.99 * limit) < 1e3, "{omega2} {gamma}");
            assert!(peak(omega2, gamma, 1.01 * limit) > 1e6, "{omega2} {gamma}");
        }
        assert!((lagged_damping_step_limit_s(1e4, 0.0) - 2e-2).abs() < 1e-15);
        assert!((lagged_damping_step_limit_s(0.0, 50.0) - 4e-2).abs() < 1e-15);
    }

    /// Constant acceleration a: leapfrog is exact, y_n = a t_n²/2, also across changes of Δt
    /// (v_{n+½} = a t_{n+½} needs the mean of the two steps); equal steps keep the classical
    /// formula bit for bit.
    #[test]
    fn non_uniform_central_difference_is_exact_for_constant_acceleration() {
        let (a, m) = (3.7, 2.0);
        let steps = [1e-3, 1e-3, 5e-3, 5e-3, 5e-3, 1e-3, 2e-4, 2e-4, 7e-3];
        let (mut t, mut y) = (0.0f64, 0.0f64);
        let mut y_prev = 0.5 * a * steps[0] * steps[0]; // y(−Δt₀) for a start at rest
        for w in steps.windows(2) {
            let next = central_difference_step(y, y_prev, a * m, m, w[0], w[1]);
            (y_prev, y, t) = (y, next, t + w[1]);
            assert!((y - 0.5 * a * t * t).abs() < 1e-15, "t = {t}: {y}");
        }
        let (y, y_prev, q, dt) = (0.3, 0.1, 7.0, 1e-3);
        assert_eq!(
            central_difference_step(y, y_prev, q, m, dt, dt).to_bits(),
            (2.0 * y - y_prev + dt * dt * q / m).to_bits()
        );
    }
}
