//! Critical speeds by scan and Brent refinement, cross-checked against closed-form roots
//! (model-curved.md §9).
//!
//! Per axis: g(V) = max Re λ(block(V)) on a uniform grid ("no equilibrium" is a distinct state,
//! not a number); existence boundaries from the zeros of the existence margin; every sign change
//! of g refined by Brent's method (never Newton/secant alone: g has kinks where eigenvalues
//! collide) and classified by the critical eigenvalue. Single-magnet events are matched to the
//! roots of P(V) = K (static), P(V) = K_H (Hopf, coil mode) and P(V) = 0 (equilibrium); a root
//! without an event triggers a finer rescan of its cell, and a double root is reported as
//! "touches". Pair events are checked against 1-D roots: k_ep,pair(V) = 0 (static, §7) and the
//! Hurwitz indicator of the block's characteristic polynomial (Hopf).

use super::loads::LoadQuadratic;
use super::magnet::{hopf_threshold_n, static_threshold_n};
use super::params::{Axis, CurvedModel, LateralMagnets, Mode};
use super::state_matrix::{AxisBlock, AxisEquilibrium, Eigenvalues, existence_margin_n};
use crate::error::{Error, Result};
use crate::numerics::optimize::brent_root;
use crate::units::m_s_to_km_h;

/// Brent tolerance on the speed \[m/s\] (§9 step 4).
pub const SPEED_XTOL_M_S: f64 = 1e-10;

/// |Im λ| above which a crossing is a Hopf crossing \[rad/s\] (§9 step 5).
pub const HOPF_IM_THRESHOLD_RAD_S: f64 = 1e-6;

/// Events and closed-form roots closer than this are the same crossing \[km/h\] (§9: larger
/// differences mean a bug).
const MATCH_TOL_KM_H: f64 = 1e-4;

/// Required agreement between a scanned event and its closed form \[km/h\] (§9 step 6).
pub const CLOSED_FORM_TOL_KM_H: f64 = 1e-6;

/// Sub-cells of a cell rescanned because a closed-form root there has no event.
const RESCAN_SUBCELLS: usize = 1000;

/// Halvings towards an existence boundary searched for a crossing inside a boundary cell.
const BOUNDARY_HALVINGS: i32 = 24;

/// Uniform speed grid 0, Δv, 2Δv, …, V_max (the last cell may be shorter).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SpeedGrid {
    v_max_m_s: f64,
    dv_m_s: f64,
    n_cells: usize,
}

impl SpeedGrid {
    /// Checks that the grid can bracket: 0 < Δv ≤ V_max, both finite, at most 1e7 cells.
    pub fn new(v_max_m_s: f64, dv_m_s: f64) -> Result<Self> {
        if !(v_max_m_s.is_finite() && v_max_m_s > 0.0) {
            return Err(Error::invalid(
                "scan.v_max_km_h",
                m_s_to_km_h(v_max_m_s),
                "the scan needs a finite maximum speed > 0",
            ));
        }
        if !(dv_m_s.is_finite() && dv_m_s > 0.0 && dv_m_s <= v_max_m_s) {
            return Err(Error::invalid(
                "scan.dv_km_h",
                m_s_to_km_h(dv_m_s),
                format!(
                    "the grid step must be finite, > 0 and <= v_max_km_h = {} so that the grid \
                     has at least one cell to bracket a crossing",
                    m_s_to_km_h(v_max_m_s)
                ),
            ));
        }
        let n_cells = (v_max_m_s / dv_m_s - 1e-9).ceil().max(1.0);
        if n_cells > 1e7 {
            return Err(Error::invalid(
                "scan.v_max_km_h / scan.dv_km_h",
                format!(
                    "{} / {}",
                    crate::error::tidy_number(m_s_to_km_h(v_max_m_s).to_string()),
                    crate::error::tidy_number(m_s_to_km_h(dv_m_s).to_string())
                ),
                "at most 1e7 grid cells; use a larger step or a lower maximum speed",
            ));
        }
        Ok(SpeedGrid {
            v_max_m_s,
            dv_m_s,
            n_cells: n_cells as usize,
        })
    }

    /// Maximum speed \[m/s\].
    pub fn v_max_m_s(&self) -> f64 {
        self.v_max_m_s
    }

