//! Moving 1-DOF sprung mass (model-vfife.md §4.2).
//!
//! m_v z̈_v = −k_v(z_v − u_c) − c_v(ż_v − u̇_c), u_c = w(x_c) + r(x_c) (contact point, upward
//! positive), P_c = m_v g − k_v(z_v − u_c) − c_v(ż_v − u̇_c) the downward force on the guideway.
//! ż_v and u̇_c are backward differences; z_v from static equilibrium, starting at rest.

use super::{ChannelSpec, Event, EventKind, EventLog, Rail, Vehicle};
use crate::error::{Error, Result};
use crate::units::unit;

/// Sprung-mass parameters.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SprungMassParams {
    /// Mass m_v [kg].
    pub mass_kg: f64,
    /// Spring stiffness k_v [N/m].
    pub stiffness_n_m: f64,
    /// Damper c_v [N·s/m] (≥ 0).
    pub damping_n_s_m: f64,
    /// Gravity g [m/s²].
    pub gravity_m_s2: f64,
}

/// The sprung mass and its state.
#[derive(Debug, Clone)]
pub struct SprungMass {
    p: SprungMassParams,
    offsets: [f64; 1],
    dt_s: f64,
    z: f64,
    z_prev: f64,
    u_c_prev: Option<f64>,
    /// Length of the next step (differs from `dt_s` after [`Vehicle::change_time_step`]) [s].
    dt_next_s: f64,
    q_n: f64,
    contact_n: f64,
    events: EventLog,
}

impl SprungMass {
    /// Validated sprung mass at rest in static equilibrium.
    pub fn new(p: SprungMassParams) -> Result<Self> {
        for (name, v) in [
            ("vehicle.mass_kg", p.mass_kg),
            ("vehicle.stiffness_n_m", p.stiffness_n_m),
            ("vehicle.gravity_m_s2", p.gravity_m_s2),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::invalid(name, v, "must be a finite number > 0"));
            }
        }
        if !(p.damping_n_s_m.is_finite() && p.damping_n_s_m >= 0.0) {
            return Err(Error::invalid(
                "vehicle.damping_n_s_m",
                p.damping_n_s_m,
                "must be ≥ 0 N*s/m",
            ));
        }
        Ok(Self {
            p,
            offsets: [0.0],
            dt_s: f64::NAN,
            z: 0.0,
            z_prev: 0.0,
            u_c_prev: None,
            dt_next_s: f64::NAN,
            q_n: 0.0,
            contact_n: p.mass_kg * p.gravity_m_s2,
            events: EventLog::default(),
        })
    }

    /// Mass displacement z_v at step n [m].
    pub fn displacement_m(&self) -> f64 {
        self.z
    }
}

impl Vehicle for SprungMass {
    fn point_offsets_m(&self) -> &[f64] {
        &self.offsets
    }

    fn prepare(&mut self, dt_s: f64) -> Result<()> {
        self.dt_s = super::check_time_step(dt_s)?;
        self.dt_next_s = dt_s;
        self.z = 0.0;
        self.z_prev = 0.0;
        self.u_c_prev = None;
        self.events.clear();
        Ok(())
    }

    fn compute_forces(&mut self, t_s: f64, rail: &Rail, force_n: &mut [f64]) -> Result<()> {
        let s = rail.at(0);
        let u_c = s.w_m + s.r_m;
        let u_c_rate = self.u_c_prev.map_or(0.0, |prev| (u_c - prev) / self.dt_s);
        let z_rate = (self.z - self.z_prev) / self.dt_s;
        self.q_n =
            -self.p.stiffness_n_m * (self.z - u_c) - self.p.damping_n_s_m * (z_rate - u_c_rate);
        self.contact_n = self.p.mass_kg * self.p.gravity_m_s2 + self.q_n;
        if self.contact_n < 0.0 {
            self.events.record(EventKind::LossOfContact, 1, t_s, s.x_m);
        }
        self.u_c_prev = Some(u_c);
        force_n[0] = self.contact_n;
        Ok(())
    }

    fn advance(&mut self, t_s: f64) -> Result<()> {
        let next = super::central_difference_step(
            self.z,
            self.z_prev,
            self.q_n,
            self.p.mass_kg,
            self.dt_s,
            self.dt_next_s,
        );
        if !next.is_finite() {
            return Err(Error::Diverged {
                t_s,
                detail: "sprung mass state became non-finite; reduce simulation.time_step_s".into(),
            });
        }
        self.z_prev = self.z;
        self.z = next;
        self.dt_s = self.dt_next_s;
        Ok(())
    }

    fn channels(&self) -> Vec<ChannelSpec> {
        vec![
            ChannelSpec::new("mass_disp_m", unit::M),
            ChannelSpec::new("mass_accel_m_s2", unit::M_PER_S2),
            ChannelSpec::new("contact_force_n", unit::N),
        ]
    }

    fn record(&self, out: &mut [f64]) {
        out[0] = self.z_prev;
        out[1] = self.q_n / self.p.mass_kg;
        out[2] = self.contact_n;
    }

    fn events(&self) -> &[Event] {
        self.events.events()
    }

    /// u̇_c is a backward difference: no slopes.
    fn needs_rail_slopes(&self) -> bool {
        false
    }

    fn rigid_ground_step_limit_s(&self) -> Option<f64> {
        let m = self.p.mass_kg;
        Some(super::lagged_damping_step_limit_s(
            self.p.stiffness_n_m / m,
            self.p.damping_n_s_m / m,
        ))
    }

    fn change_time_step(&mut self, dt_s: f64) -> Result<()> {
        self.dt_next_s = super::check_time_step(dt_s)?;
        Ok(())
    }
}
