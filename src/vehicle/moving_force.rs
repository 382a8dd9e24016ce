//! Moving constant force, or a train of equal forces at fixed spacing (model-vfife.md §4.1).

use super::{ChannelSpec, Event, RailSample, Vehicle};
use crate::error::{Error, Result};

/// n_F downward forces P at x_ref(t) − (k − 1)d, k = 1…n_F; no internal state.
#[derive(Debug, Clone, PartialEq)]
pub struct MovingForces {
    force_n: f64,
    offsets_m: Vec<f64>,
}

impl MovingForces {
    /// `count` forces of magnitude `force_n` (downward, > 0) at spacing `spacing_m`.
    pub fn new(force_n: f64, count: usize, spacing_m: f64) -> Result<Self> {
        if !(force_n.is_finite() && force_n > 0.0) {
            return Err(Error::invalid(
                "vehicle.force_n",
                force_n,
                "must be > 0 N (downward)",
            ));
        }
        if count == 0 || count > 10_000 {
            return Err(Error::invalid(
                "vehicle.count",
                count,
                "must be in 1..=10000",
            ));
        }
        if count > 1 && !(spacing_m.is_finite() && spacing_m > 0.0) {
            return Err(Error::invalid(
                "vehicle.spacing_m",
                spacing_m,
                "must be > 0 m",
            ));
        }
        Ok(Self {
            force_n,
            offsets_m: (0..count).map(|k| -(k as f64) * spacing_m).collect(),
        })
    }
}

impl Vehicle for MovingForces {
    fn point_offsets_m(&self) -> &[f64] {
        &self.offsets_m
    }

    fn prepare(&mut self, _dt_s: f64) -> Result<()> {
        Ok(())
    }

    fn compute_forces(
        &mut self,
        _t_s: f64,
        _rail: &[RailSample],
        force_n: &mut [f64],
    ) -> Result<()> {
        force_n.fill(self.force_n);
        Ok(())
    }

    fn advance(&mut self, _t_s: f64) -> Result<()> {
        Ok(())
    }

    fn channels(&self) -> Vec<ChannelSpec> {
        Vec::new()
    }

    fn record(&self, _out: &mut [f64]) {}

    fn events(&self) -> &[Event] {
        &[]
    }

    /// Constant forces read no rail at all.
    fn needs_rail_slopes(&self) -> bool {
        false
    }

    fn rigid_ground_step_limit_s(&self) -> Option<f64> {
        None
    }

    fn change_time_step(&mut self, dt_s: f64) -> Result<()> {
        super::check_time_step(dt_s).map(|_| ())
    }
}
