//! Quasi-static magnet loads on a curve (model-curved.md §3).
//!
//! Both loads are exact quadratics in the speed V \[m/s\]: P(V) = c₂V² + c₁V + c₀, with the
//! dynamic pressure q(V) = ½ρA_v(U + V)² of the head wind U:
//!
//! ```text
//! P_y(V) = m V² cos²β cosα/R_H + m V² sinα/R_V − m g cosβ sinα + c_y q(V)
//! P_z(V) = m g cosβ cosα + m V² cos²β sinα/R_H − m V² cosα/R_V − c_z q(V)
//! ```
//!
//! Every critical state is "P(V) = constant", solved in closed form by [`LoadQuadratic::roots`].

use super::params::{Axis, CurvedModel};

/// P(V) = c₂V² + c₁V + c₀ \[N\], V in m/s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoadQuadratic {
    /// c₂ \[N·s²/m²\].
    pub c2_n_s2_m2: f64,
    /// c₁ \[N·s/m\].
    pub c1_n_s_m: f64,
    /// c₀ \[N\].
    pub c0_n: f64,
}

/// A real root of P(V) = level.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoadRoot {
    /// The speed \[m/s\].
    pub speed_m_s: f64,
    /// True for a double root (P touches the level without crossing it).
    pub double: bool,
}

impl LoadQuadratic {
    /// The load quadratic of `axis` (model-curved.md §3, coefficient table).
    pub fn of(model: &CurvedModel, axis: Axis) -> Self {
        let m = model.vehicle.mass_kg;
        let g = model.vehicle.gravity_m_s2;
        let half_rho_a = 0.5 * model.vehicle.air_density_kg_m3 * model.vehicle.aero_area_m2;
        let u = model.vehicle.wind_speed_m_s;
        let (sa, ca) = model.track.bank_rad.sin_cos();
        let cb = model.track.slope_rad.cos();
        let kh = model.track.horizontal_curvature_1_m;
        let kv = model.track.vertical_curvature_1_m;
        // Aero term c·q(V) = c·½ρA_v(V² + 2UV + U²); `c_signed` is +c_y (lateral) or −c_z (vertical).
        let (curve_c2, gravity_c0, c_signed) = match axis {
            Axis::Lateral => (
                m * cb * cb * ca * kh + m * sa * kv,
                -m * g * cb * sa,
                model.aero.c_y,
            ),
            Axis::Vertical => (
                m * cb * cb * sa * kh - m * ca * kv,
                m * g * cb * ca,
                -model.aero.c_z,
            ),
        };
        LoadQuadratic {
            c2_n_s2_m2: curve_c2 + half_rho_a * c_signed,
            c1_n_s_m: 2.0 * half_rho_a * u * c_signed,
            c0_n: gravity_c0 + half_rho_a * u * u * c_signed,
        }
    }

    /// P(V) \[N\].
    pub fn load_n(&self, speed_m_s: f64) -> f64 {
        (self.c2_n_s2_m2 * speed_m_s + self.c1_n_s_m) * speed_m_s + self.c0_n
    }

    /// dP/dV \[N·s/m\].
    pub fn slope_n_s_m(&self, speed_m_s: f64) -> f64 {
        2.0 * self.c2_n_s2_m2 * speed_m_s + self.c1_n_s_m
    }

