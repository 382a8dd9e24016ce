//! PD current-controlled levitation magnet (model-vfife.md §3.5, conventions.md §2.3).
//!
//! I = clamp(K_p(h − h₀) + K_d ḣ + I₀, 0, I_max), F = K_e (I/h)²; no coil dynamics.

use super::EventKind;
use crate::error::{Error, Result};

/// Controller and magnet constants.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct MagnetParams {
    /// Equilibrium current I₀ [A].
    pub equilibrium_current_a: f64,
    /// Proportional gain K_p [A/m].
    pub kp_a_m: f64,
    /// Derivative gain K_d [A·s/m].
    pub kd_a_s_m: f64,
    /// Nominal gap h₀ [m].
    pub nominal_gap_m: f64,
    /// Force constant K_e [N·m²/A²].
    pub ke_n_m2_a2: f64,
    /// Optional upper current limit [A].
    pub max_current_a: Option<f64>,
}

impl MagnetParams {
    /// Paper-002 controller (§3.3) with the default K_e = F_s h₀²/I₀², so h_eq = h₀.
    pub fn paper002(static_force_n: f64) -> Self {
        let (i0, h0) = (25.74, 8.5e-3);
        Self {
            equilibrium_current_a: i0,
            kp_a_m: 65_000.0,
            kd_a_s_m: 1_500.0,
            nominal_gap_m: h0,
            ke_n_m2_a2: static_force_n * h0 * h0 / (i0 * i0),
            max_current_a: None,
        }
    }

    /// Commanded current before clamping, I = K_p(h − h₀) + K_d ḣ + I₀ [A].
    #[inline]
    pub fn commanded_current_a(&self, gap_m: f64, gap_rate_m_s: f64) -> f64 {
        self.kp_a_m * (gap_m - self.nominal_gap_m)
            + self.kd_a_s_m * gap_rate_m_s
            + self.equilibrium_current_a
    }

    /// Equilibrium gap h_eq: the root of K_e((K_p(h − h₀) + I₀)/h)² = F_s nearest h₀, bracketed in
    /// h₀ ± 0.3 mm (§3.5). Equals h₀ for the default K_e.
    pub fn equilibrium_gap_m(&self, static_force_n: f64) -> Result<f64> {
        let g = |h: f64| {
            let i = self.commanded_current_a(h, 0.0);
            self.ke_n_m2_a2 * (i / h) * (i / h) - static_force_n
        };
        let h0 = self.nominal_gap_m;
        if g(h0).abs() <= 1e-12 * static_force_n {
            return Ok(h0);
        }
        let (mut lo, mut hi) = (h0 - 3e-4, h0 + 3e-4);
        if !(g(lo) < 0.0 && g(hi) > 0.0) {
            return Err(Error::invalid(
                "vehicle.ke_n_m2_a2",
                self.ke_n_m2_a2,
                format!(
                    "no stable equilibrium gap within nominal_gap_mm ± 0.3 mm; K_e near \
                     F_s h0²/I0² = {:.5e} N*m^2/A^2 is expected",
                    static_force_n * h0 * h0 / self.equilibrium_current_a.powi(2)
                ),
            ));
        }
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if g(mid) > 0.0 {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        Ok(0.5 * (lo + hi))
    }

    /// Linearised stiffness and damping at the equilibrium (h_eq, I_eq, F_s):
    /// k_m = ∂F/∂h = 2F_s(K_p/I − 1/h), c_m = ∂F/∂ḣ = 2F_s K_d/I (§3.5) [N/m, N·s/m].
    pub fn linearised(&self, gap_eq_m: f64, static_force_n: f64) -> (f64, f64) {
        let i = self.commanded_current_a(gap_eq_m, 0.0);
        (
            2.0 * static_force_n * (self.kp_a_m / i - 1.0 / gap_eq_m),
            2.0 * static_force_n * self.kd_a_s_m / i,
        )
    }
}

/// The PD magnet law linearised about its levitation equilibrium (methods.md §2): with
/// Δh = h − h_eq, I = I_eq + K_pΔh + K_dḣ and F = F_s + k_hΔh + k_ḣḣ, where k_h = ∂F/∂h and
/// k_ḣ = ∂F/∂ḣ at (h_eq, 0) ([`MagnetParams::linearised`]). No clamping: the current may go
/// negative (the nonlinearity the pseudo-excitation method cannot represent).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TangentMagnet {
    /// Equilibrium gap h_eq [m].
    pub gap_eq_m: f64,
    /// Equilibrium current I_eq = K_p(h_eq − h₀) + I₀ [A].
    pub current_eq_a: f64,
    /// Static force F_s [N].
    pub force_eq_n: f64,
    /// Proportional gain K_p [A/m].
    pub kp_a_m: f64,
    /// Derivative gain K_d [A·s/m].
    pub kd_a_s_m: f64,
    /// Tangent stiffness k_h [N/m].
    pub k_h_n_m: f64,
    /// Tangent damping k_ḣ [N·s/m].
    pub k_hdot_n_s_m: f64,
}

