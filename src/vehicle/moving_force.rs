//! Moving constant forces (model-vfife.md §4.1): one force, a train of equal forces at fixed
//! spacing, or any layout of offsets and magnitudes (a car's levitation forces, a train, a load
//! model such as the HSLM-A trains of EN 1991-2).

use super::{Rail, Vehicle};
use crate::error::{Error, Result};

/// Downward forces P_i at x_ref(t) + s_i (front first, forward positive); no internal state.
#[derive(Debug, Clone, PartialEq)]
pub struct MovingForces {
    forces_n: Vec<f64>,
    offsets_m: Vec<f64>,
}

/// Most forces one layout may hold.
const MAX_FORCES: usize = 10_000;

impl MovingForces {
    /// `count` forces of magnitude `force_n` (downward, > 0) at spacing `spacing_m`:
    /// P at x_ref(t) − (k − 1)d, k = 1…n_F.
    pub fn new(force_n: f64, count: usize, spacing_m: f64) -> Result<Self> {
        check_force("vehicle.force_n", force_n)?;
        if count == 0 || count > MAX_FORCES {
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
            forces_n: vec![force_n; count],
            offsets_m: (0..count).map(|k| -(k as f64) * spacing_m).collect(),
        })
    }

    /// Forces `forces_n[i]` (downward, > 0) at offsets `offsets_m[i]` from the reference point,
    /// front first (offsets non-increasing, as the vehicle contract orders the points). Errors
    /// name `vehicle.offsets_m` / `vehicle.forces_n`: unsorted or non-finite offsets, a length
    /// mismatch, a non-finite or non-positive force, an empty or too long layout.
    pub fn with_layout(offsets_m: Vec<f64>, forces_n: Vec<f64>) -> Result<Self> {
        if offsets_m.is_empty() || offsets_m.len() > MAX_FORCES {
            return Err(Error::invalid(
                "vehicle.offsets_m",
                format!("{} entries", offsets_m.len()),
                "must list 1..=10000 offsets",
            ));
        }
        if let Some((i, s)) = offsets_m.iter().enumerate().find(|(_, s)| !s.is_finite()) {
            return Err(Error::invalid(
                "vehicle.offsets_m",
                format!("entry {} = {s}", i + 1),
                "every offset must be a finite number of metres",
            ));
        }
        if let Some(i) = (1..offsets_m.len()).find(|&i| offsets_m[i] > offsets_m[i - 1]) {
            return Err(Error::invalid(
                "vehicle.offsets_m",
                format!(
                    "entry {} = {} after {}",
                    i + 1,
                    offsets_m[i],
                    offsets_m[i - 1]
                ),
                "offsets must be sorted front first (non-increasing, forward positive)",
            ));
        }
        if forces_n.len() != offsets_m.len() {
            return Err(Error::invalid(
                "vehicle.forces_n",
                format!("{} entries", forces_n.len()),
                format!(
                    "must have one force per offset ({} offsets), or give one force_n",
                    offsets_m.len()
                ),
            ));
        }
        if let Some((i, f)) = forces_n
            .iter()
            .enumerate()
            .find(|(_, f)| check_force("", **f).is_err())
        {
            return Err(Error::invalid(
                "vehicle.forces_n",
                format!("entry {} = {f}", i + 1),
                "every force must be > 0 N (downward)",
            ));
        }
        Ok(Self {
            forces_n,
            offsets_m,
        })
    }

    /// The downward magnitudes P_i [N], in the order of the offsets.
    pub fn forces_n(&self) -> &[f64] {
        &self.forces_n
    }
}

fn check_force(key: &str, force_n: f64) -> Result<()> {
    if force_n.is_finite() && force_n > 0.0 {
        Ok(())
    } else {
        Err(Error::invalid(key, force_n, "must be > 0 N (downward)"))
    }
}

/// A load without internal state: the trait's defaults for everything but the forces.
impl Vehicle for MovingForces {
    fn point_offsets_m(&self) -> &[f64] {
        &self.offsets_m
    }

    fn compute_forces(&mut self, _t_s: f64, _rail: &Rail, force_n: &mut [f64]) -> Result<()> {
        force_n.copy_from_slice(&self.forces_n);
        Ok(())
    }

    /// Constant forces read no rail at all.
    fn needs_rail_slopes(&self) -> bool {
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A train equals the layout of its offsets; bad layouts are refused naming key and entry.
    #[test]
    fn layouts_are_checked() {
        let train = MovingForces::new(5.0, 3, 2.0).unwrap();
        let layout = MovingForces::with_layout(vec![0.0, -2.0, -4.0], vec![5.0; 3]).unwrap();
        assert_eq!(train, layout);
        let err = |o: Vec<f64>, f: Vec<f64>| MovingForces::with_layout(o, f).unwrap_err();
        let e = err(vec![0.0, 1.0], vec![1.0, 1.0]);
        assert!(e.to_string().contains("vehicle.offsets_m") && e.to_string().contains("sorted"));
        assert_eq!(e.exit_code(), 2);
        let e = err(vec![0.0, -1.0], vec![1.0]);
        assert!(e.to_string().contains("vehicle.forces_n"), "{e}");
        let e = err(vec![0.0, f64::NAN], vec![1.0, 1.0]);
        assert!(e.to_string().contains("entry 2"), "{e}");
        let e = err(vec![0.0, -1.0], vec![1.0, f64::INFINITY]);
        assert!(e.to_string().contains("forces_n") && e.to_string().contains("entry 2"));
        assert!(err(vec![], vec![]).to_string().contains("offsets_m"));
        // equal offsets (two forces side by side) are sorted
        assert!(MovingForces::with_layout(vec![1.0, 1.0], vec![1.0, 2.0]).is_ok());
    }
}