    /// Grid step \[m/s\].
    pub fn dv_m_s(&self) -> f64 {
        self.dv_m_s
    }

    /// Number of grid points (cells + 1).
    pub fn len(&self) -> usize {
        self.n_cells + 1
    }

    /// Always false: a grid has at least two points.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Grid point k \[m/s\].
    pub fn point(&self, k: usize) -> f64 {
        if k >= self.n_cells {
            self.v_max_m_s
        } else {
            k as f64 * self.dv_m_s
        }
    }
}

/// Stability status of an axis at V = 0 (§9 step 7).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StatusAtV0 {
    /// All eigenvalues in the closed left half plane.
    Stable,
    /// Unstable, the rightmost eigenvalue is real.
    UnstableStatic,
    /// Unstable, the rightmost eigenvalue is a complex pair.
    UnstableHopf,
    /// No equilibrium at V = 0.
    NoEquilibrium,
}

impl StatusAtV0 {
    /// Table name: `stable` | `unstable_static` | `unstable_hopf` | `no_equilibrium`.
    pub fn name(self) -> &'static str {
        match self {
            StatusAtV0::Stable => "stable",
            StatusAtV0::UnstableStatic => "unstable_static",
            StatusAtV0::UnstableHopf => "unstable_hopf",
            StatusAtV0::NoEquilibrium => "no_equilibrium",
        }
    }
}

/// Kind of a critical state (§6).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CriticalKind {
    /// Real eigenvalue through 0 (P = K).
    Static,
    /// Complex pair through the imaginary axis (P = K_H, coil mode).
    Hopf,
    /// Equilibrium existence boundary (P = 0; |P_y| = 2F_b for the pair).
    Equilibrium,
}

impl CriticalKind {
    /// Table name: `static` | `hopf` | `equilibrium`.
    pub fn name(self) -> &'static str {
        match self {
            CriticalKind::Static => "static",
            CriticalKind::Hopf => "hopf",
            CriticalKind::Equilibrium => "equilibrium",
        }
    }
}

/// How the stability changes at an event as the speed rises.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Crossing {
    /// Stable below, unstable above.
    StableToUnstable,
    /// Unstable below, stable above.
    UnstableToStable,
    /// Equilibrium exists below, not above.
    Lost,
    /// Equilibrium exists above, not below.
    Appears,
    /// Double root: the load touches the threshold without crossing it.
    Touches,
}

impl Crossing {
    /// Table name.
    pub fn name(self) -> &'static str {
        match self {
            Crossing::StableToUnstable => "stable_to_unstable",
            Crossing::UnstableToStable => "unstable_to_stable",
            Crossing::Lost => "lost",
            Crossing::Appears => "appears",
            Crossing::Touches => "touches",
        }
    }
}

/// One critical state of one axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CriticalEvent {
    /// Static, Hopf or equilibrium.
    pub kind: CriticalKind,
    /// As the speed rises.
    pub direction: Crossing,
    /// Refined speed \[m/s\].
    pub speed_m_s: f64,
    /// Hopf frequency |Im λ| at the crossing \[rad/s\]; `None` otherwise.
    pub omega_rad_s: Option<f64>,
    /// The closed-form (or 1-D root) value the event was checked against \[m/s\].
    pub closed_form_speed_m_s: Option<f64>,
}

/// Result of the critical-speed search on one axis.
#[derive(Debug, Clone, PartialEq)]
pub struct AxisReport {
    /// The axis.
    pub axis: Axis,
    /// The model mode.
    pub mode: Mode,
    /// Status at V = 0.
    pub status_at_v0: StatusAtV0,
    /// Every event, by ascending speed.
    pub events: Vec<CriticalEvent>,
    /// Closed-form roots that no event explains, and scan/closed-form mismatches (empty when all
    /// is consistent).
    pub notes: Vec<String>,
}

impl AxisReport {
    /// Lowest stable→unstable event (static or Hopf) \[m/s\], if any.
    pub fn first_critical_speed_m_s(&self) -> Option<f64> {
        self.events
            .iter()
            .find(|e| e.direction == Crossing::StableToUnstable)
            .map(|e| e.speed_m_s)
    }
}