impl TangentMagnet {
    /// The tangent of `params` at the equilibrium gap `gap_eq_m` under `static_force_n`.
    pub fn new(params: &MagnetParams, gap_eq_m: f64, static_force_n: f64) -> Self {
        let (k_h_n_m, k_hdot_n_s_m) = params.linearised(gap_eq_m, static_force_n);
        Self {
            gap_eq_m,
            current_eq_a: params.commanded_current_a(gap_eq_m, 0.0),
            force_eq_n: static_force_n,
            kp_a_m: params.kp_a_m,
            kd_a_s_m: params.kd_a_s_m,
            k_h_n_m,
            k_hdot_n_s_m,
        }
    }

    /// Linear current and force at gap `gap_m` and rate `gap_rate_m_s` (never clamped).
    #[inline(always)]
    pub fn evaluate(&self, gap_m: f64, gap_rate_m_s: f64) -> MagnetOutput {
        let dh = gap_m - self.gap_eq_m;
        MagnetOutput {
            current_a: self.current_eq_a + self.kp_a_m * dh + self.kd_a_s_m * gap_rate_m_s,
            force_n: self.force_eq_n + self.k_h_n_m * dh + self.k_hdot_n_s_m * gap_rate_m_s,
            clamp: None,
        }
    }
}

/// Output of one magnet evaluation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MagnetOutput {
    /// Applied (clamped) current [A].
    pub current_a: f64,
    /// Attraction magnitude F ≥ 0 [N].
    pub force_n: f64,
    /// Which clamp acted, if any.
    pub clamp: Option<EventKind>,
}

/// The controlled magnet: stateless; the gap rate is supplied by the caller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PdMagnet {
    /// Constants.
    pub params: MagnetParams,
}

impl PdMagnet {
    /// I = clamp(K_p(h − h₀) + K_d ḣ + I₀, 0, I_max), F = K_e(I/h)²; requires h > 0. The
    /// branches on the data are written as selects of computed values, which the compiler can
    /// make branch-free, so that a loop over magnets vectorises.
    #[inline(always)]
    pub fn evaluate(&self, gap_m: f64, gap_rate_m_s: f64) -> MagnetOutput {
        let p = &self.params;
        let commanded = p.commanded_current_a(gap_m, gap_rate_m_s);
        let max = p.max_current_a.unwrap_or(f64::INFINITY);
        let (i, clamp) = if commanded < 0.0 {
            (0.0, Some(EventKind::CurrentClampedAtZero))
        } else if commanded > max {
            (max, Some(EventKind::CurrentClampedAtMax))
        } else {
            (commanded, None)
        };
        let ratio = i / gap_m;
        MagnetOutput {
            current_a: i,
            force_n: p.ke_n_m2_a2 * ratio * ratio,
            clamp,
        }
    }
}

/// A magnet law: current and force from the gap and its rate (the PD law or its tangent).
pub trait MagnetLaw {
    /// Current, force and clamping at gap `gap_m` [m] and rate `gap_rate_m_s` [m/s].
    fn evaluate(&self, gap_m: f64, gap_rate_m_s: f64) -> MagnetOutput;
}

impl MagnetLaw for PdMagnet {
    #[inline(always)]
    fn evaluate(&self, gap_m: f64, gap_rate_m_s: f64) -> MagnetOutput {
        PdMagnet::evaluate(self, gap_m, gap_rate_m_s)
    }
}

