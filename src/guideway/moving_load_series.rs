//! Closed-form response of independent simply supported spans to constant forces moving at one
//! speed (model-vfife.md §4.3, extended to any layout by superposition; §2.11 modes).
//!
//! Per span (length L, EI, m, mass-proportional damping a₀, so 2ξ_jω_j = a₀) and sine mode
//! j, u_y = Σ_j q_j sin(jπx_l/L) with
//!
//! q̈_j + a₀ q̇_j + ω_j² q_j = −(2/(mL)) Σ_i P_i sin(jπ x_l,i(t)/L),  ω_j = (jπ/L)²√(EI/m),
//!
//! each force acting while it is on the span. Each force's term is Frýba's solution (§4.3) shifted
//! to the time the force enters the span, then free vibration from its state at exit.
//!
//! The series is evaluated in the mode-acceleration form: the exact static influence lines of the
//! forces on the span, plus Σ_j (q_j − q_j^qs) φ_j with q_j^qs = f_j(t)/ω_j² the quasi-static
//! modal coordinates. The correction of mode j is the transient left by the force's entry and
//! exit, of relative size Ω_j/ω_j · 1/j⁴ ∝ 1/j⁵, so deflections and end rotations converge like
//! 1/j⁵ and 1/j⁴ (the plain sums only like 1/j⁴ and 1/j³).

use std::f64::consts::PI;

use super::GuidewayParams;
use crate::error::{Error, Result};

/// Mid-span deflection and end rotations of one span at one time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpanResponse {
    /// u_y(L/2) [m] (upward positive).
    pub mid_displacement_m: f64,
    /// β at the left support [rad].
    pub start_rotation_rad: f64,
    /// β at the right support [rad].
    pub end_rotation_rad: f64,
}

/// The series for one layout of forces and one speed over every span of `params`.
#[derive(Debug, Clone)]
pub struct MovingLoadSeries {
    span_m: f64,
    spans: usize,
    ei_n_m2: f64,
    speed_m_s: f64,
    half_a0: f64,
    /// f = −2/(mL) per newton.
    modal_load_per_n: f64,
    omega: Vec<f64>,
    /// Track positions of the forces at t = 0 [m] and their downward magnitudes [N].
    forces: Vec<(f64, f64)>,
}

impl MovingLoadSeries {
    /// Forces `forces_n[i]` at x_i(t) = `x0_m` + `offsets_m[i]` + v t, `modes` sine modes per
    /// span. Every force must start on the rigid ground ahead of the guideway (x_i(0) ≤ 0).
    pub fn new(
        params: &GuidewayParams,
        speed_m_s: f64,
        x0_m: f64,
        offsets_m: &[f64],
        forces_n: &[f64],
        modes: usize,
    ) -> Result<Self> {
        params.validate()?;
        if !(speed_m_s.is_finite() && speed_m_s > 0.0) {
            return Err(Error::invalid("speed", speed_m_s, "must be > 0 m/s"));
        }
        if offsets_m.len() != forces_n.len() || modes == 0 {
            return Err(Error::invalid(
                "moving-load series",
                format!(
                    "{} offsets, {} forces, {modes} modes",
                    offsets_m.len(),
                    forces_n.len()
                ),
                "one force per offset and at least one mode",
            ));
        }
        let forces: Vec<(f64, f64)> = offsets_m
            .iter()
            .zip(forces_n)
            .map(|(s, p)| (x0_m + s, *p))
            .collect();
        if let Some(x) = forces.iter().map(|f| f.0).find(|x| x.is_nan() || *x > 0.0) {
            return Err(Error::invalid(
                "moving-load series start",
                x,
                "every force must start at x ≤ 0 (ahead of the guideway)",
            ));
        }
        Ok(Self {
            span_m: params.span_length_m,
            spans: params.spans,
            ei_n_m2: params.ei_n_m2,
            speed_m_s,
            half_a0: 0.5 * params.a0_per_s(),
            modal_load_per_n: -2.0 / (params.mass_per_length_kg_m * params.span_length_m),
            omega: (1..=modes).map(|j| params.omega_bare_rad_s(j)).collect(),
            forces,
        })
    }

    /// Response of span `k` (0-based) at time `t_s`.
    pub fn span_response(&self, k: usize, t_s: f64) -> SpanResponse {
        let (l, v) = (self.span_m, self.speed_m_s);
        let start = k as f64 * l;
        let mut r = SpanResponse {
            mid_displacement_m: 0.0,
            start_rotation_rad: 0.0,
            end_rotation_rad: 0.0,
        };
        if k >= self.spans {
            return r;
        }
        for &(x_start, p) in &self.forces {
            let t_in = (start - x_start) / v;
            if t_s <= t_in {
                continue;
            }
            let a = x_start + v * t_s - start;
            if a < l {
                let s = static_response(l, self.ei_n_m2, a, p);
                r.mid_displacement_m += s.mid_displacement_m;
                r.start_rotation_rad += s.start_rotation_rad;
                r.end_rotation_rad += s.end_rotation_rad;
            }
            for (j, &w) in self.omega.iter().enumerate() {
                let n = (j + 1) as f64;
                let f = self.modal_load_per_n * p;
                let mut q = self.mode(w, n * PI * v / l, f, t_s - t_in);
                if a < l {
                    q -= f * (n * PI * a / l).sin() / (w * w);
                }
                r.mid_displacement_m += q * (n * PI / 2.0).sin();
                r.start_rotation_rad += q * n * PI / l;
                r.end_rotation_rad += q * n * PI / l * if j % 2 == 0 { -1.0 } else { 1.0 };
            }
        }
        r
    }