/// Brent's method (`numerics::optimize::brent_root`) to [`SPEED_XTOL_M_S`]; `None` if `f` is
/// not finite or not bracketed at the ends.
fn brent(f: impl Fn(f64) -> f64, a: f64, b: f64) -> Option<f64> {
    brent_root(f, a, b, SPEED_XTOL_M_S, 200)
}

/// Eigenvalues of `axis` at `speed_m_s`, or `None` without equilibrium.
fn spectrum(model: &CurvedModel, axis: Axis, speed_m_s: f64) -> Option<Eigenvalues> {
    AxisBlock::at(model, axis, speed_m_s).map(|b| b.eigenvalues())
}

/// g(V) inside the existence region (callers guarantee existence).
fn growth(model: &CurvedModel, axis: Axis, speed_m_s: f64) -> f64 {
    spectrum(model, axis, speed_m_s).map_or(f64::NAN, |s| s.max_re())
}

fn unstable(g: f64) -> bool {
    g > 0.0
}

/// Refines a sign change of g on [lo, hi] and classifies it (§9 steps 4–5). `None` if the
/// equilibrium is lost inside the bracket (g not finite there); the closed-form check then flags
/// the root and rescans its cell.
fn crossing_event(
    model: &CurvedModel,
    axis: Axis,
    lo: f64,
    hi: f64,
    g_lo: f64,
) -> Option<CriticalEvent> {
    let root = brent(|v| growth(model, axis, v), lo, hi)?;
    let critical = spectrum(model, axis, root)?.nearest_imaginary_axis();
    let hopf = critical.im.abs() > HOPF_IM_THRESHOLD_RAD_S;
    Some(CriticalEvent {
        kind: if hopf {
            CriticalKind::Hopf
        } else {
            CriticalKind::Static
        },
        direction: if unstable(g_lo) {
            Crossing::UnstableToStable
        } else {
            Crossing::StableToUnstable
        },
        speed_m_s: root,
        omega_rad_s: hopf.then_some(critical.im.abs()),
        closed_form_speed_m_s: None,
    })
}

/// Events inside one cell [lo, hi] given the spectra at its ends.
fn scan_cell(
    model: &CurvedModel,
    axis: Axis,
    (lo, s_lo): (f64, Option<Eigenvalues>),
    (hi, s_hi): (f64, Option<Eigenvalues>),
    events: &mut Vec<CriticalEvent>,
) {
    match (s_lo, s_hi) {
        (Some(a), Some(b)) => {
            if unstable(a.max_re()) != unstable(b.max_re()) {
                events.extend(crossing_event(model, axis, lo, hi, a.max_re()));
            }
        }
        (None, None) => {}
        (exists_lo, _) => {
            let Some(boundary) = brent(|v| existence_margin_n(model, axis, v), lo, hi) else {
                return;
            };
            let lost = exists_lo.is_some();
            events.push(CriticalEvent {
                kind: CriticalKind::Equilibrium,
                direction: if lost {
                    Crossing::Lost
                } else {
                    Crossing::Appears
                },
                speed_m_s: boundary,
                omega_rad_s: None,
                closed_form_speed_m_s: None,
            });
            // Crossings between the existing end and the boundary: geometric points approaching
            // the boundary, v_k = boundary + (end − boundary)·2^{−k}.
            let end = if lost { lo } else { hi };
            let mut prev = (end, growth(model, axis, end));
            for k in 1..=BOUNDARY_HALVINGS {
                let v = boundary + (end - boundary) * 0.5_f64.powi(k);
                if existence_margin_n(model, axis, v) <= 0.0 {
                    break;
                }
                let g = growth(model, axis, v);
                if unstable(g) != unstable(prev.1) {
                    let (a, ga, b) = if lost {
                        (prev.0, prev.1, v)
                    } else {
                        (v, g, prev.0)
                    };
                    events.extend(crossing_event(model, axis, a, b, ga));
                }
                prev = (v, g);
            }
        }
    }
}

/// Scans [lo, hi] in `n` equal cells.
fn scan_range(model: &CurvedModel, axis: Axis, lo: f64, hi: f64, n: usize) -> Vec<CriticalEvent> {
    let mut events = Vec::new();
    let at = |k: usize| {
        if k == n {
            hi
        } else {
            lo + (hi - lo) * k as f64 / n as f64
        }
    };
    let mut prev = (lo, spectrum(model, axis, lo));
    for k in 1..=n {
        let v = at(k);
        let cur = (v, spectrum(model, axis, v));
        scan_cell(model, axis, prev, cur, &mut events);
        prev = cur;
    }
    events
}