impl MagnetLaw for TangentMagnet {
    #[inline(always)]
    fn evaluate(&self, gap_m: f64, gap_rate_m_s: f64) -> MagnetOutput {
        TangentMagnet::evaluate(self, gap_m, gap_rate_m_s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const F_S: f64 = 10_570.275;

    #[test]
    fn default_ke_gives_h0_and_spec_linearisation() {
        let p = MagnetParams::paper002(F_S);
        let h = p.equilibrium_gap_m(F_S).unwrap();
        assert!((h - 8.5e-3).abs() < 1e-15);
        let (k, c) = p.linearised(h, F_S);
        // Spec §5: k_m = 5.090e7 N/m, c_m = 1.232e6 N·s/m (4 digits).
        assert!((k - 5.090e7).abs() < 0.0005e7, "{k:e}");
        assert!((c - 1.232e6).abs() < 0.0005e6, "{c:e}");
    }

    /// Spec §6 item 3: K_e = 1.1170e-3 with h₀ = 8.5223 mm puts the equilibrium near 8.53 mm.
    #[test]
    fn calibrated_ke_equilibrium_is_solved() {
        let mut p = MagnetParams::paper002(F_S);
        p.ke_n_m2_a2 = F_S * (8.53e-3f64 / 26.24).powi(2);
        p.nominal_gap_m = 8.5223e-3;
        let h = p.equilibrium_gap_m(F_S).unwrap();
        let out = PdMagnet { params: p }.evaluate(h, 0.0);
        assert!((out.force_n - F_S).abs() < 1e-9 * F_S);
        // I − I₀ = K_p(h − h₀) with I = 26.24 A, h = 8.53 mm (the paper's Table 3 pair).
        assert!((h - 8.53e-3).abs() < 2e-7, "{h}");
    }

    /// conventions.md §2.3 sign-consistency test: a single controlled magnet carrying the mass
    /// m = F_s/g on a rigid guideway. A positive step r = +1 mm of the rail surface (which opens
    /// the gap) must make the magnet rise to z_m = +r exactly (F = mg needs h = h_eq).
    #[test]
    fn single_magnet_follows_a_positive_rail_step() {
        let g = 9.81;
        let m = F_S / g;
        let p = MagnetParams::paper002(F_S);
        let mag = PdMagnet { params: p };
        let h_eq = p.equilibrium_gap_m(F_S).unwrap();
        let (k, c) = p.linearised(h_eq, F_S);
        let r = 1e-3;
        // Lagged-velocity stability needs Δt < 2m/c ≈ 1.7e-3 s; use well below.
        let dt = 2e-5;
        let (mut z, mut z_prev) = (0.0f64, 0.0f64);
        let mut h_prev = h_eq + r;
        let mut z_max = 0.0f64;
        // Settling: poles of m s² + c s + k; slow pole ≈ k/c = 41 1/s → 1 s is > 40 time constants.
        for _ in 0..(1.0 / dt) as usize {
            let h = h_eq + r - z;
            assert!(h > 0.0);
            let out = mag.evaluate(h, (h - h_prev) / dt);
            let z_next = 2.0 * z - z_prev + dt * dt * (out.force_n - m * g) / m;
            h_prev = h;
            z_prev = z;
            z = z_next;
            z_max = z_max.max(z);
        }
        assert!(k > 0.0 && c > 0.0);
        assert!((z - r).abs() < 1e-12, "steady z_m = {z:e}, r = {r:e}");
        assert!(z_max > 0.0);
    }

    /// The tangent law is the first-order Taylor expansion of the PD law: its error shrinks as
    /// the square of the perturbation (ratio 4 when the step halves), and it equals the PD law at
    /// the equilibrium.
    #[test]
    fn tangent_magnet_is_the_first_order_expansion() {
        let p = MagnetParams::paper002(F_S);
        let h = p.equilibrium_gap_m(F_S).unwrap();
        let (pd, lin) = (PdMagnet { params: p }, TangentMagnet::new(&p, h, F_S));
        assert!((lin.evaluate(h, 0.0).force_n - pd.evaluate(h, 0.0).force_n).abs() < 1e-9);
        let err = |e: f64| {
            let (dh, rate) = (1e-5 * e, 1e-3 * e);
            let (a, b) = (pd.evaluate(h + dh, rate), lin.evaluate(h + dh, rate));
            assert!((a.current_a - b.current_a).abs() < 1e-12);
            (a.force_n - b.force_n).abs()
        };
        let ratio = err(1.0) / err(0.5);
        assert!((ratio - 4.0).abs() < 0.05, "{ratio}");
        assert_eq!(lin.evaluate(1e-3, -10.0).clamp, None);
    }

    #[test]
    fn negative_command_is_clamped_and_reported() {
        let mut p = MagnetParams::paper002(F_S);
        p.max_current_a = Some(40.0);
        let mag = PdMagnet { params: p };
        let low = mag.evaluate(5e-3, -1.0);
        assert_eq!(low.clamp, Some(EventKind::CurrentClampedAtZero));
        assert!(low.force_n.abs() < 1e-300);
        let high = mag.evaluate(12e-3, 1.0);
        assert_eq!(high.clamp, Some(EventKind::CurrentClampedAtMax));
        assert!((high.current_a - 40.0).abs() < 1e-12);
    }
}
