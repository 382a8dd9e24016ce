//! Eigenvalue scan and critical speeds of a curved-track scenario (model-curved.md §6–7): every
//! eigenvalue of each axis on the speed grid, and the report of each (sweep value, axis).

use super::critical::{AxisReport, critical_speeds};
use super::params::Axis;
use super::scenario::CurvedScenario;
use super::state_matrix::AxisBlock;
use crate::error::Result;
use crate::units::speed_label_km_h;

/// One eigenvalue of one axis at one grid speed.
#[derive(Debug, Clone, PartialEq)]
pub struct EigenRow {
    /// Swept parameter value, if the scenario sweeps.
    pub sweep_value: Option<f64>,
    /// Grid speed label \[km/h\].
    pub speed_km_h: f64,
    /// Axis.
    pub axis: Axis,
    /// 1-based, by descending Re λ then descending Im λ.
    pub eig_index: i64,
    /// Re λ \[1/s\].
    pub re: f64,
    /// Im λ \[1/s\].
    pub im: f64,
}

/// The critical-speed report of one axis for one sweep value.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepReport {
    /// Swept parameter value, if any.
    pub sweep_value: Option<f64>,
    /// The axis report.
    pub report: AxisReport,
}

/// Result of `maglev stability`.
#[derive(Debug, Clone, PartialEq)]
pub struct StabilityResult {
    /// Every eigenvalue on the grid (grid points without equilibrium have no rows).
    pub eigenvalues: Vec<EigenRow>,
    /// One report per sweep value and axis.
    pub reports: Vec<SweepReport>,
}

/// Eigenvalue scan and critical speeds of every (sweep value, axis) of `scenario`.
pub fn stability(scenario: &CurvedScenario) -> Result<StabilityResult> {
    let models = scenario.models()?;
    let mut eigenvalues = Vec::new();
    let mut reports = Vec::new();
    for (value, model) in &models {
        for axis in Axis::BOTH {
            for k in 0..scenario.grid.len() {
                let v = scenario.grid.point(k);
                if let Some(block) = AxisBlock::at(model, axis, v) {
                    for (i, l) in block.eigenvalues().as_slice().iter().enumerate() {
                        eigenvalues.push(EigenRow {
                            sweep_value: *value,
                            speed_km_h: speed_label_km_h(v),
                            axis,
                            eig_index: i as i64 + 1,
                            re: l.re,
                            im: l.im,
                        });
                    }
                }
            }
            reports.push(SweepReport {
                sweep_value: *value,
                report: critical_speeds(model, axis, &scenario.grid),
            });
        }
    }
    Ok(StabilityResult {
        eigenvalues,
        reports,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::curved::scenario::bundled;

    /// The scan speeds a reader sees are the grid k·Δv as written (7 km/h, not
    /// 7.000000000000001: km/h → m/s → km/h does not round-trip).
    #[test]
    fn eigenvalue_speeds_are_the_grid_in_km_h() {
        let mut s = bundled("curved_lateral_bank_coil.toml");
        s.grid = crate::curved::critical::SpeedGrid::new(
            crate::units::km_h_to_m_s(30.0),
            crate::units::km_h_to_m_s(1.0),
        )
        .unwrap();
        let r = stability(&s).unwrap();
        let mut speeds: Vec<f64> = r.eigenvalues.iter().map(|e| e.speed_km_h).collect();
        speeds.sort_by(f64::total_cmp);
        speeds.dedup();
        assert!(speeds.len() > 20, "{speeds:?}");
        for v in speeds {
            assert_eq!(v.to_bits(), v.round().to_bits(), "{v}");
        }
    }
}