/// A closed-form root with the kind of event it predicts.
#[derive(Debug, Clone, Copy)]
struct ExpectedRoot {
    kind: CriticalKind,
    speed_m_s: f64,
    double: bool,
}

/// Closed-form roots of a single-magnet axis, or of the pair's existence boundaries (§9 step 6).
fn expected_roots(model: &CurvedModel, axis: Axis, v_max: f64) -> Vec<ExpectedRoot> {
    let load = LoadQuadratic::of(model, axis);
    let gains = model.gains(axis);
    let mut levels: Vec<(CriticalKind, f64)> = Vec::new();
    match (axis, model.lateral_magnets) {
        (Axis::Lateral, LateralMagnets::OpposedPair { bias_force_n }) => {
            levels.push((CriticalKind::Equilibrium, 2.0 * bias_force_n));
            levels.push((CriticalKind::Equilibrium, -2.0 * bias_force_n));
        }
        _ => {
            levels.push((CriticalKind::Equilibrium, 0.0));
            levels.push((
                CriticalKind::Static,
                static_threshold_n(&model.magnet, gains),
            ));
            let k_h = hopf_threshold_n(&model.magnet, gains);
            if model.mode == Mode::Coil && k_h > 0.0 {
                levels.push((CriticalKind::Hopf, k_h));
            }
        }
    }
    levels
        .into_iter()
        .flat_map(|(kind, level)| {
            load.roots(level, v_max)
                .into_iter()
                .map(move |r| ExpectedRoot {
                    kind,
                    speed_m_s: r.speed_m_s,
                    double: r.double,
                })
        })
        .collect()
}

/// Root of a smooth indicator near an event, in [v − w, v + w] ∩ [0, ∞), for the pair's
/// cross-checks (§7, §9 step 6).
fn indicator_root(v: f64, half_width: f64, indicator: impl Fn(f64) -> Option<f64>) -> Option<f64> {
    let (lo, hi) = ((v - half_width).max(0.0), v + half_width);
    let (i_lo, i_hi) = (indicator(lo)?, indicator(hi)?);
    ((i_lo > 0.0) != (i_hi > 0.0))
        .then(|| brent(|s| indicator(s).unwrap_or(f64::NAN), lo, hi))
        .flatten()
}

/// Hurwitz indicator of a Hopf crossing, from the characteristic polynomial
/// λⁿ + a₁λⁿ⁻¹ + … + a_n of the block: a₁a₂ − a₃ (n = 3), a₁a₂a₃ − a₃² − a₁²a₄ (n = 4).
/// It changes sign where a complex pair crosses the imaginary axis (Routh–Hurwitz), independently
/// of the eigen-solver. `None` for 2×2 blocks (no Hopf).
pub fn hurwitz_hopf_indicator(block: &AxisBlock) -> Option<f64> {
    let a = characteristic_coefficients(&block.to_dmatrix());
    match a.len() {
        4 => Some(a[1] * a[2] - a[3]),
        5 => Some(a[1] * a[2] * a[3] - a[3] * a[3] - a[1] * a[1] * a[4]),
        _ => None,
    }
}

/// Coefficients [1, a₁, …, a_n] of det(λI − A) by the Faddeev–LeVerrier recursion
/// M_k = A M_{k−1} + a_{k−1} I, a_k = −tr(A M_k)/k.
fn characteristic_coefficients(a: &nalgebra::DMatrix<f64>) -> Vec<f64> {
    let n = a.nrows();
    let eye = nalgebra::DMatrix::<f64>::identity(n, n);
    let mut coeffs = vec![1.0];
    let mut m = nalgebra::DMatrix::<f64>::zeros(n, n);
    for k in 1..=n {
        m = a * &m + &eye * coeffs[k - 1];
        coeffs.push(-(a * &m).trace() / k as f64);
    }
    coeffs
}