    /// q of one mode (ω, forcing frequency Ω = jπv/L, amplitude f) a time τ after the force
    /// entered the span: forced while on it, free from its exit state afterwards.
    fn mode(&self, w: f64, big: f64, f: f64, tau: f64) -> f64 {
        let t_exit = self.span_m / self.speed_m_s;
        if tau <= t_exit {
            return self.forced(w, big, f, tau).0;
        }
        let (q0, v0) = self.forced(w, big, f, t_exit);
        let sig = self.half_a0;
        let wd = (w * w - sig * sig).sqrt();
        let s = tau - t_exit;
        (-sig * s).exp() * (q0 * (wd * s).cos() + (v0 + sig * q0) / wd * (wd * s).sin())
    }

    /// (q, q̇) of q̈ + 2σq̇ + ω²q = f sin Ωτ from rest (σ = a₀/2), Frýba's damped form (§4.3);
    /// the undamped resonance Ω = ω by its limit f/(2ω²)(sin ωτ − ωτ cos ωτ).
    fn forced(&self, w: f64, big: f64, f: f64, t: f64) -> (f64, f64) {
        let sig = self.half_a0;
        if sig == 0.0 && (w - big).abs() < 1e-9 * w {
            let q = f / (2.0 * w * w) * ((w * t).sin() - w * t * (w * t).cos());
            return (q, 0.5 * f * t * (w * t).sin());
        }
        let d = (w * w - big * big).powi(2) + (2.0 * sig * big).powi(2);
        let (s, c) = (big * t).sin_cos();
        let qp = f * ((w * w - big * big) * s - 2.0 * sig * big * c) / d;
        let vp = f * big * ((w * w - big * big) * c + 2.0 * sig * big * s) / d;
        let wd = (w * w - sig * sig).sqrt();
        let a = f * 2.0 * sig * big / d;
        let b = (sig * a - f * (w * w - big * big) * big / d) / wd;
        let e = (-sig * t).exp();
        let (sd, cd) = (wd * t).sin_cos();
        let qh = e * (a * cd + b * sd);
        let vh = e * ((-sig * a + wd * b) * cd + (-sig * b - wd * a) * sd);
        (qp + qh, vp + vh)
    }
}

/// Static response of a simply supported span (L, EI) to a downward force P at x_l = `a_m`
/// (influence lines, u_y upward): u_y(x) = −P b x (L² − b² − x²)/(6LEI) for x ≤ a (b = L − a,
/// mirrored for x > a), β_A = −P a b (L + b)/(6LEI), β_B = +P a b (L + a)/(6LEI).
pub fn static_response(l: f64, ei_n_m2: f64, a_m: f64, p_n: f64) -> SpanResponse {
    let b = l - a_m;
    let k = p_n / (6.0 * l * ei_n_m2);
    let x = 0.5 * l;
    let mid = if x <= a_m {
        -k * b * x * (l * l - b * b - x * x)
    } else {
        -k * a_m * x * (l * l - a_m * a_m - x * x)
    };
    SpanResponse {
        mid_displacement_m: mid,
        start_rotation_rad: -k * a_m * b * (l + b),
        end_rotation_rad: k * a_m * b * (l + a_m),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The mode-acceleration form (40 modes) equals the plain modal sum (400) for the deflection,
    /// and at α = 1 (undamped) the exit deflection is −v₀π/2 (§4.3 headline fact).
    #[test]
    fn series_forms_agree_and_resonance_exit_value_holds() {
        let p = GuidewayParams {
            spans: 1,
            damping_ratio: 0.0,
            ..GuidewayParams::paper002(1.0)
        };
        let f1 = p.omega_bare_rad_s(1) / (2.0 * PI);
        let v = 2.0 * f1 * p.span_length_m;
        let s = MovingLoadSeries::new(&p, v, 0.0, &[0.0], &[1e5], 8).unwrap();
        let v0 = 2.0 * 1e5 * p.span_length_m.powi(3) / (PI.powi(4) * p.ei_n_m2);
        let exit = s.span_response(0, p.span_length_m / v * (1.0 - 1e-12));
        assert!((exit.mid_displacement_m / (-v0 * PI / 2.0) - 1.0).abs() < 1e-6);
        // plain sum of 400 modes at a few times, against the 40-mode corrected form
        let many = MovingLoadSeries::new(&p, 0.3 * v, 0.0, &[0.0], &[1e5], 400).unwrap();
        let few = MovingLoadSeries::new(&p, 0.3 * v, 0.0, &[0.0], &[1e5], 40).unwrap();
        for t in [0.05, 0.11, 0.2] {
            let plain: f64 = (1..=400)
                .map(|j| {
                    let w = p.omega_bare_rad_s(j);
                    let big = j as f64 * PI * 0.3 * v / p.span_length_m;
                    many.forced(w, big, many.modal_load_per_n * 1e5, t).0
                        * (j as f64 * PI / 2.0).sin()
                })
                .sum();
            let got = few.span_response(0, t).mid_displacement_m;
            assert!(
                (got - plain).abs() < 1e-7 * plain.abs(),
                "{t}: {got} {plain}"
            );
        }
    }
}