    /// Real roots of P(V) = `level_n` in [0, `v_max_m_s`], ascending (model-curved.md §9 step 6).
    ///
    /// Uses the cancellation-free form q = −½(b + sign(b)√Δ), V = q/a, c/q; a = 0 is solved as a
    /// linear equation. A discriminant within rounding of zero (|Δ| ≤ 1e-12·(b² + 4|ac|)) is a
    /// double root −b/(2a), flagged [`LoadRoot::double`].
    pub fn roots(&self, level_n: f64, v_max_m_s: f64) -> Vec<LoadRoot> {
        let (a, b, c) = (self.c2_n_s2_m2, self.c1_n_s_m, self.c0_n - level_n);
        let mut out = Vec::with_capacity(2);
        let mut push = |v: f64, double: bool| {
            if v.is_finite() && (0.0..=v_max_m_s).contains(&v) {
                out.push(LoadRoot {
                    speed_m_s: v,
                    double,
                });
            }
        };
        if a == 0.0 {
            if b != 0.0 {
                push(-c / b, false);
            }
        } else {
            let disc = b * b - 4.0 * a * c;
            let scale = b * b + 4.0 * (a * c).abs();
            if disc.abs() <= 1e-12 * scale {
                push(-b / (2.0 * a), true);
            } else if disc > 0.0 {
                let q = -0.5 * (b + b.signum() * disc.sqrt());
                if q == 0.0 {
                    // b = 0 and c = 0 cannot reach here (disc would be 0); b = 0, c ≠ 0: ±√(−c/a).
                    let r = (-c / a).sqrt();
                    push(-r, false);
                    push(r, false);
                } else {
                    push(q / a, false);
                    push(c / q, false);
                }
            }
        }
        out.sort_by(|x, y| x.speed_m_s.total_cmp(&y.speed_m_s));
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::curved::params::Mode;
    use approx::assert_relative_eq;

    fn curved_model() -> CurvedModel {
        let mut model = CurvedModel::paper_table1(20_000.0, Mode::QuasiStatic);
        model.track.horizontal_curvature_1_m = 1.0 / 4000.0;
        model.track.vertical_curvature_1_m = -1.0 / 15_000.0;
        model.track.bank_rad = 0.08;
        model.track.slope_rad = 0.02;
        model.aero.c_y = 0.03;
        model.aero.c_z = -0.02;
        model
    }

    /// The quadratic coefficients reproduce the direct load formula of §3 at any speed.
    #[test]
    fn quadratic_equals_direct_formula() {
        let model = curved_model();
        let (m, g) = (model.vehicle.mass_kg, model.vehicle.gravity_m_s2);
        let (a, b) = (model.track.bank_rad, model.track.slope_rad);
        let (kh, kv) = (
            model.track.horizontal_curvature_1_m,
            model.track.vertical_curvature_1_m,
        );
        for v in [0.0, 13.0, 97.5, 194.4] {
            let q = 0.5 * 1.225 * 10.0 * (10.7 + v) * (10.7_f64 + v);
            let py = m * v * v * b.cos().powi(2) * a.cos() * kh + m * v * v * a.sin() * kv
                - m * g * b.cos() * a.sin()
                + model.aero.c_y * q;
            let pz = m * g * b.cos() * a.cos() + m * v * v * b.cos().powi(2) * a.sin() * kh
                - m * v * v * a.cos() * kv
                - model.aero.c_z * q;
            assert_relative_eq!(
                LoadQuadratic::of(&model, Axis::Lateral).load_n(v),
                py,
                max_relative = 1e-13
            );
            assert_relative_eq!(
                LoadQuadratic::of(&model, Axis::Vertical).load_n(v),
                pz,
                max_relative = 1e-13
            );
        }
    }

    #[test]
    fn straight_level_track_at_rest() {
        let model = CurvedModel::paper_table1(20_000.0, Mode::QuasiStatic);
        assert_relative_eq!(
            LoadQuadratic::of(&model, Axis::Vertical).load_n(0.0),
            206_010.0,
            max_relative = 1e-15
        );
        assert!(LoadQuadratic::of(&model, Axis::Lateral).load_n(50.0).abs() <= 0.0);
    }

    #[test]
    fn roots_solve_the_quadratic_and_handle_degenerate_cases() {
        let p = LoadQuadratic {
            c2_n_s2_m2: 2.0,
            c1_n_s_m: -30.0,
            c0_n: 100.0,
        };
        let r = p.roots(0.0, 100.0);
        assert_eq!(r.len(), 2);
        assert_relative_eq!(r[0].speed_m_s, 5.0, max_relative = 1e-15);
        assert_relative_eq!(r[1].speed_m_s, 10.0, max_relative = 1e-15);
        assert_eq!(p.roots(0.0, 7.0).len(), 1);
        // Double root: touches at V = 7.5 where P = 100 − 112.5 = −12.5.
        let d = p.roots(-12.5, 100.0);
        assert_eq!(d.len(), 1);
        assert!(d[0].double);
        assert_relative_eq!(d[0].speed_m_s, 7.5, max_relative = 1e-12);
        // Linear.
        let lin = LoadQuadratic {
            c2_n_s2_m2: 0.0,
            c1_n_s_m: 4.0,
            c0_n: -8.0,
        };
        assert_relative_eq!(lin.roots(0.0, 10.0)[0].speed_m_s, 2.0, max_relative = 1e-15);
        // Constant: no roots.
        let constant = LoadQuadratic {
            c2_n_s2_m2: 0.0,
            c1_n_s_m: 0.0,
            c0_n: 1.0,
        };
        assert!(constant.roots(0.0, 10.0).is_empty());
        // Tiny c₂ (aero on straight track): stable formula keeps the small root accurate.
        let tiny = LoadQuadratic {
            c2_n_s2_m2: 1e-12,
            c1_n_s_m: 1.0,
            c0_n: -3.0,
        };
        assert_relative_eq!(
            tiny.roots(0.0, 10.0)[0].speed_m_s,
            3.0,
            max_relative = 1e-10
        );
    }
}