/// Critical speeds of one axis (§9). Every single-magnet event carries its closed-form root;
/// inconsistencies go to [`AxisReport::notes`].
pub fn critical_speeds(model: &CurvedModel, axis: Axis, grid: &SpeedGrid) -> AxisReport {
    let s0 = spectrum(model, axis, 0.0);
    let status_at_v0 = match s0 {
        None => StatusAtV0::NoEquilibrium,
        Some(s) if unstable(s.max_re()) => {
            if s.as_slice()[0].im.abs() > HOPF_IM_THRESHOLD_RAD_S {
                StatusAtV0::UnstableHopf
            } else {
                StatusAtV0::UnstableStatic
            }
        }
        Some(_) => StatusAtV0::Stable,
    };
    let mut events = Vec::new();
    let mut prev = (0.0, s0);
    for k in 1..grid.len() {
        let v = grid.point(k);
        let cur = (v, spectrum(model, axis, v));
        scan_cell(model, axis, prev, cur, &mut events);
        prev = cur;
    }

    let expected = expected_roots(model, axis, grid.v_max_m_s());
    let matches = |events: &[CriticalEvent], r: &ExpectedRoot| {
        events.iter().any(|e| {
            e.kind == r.kind && m_s_to_km_h((e.speed_m_s - r.speed_m_s).abs()) <= MATCH_TOL_KM_H
        })
    };
    let mut notes = Vec::new();
    for r in &expected {
        if matches(&events, r) {
            continue;
        }
        if r.double {
            events.push(CriticalEvent {
                kind: r.kind,
                direction: Crossing::Touches,
                speed_m_s: r.speed_m_s,
                omega_rad_s: None,
                closed_form_speed_m_s: Some(r.speed_m_s),
            });
            continue;
        }
        // Two crossings in one cell cancel in the scan: rescan the cell finely.
        let cell = ((r.speed_m_s / grid.dv_m_s()).floor() as usize).min(grid.len() - 2);
        let (lo, hi) = (grid.point(cell), grid.point(cell + 1));
        for e in scan_range(model, axis, lo, hi, RESCAN_SUBCELLS) {
            let duplicate = events.iter().any(|x| {
                x.kind == e.kind && m_s_to_km_h((x.speed_m_s - e.speed_m_s).abs()) <= MATCH_TOL_KM_H
            });
            if !duplicate {
                events.push(e);
            }
        }
        if !matches(&events, r) {
            notes.push(format!(
                "closed-form {} root at {:.6} km/h has no scanned event",
                r.kind.name(),
                m_s_to_km_h(r.speed_m_s)
            ));
        }
    }
    events.sort_by(|a, b| a.speed_m_s.total_cmp(&b.speed_m_s));

    let pair = axis == Axis::Lateral
        && matches!(model.lateral_magnets, LateralMagnets::OpposedPair { .. });
    for e in events
        .iter_mut()
        .filter(|e| e.direction != Crossing::Touches)
    {
        let hw = grid.dv_m_s();
        e.closed_form_speed_m_s = if pair && e.kind == CriticalKind::Static {
            indicator_root(e.speed_m_s, hw, |s| {
                AxisEquilibrium::at(model, axis, s).map(|q| q.stiffness_n_m())
            })
        } else if pair && e.kind == CriticalKind::Hopf {
            indicator_root(e.speed_m_s, hw, |s| {
                AxisBlock::at(model, axis, s).and_then(|b| hurwitz_hopf_indicator(&b))
            })
        } else {
            expected
                .iter()
                .filter(|r| r.kind == e.kind)
                .map(|r| r.speed_m_s)
                .min_by(|a, b| (a - e.speed_m_s).abs().total_cmp(&(b - e.speed_m_s).abs()))
        };
        match e.closed_form_speed_m_s {
            Some(c) if m_s_to_km_h((c - e.speed_m_s).abs()) > CLOSED_FORM_TOL_KM_H => {
                notes.push(format!(
                    "{} event at {:.6} km/h differs from its closed form {:.6} km/h",
                    e.kind.name(),
                    m_s_to_km_h(e.speed_m_s),
                    m_s_to_km_h(c)
                ))
            }
            None => notes.push(format!(
                "{} event at {:.6} km/h has no closed-form root",
                e.kind.name(),
                m_s_to_km_h(e.speed_m_s)
            )),
            _ => {}
        }
    }
    AxisReport {
        axis,
        mode: model.mode,
        status_at_v0,
        events,
        notes,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::units::{deg_to_rad, km_h_to_m_s};
    use CriticalKind::*;
    use Crossing::*;
    use approx::assert_relative_eq;

    fn grid() -> SpeedGrid {
        SpeedGrid::new(km_h_to_m_s(700.0), km_h_to_m_s(1.0)).unwrap()
    }

    fn vertical(kp: f64, mode: Mode) -> CurvedModel {
        CurvedModel::paper_table1(kp, mode)
    }

    /// Lateral case: R_H = 4000 m, bank 5°, k_p,y = 5000 V/m.
    fn lateral(mode: Mode) -> CurvedModel {
        let mut m = CurvedModel::paper_table1(20_000.0, mode);
        m.lateral_gains.kp_v_m = 5_000.0;
        m.track.horizontal_curvature_1_m = 1.0 / 4000.0;
        m.track.bank_rad = deg_to_rad(5.0);
        m
    }

    /// Checks status, the (kind, direction) sequence, closed-form agreement to 1e-6 km/h, the Hopf
    /// frequency ω_H² = k_ep/m, and that nothing is left unexplained. Returns the events.
    fn check(
        model: &CurvedModel,
        axis: Axis,
        grid: &SpeedGrid,
        status: StatusAtV0,
        want: &[(CriticalKind, Crossing)],
    ) -> Vec<CriticalEvent> {
        let report = critical_speeds(model, axis, grid);
        assert!(report.notes.is_empty(), "{:?}", report.notes);
        assert_eq!(report.status_at_v0, status);
        let got: Vec<_> = report
            .events
            .iter()
            .map(|e| (e.kind, e.direction))
            .collect();
        assert_eq!(got, want, "{:#?}", report.events);
        for e in &report.events {
            let c = e
                .closed_form_speed_m_s
                .expect("every event is cross-checked");
            let diff_km_h = m_s_to_km_h((e.speed_m_s - c).abs());
            assert!(diff_km_h <= 1e-6, "{e:?}: {diff_km_h} km/h");
            if e.kind == Hopf {
                let eq = AxisEquilibrium::at(model, axis, e.speed_m_s).unwrap();
                let omega_h = (eq.stiffness_n_m() / model.vehicle.mass_kg).sqrt();
                assert_relative_eq!(e.omega_rad_s.unwrap(), omega_h, max_relative = 1e-6);
            }
        }
        report.events
    }

    #[test]
    fn downforce_gives_a_static_crossing() {
        let mut m = vertical(18_000.0, Mode::QuasiStatic);
        m.aero.c_z = -0.05;
        check(
            &m,
            Axis::Vertical,
            &grid(),
            StatusAtV0::Stable,
            &[(Static, StableToUnstable)],
        );
    }

    #[test]
    fn lift_gives_a_hopf_crossing_in_coil_mode_only() {
        let mut m = vertical(18_000.0, Mode::Coil);
        m.aero.c_z = 0.05;
        check(
            &m,
            Axis::Vertical,
            &grid(),
            StatusAtV0::Stable,
            &[(Hopf, StableToUnstable)],
        );
        m.mode = Mode::QuasiStatic;
        check(&m, Axis::Vertical, &grid(), StatusAtV0::Stable, &[]);
    }

    /// K(17 000) < mg: statically unstable at rest; a crest relieves the load through K and then to 0.
    #[test]
    fn crest_unstable_at_rest_then_stable_then_equilibrium_lost() {
        let mut m = vertical(17_000.0, Mode::QuasiStatic);
        m.track.vertical_curvature_1_m = 1.0 / 2000.0;
        check(
            &m,
            Axis::Vertical,
            &grid(),
            StatusAtV0::UnstableStatic,
            &[(Static, UnstableToStable), (Equilibrium, Lost)],
        );
    }

    /// Coil k_p = 20 000 is Hopf-unstable at rest (§10); a sag raises the load through K_H and K.
    #[test]
    fn sag_in_coil_mode_crosses_twice() {
        let mut m = vertical(20_000.0, Mode::Coil);
        m.track.vertical_curvature_1_m = -1.0 / 4000.0;
        let want = [(Hopf, UnstableToStable), (Static, StableToUnstable)];
        let fine = check(&m, Axis::Vertical, &grid(), StatusAtV0::UnstableHopf, &want);
        // A 100 km/h grid puts both roots (≈320 and ≈356 km/h) in one cell: the closed-form check
        // must trigger the rescan and find both.
        let coarse_grid = SpeedGrid::new(km_h_to_m_s(700.0), km_h_to_m_s(100.0)).unwrap();
        let coarse = check(
            &m,
            Axis::Vertical,
            &coarse_grid,
            StatusAtV0::UnstableHopf,
            &want,
        );
        for (a, b) in fine.iter().zip(&coarse) {
            assert!(m_s_to_km_h((a.speed_m_s - b.speed_m_s).abs()) <= 1e-6);
        }
    }

    /// §9 step 6: a load that only touches K (crest + downforce: P has a maximum exactly at K)
    /// gives no sign change; the double closed-form root is reported as "touches".
    #[test]
    fn load_touching_the_threshold_is_reported_as_touches() {
        let mut m = vertical(18_000.0, Mode::QuasiStatic);
        m.track.vertical_curvature_1_m = 1.0 / 2000.0;
        m.aero.c_z = -0.5;
        let p = LoadQuadratic::of(&m, Axis::Vertical);
        let v_star = -p.c1_n_s_m / (2.0 * p.c2_n_s2_m2);
        let peak = p.load_n(v_star);
        // k_p with K(k_p) = k_m k_p²/R² = P(V*).
        m.vertical_gains.kp_v_m =
            m.magnet.resistance_ohm * (peak / m.magnet.force_constant_n_m2_a2()).sqrt();
        let events = check(
            &m,
            Axis::Vertical,
            &grid(),
            StatusAtV0::Stable,
            &[(Static, Touches), (Equilibrium, Lost)],
        );
        assert!((events[0].speed_m_s - v_star).abs() < 1e-6);
    }

    #[test]
    fn banked_curve_lateral_single_magnet() {
        let qs = lateral(Mode::QuasiStatic);
        check(
            &qs,
            Axis::Lateral,
            &grid(),
            StatusAtV0::NoEquilibrium,
            &[(Equilibrium, Appears), (Static, StableToUnstable)],
        );
        // Coil: Hopf-unstable as soon as the equilibrium appears (k_p > k_d/τ), stable above K_H.
        check(
            &lateral(Mode::Coil),
            Axis::Lateral,
            &grid(),
            StatusAtV0::NoEquilibrium,
            &[
                (Equilibrium, Appears),
                (Hopf, UnstableToStable),
                (Static, StableToUnstable),
            ],
        );
    }

    /// Pair: static events checked against the root of k_ep,pair(V), existence against |P_y| = 2F_b.
    #[test]
    fn opposed_pair_static_and_existence() {
        let mut m = lateral(Mode::QuasiStatic);
        m.lateral_magnets = LateralMagnets::OpposedPair {
            bias_force_n: 12_000.0,
        };
        let events = check(
            &m,
            Axis::Lateral,
            &grid(),
            StatusAtV0::Stable,
            &[(Static, StableToUnstable), (Equilibrium, Lost)],
        );
        // k_ep,pair < 0 before the outer magnet unloads: the static event precedes loss.
        assert!(events[0].speed_m_s < events[1].speed_m_s);
    }

    /// The Hurwitz indicator vanishes at the single-magnet Hopf threshold P = K_H (§5.2–5.3), and the
    /// coil pair's Hopf crossings are matched by its root.
    #[test]
    fn hurwitz_indicator_locates_hopf_crossings() {
        let mut m = vertical(18_000.0, Mode::Coil);
        m.aero.c_z = 0.05;
        let ev = critical_speeds(&m, Axis::Vertical, &grid()).events[0];
        let root = indicator_root(ev.speed_m_s, 1.0, |s| {
            AxisBlock::at(&m, Axis::Vertical, s).and_then(|b| hurwitz_hopf_indicator(&b))
        })
        .unwrap();
        assert!(m_s_to_km_h((root - ev.closed_form_speed_m_s.unwrap()).abs()) <= 1e-6);
        let mut pair = lateral(Mode::Coil);
        pair.lateral_magnets = LateralMagnets::OpposedPair {
            bias_force_n: 12_000.0,
        };
        let report = critical_speeds(&pair, Axis::Lateral, &grid());
        assert!(report.notes.is_empty(), "{:?}", report.notes);
        assert!(
            report.events.iter().any(|e| e.kind == Hopf),
            "{:?}",
            report.events
        );
        for e in &report.events {
            let c = e.closed_form_speed_m_s.unwrap();
            assert!(m_s_to_km_h((e.speed_m_s - c).abs()) <= 1e-6, "{e:?}");
        }
    }

    #[test]
    fn grids_that_cannot_bracket_are_rejected() {
        for (v_max, dv) in [
            (700.0, 0.0),
            (700.0, 800.0),
            (0.0, 1.0),
            (-5.0, 1.0),
            (f64::NAN, 1.0),
            (700.0, -1.0),
        ] {
            let err = SpeedGrid::new(km_h_to_m_s(v_max), km_h_to_m_s(dv)).unwrap_err();
            assert_eq!(err.exit_code(), 2);
            assert!(err.to_string().contains("scan."), "{err}");
        }
        assert_eq!(SpeedGrid::new(10.0, 3.0).unwrap().len(), 5);
        assert_relative_eq!(SpeedGrid::new(10.0, 3.0).unwrap().point(4), 10.0);
    }

    fn first_static(model: &CurvedModel, axis: Axis) -> f64 {
        critical_speeds(model, axis, &grid())
            .events
            .iter()
            .find(|e| e.kind == Static)
            .expect("a static event")
            .speed_m_s
    }

    fn first_hopf(model: &CurvedModel, axis: Axis) -> f64 {
        critical_speeds(model, axis, &grid())
            .events
            .iter()
            .find(|e| e.kind == Hopf)
            .expect("a Hopf event")
            .speed_m_s
    }

    /// §12 trend 3: the static critical speed does not depend on k_d.
    #[test]
    fn trend_static_speed_independent_of_kd() {
        let mut m = vertical(18_000.0, Mode::Coil);
        m.aero.c_z = -0.05;
        let a = first_static(&m, Axis::Vertical);
        m.vertical_gains.kd_v_s_m = 800.0;
        assert!((first_static(&m, Axis::Vertical) - a).abs() < 1e-8);
    }

    /// §12 trends 4 and 6: lateral B₁ rises with a centripetal coefficient (c_y < 0) and falls with
    /// a centrifugal one; vertical B₂ rises with lift and falls with downforce.
    #[test]
    fn trend_aero_coefficients_move_static_speeds() {
        let b1 = |c_y: f64| {
            let mut m = lateral(Mode::QuasiStatic);
            m.aero.c_y = c_y;
            first_static(&m, Axis::Lateral)
        };
        assert!(b1(-0.02) > b1(0.0) && b1(0.0) > b1(0.02));
        let b2 = |c_z: f64| {
            let mut m = vertical(18_000.0, Mode::QuasiStatic);
            m.track.vertical_curvature_1_m = -1.0 / 30_000.0;
            m.aero.c_z = c_z;
            first_static(&m, Axis::Vertical)
        };
        assert!(b2(0.02) > b2(0.0) && b2(0.0) > b2(-0.02));
    }

    /// §12 trend 5: under centripetal wind, B₁ rises with the bank angle.
    #[test]
    fn trend_bank_raises_lateral_static_speed_under_centripetal_wind() {
        let b1 = |bank_deg: f64| {
            let mut m = lateral(Mode::QuasiStatic);
            m.aero.c_y = -0.02;
            m.track.bank_rad = deg_to_rad(bank_deg);
            first_static(&m, Axis::Lateral)
        };
        assert!(b1(3.0) < b1(5.0) && b1(5.0) < b1(7.0));
    }

    /// §12 trend 7: the Hopf critical speed under load relief falls as k_p rises.
    #[test]
    fn trend_hopf_speed_falls_with_kp() {
        let hopf = |kp: f64| {
            let mut m = vertical(kp, Mode::Coil);
            m.aero.c_z = 0.05;
            first_hopf(&m, Axis::Vertical)
        };
        assert!(hopf(18_000.0) > hopf(18_100.0) && hopf(18_100.0) > hopf(18_200.0));
    }
}
