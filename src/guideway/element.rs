//! Planar beam element forces by fictitious reverse motion (model-vfife.md §2.5).
//!
//! Single path unit: the reference is the undeformed, straight element of length `l₀` for the
//! whole run (total co-rotational form). DOF order of an element is
//! `(u_x,p, u_y,p, β_p, u_x,q, u_y,q, β_q)`.

/// Section properties of an element.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Section {
    /// Axial stiffness EA [N].
    pub ea_n: f64,
    /// Bending stiffness EI [N·m²].
    pub ei_n_m2: f64,
    /// Undeformed element length l₀ [m].
    pub length_m: f64,
}

/// Deformation coordinates of an element after the reverse motion (§2.5 step 2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Deformation {
    /// Axial stretch Δe = l − l₀ [m].
    pub stretch_m: f64,
    /// Rotation θ₁ of end p relative to the chord [rad].
    pub theta1_rad: f64,
    /// Rotation θ₂ of end q relative to the chord [rad].
    pub theta2_rad: f64,
    /// Current chord length l [m].
    pub chord_m: f64,
    /// 1/l [1/m].
    pub inv_chord_per_m: f64,
    /// cos φ of the current chord.
    pub cos_phi: f64,
    /// sin φ of the current chord.
    pub sin_phi: f64,
}

/// End forces of an element (§2.5 step 4): particle p receives (F_x, F_y, −M₁), particle q
/// (−F_x, −F_y, −M₂).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EndForces {
    /// F_x = Nc + Vs on p [N].
    pub fx_n: f64,
    /// F_y = Ns − Vc on p [N].
    pub fy_n: f64,
    /// End moment M₁ at p [N·m].
    pub m1_n_m: f64,
    /// End moment M₂ at q [N·m].
    pub m2_n_m: f64,
}

impl Section {
    /// Reverse motion (§2.5 steps 1–2): chord d = (l₀ + Δu_x, Δu_y), φ = atan2(d_y, d_x),
    /// Δe = (2l₀Δu_x + Δu_x² + Δu_y²)/(l + l₀) (cancellation-free), θ₁ = β_p − φ, θ₂ = β_q − φ.
    /// The fast path of [`deformation_fast`](Self::deformation_fast) where it is in range, else
    /// [`deformation_exact`](Self::deformation_exact).
    #[inline(always)]
    pub fn deformation(&self, u: &[f64; 6]) -> Deformation {
        match self.deformation_fast(u) {
            (d, true) => d,
            (_, false) => self.deformation_exact(u),
        }
    }

    /// The same by series, exact to rounding where the flag is `true`; branch-free.
    ///
    /// With y = (l² − l₀²)/l₀², l = l₀√(1+y) and 1/l by their binomial series to y⁴ (truncation
    /// < y⁵ ≈ 10⁻²⁰ for |y| < 10⁻⁴), so Δe = l₀(y/2 − y²/8 + y³/16 − 5y⁴/128) without
    /// cancellation; with sin φ = Δu_y/l, φ = asin(sin φ) by its series to the 7th power
    /// (truncation < 10⁻¹⁹ φ for |sin φ| < 10⁻²). No division or square root per element.
    /// The flag: d_x > 0, |y| < 10⁻⁴ and |sin φ| < 10⁻²; outside, the values are meaningless.
    #[inline(always)]
    pub fn deformation_fast(&self, u: &[f64; 6]) -> (Deformation, bool) {
        let l0 = self.length_m;
        let inv_l0 = 1.0 / l0;
        let dux = u[3] - u[0];
        let duy = u[4] - u[1];
        let dx = l0 + dux;
        let num = 2.0 * l0 * dux + dux * dux + duy * duy;
        let y = num * inv_l0 * inv_l0;
        let inv_l = inv_l0 * (1.0 + y * (-0.5 + y * (0.375 + y * (-0.3125 + y * 0.2734375))));
        let stretch = l0 * y * (0.5 + y * (-0.125 + y * (0.0625 - y * 0.0390625)));
        let sin_phi = duy * inv_l;
        let s2 = sin_phi * sin_phi;
        let phi = sin_phi * (1.0 + s2 * (1.0 / 6.0 + s2 * (3.0 / 40.0 + s2 * (5.0 / 112.0))));
        let in_range = (dx > 0.0) & (y.abs() < 1e-4) & (sin_phi.abs() < 1e-2);
        let d = Deformation {
            stretch_m: stretch,
            theta1_rad: u[2] - phi,
            theta2_rad: u[5] - phi,
            chord_m: l0 + stretch,
            inv_chord_per_m: inv_l,
            cos_phi: dx * inv_l,
            sin_phi,
        };
        (d, in_range)
    }

    /// The reverse motion by the exact formulas (sqrt, atan2, one division each).
    pub fn deformation_exact(&self, u: &[f64; 6]) -> Deformation {
        let l0 = self.length_m;
        let dux = u[3] - u[0];
        let duy = u[4] - u[1];
        let dx = l0 + dux;
        let l = (dx * dx + duy * duy).sqrt();
        let phi = duy.atan2(dx);
        Deformation {
            stretch_m: (2.0 * l0 * dux + dux * dux + duy * duy) / (l + l0),
            theta1_rad: u[2] - phi,
            theta2_rad: u[5] - phi,
            chord_m: l,
            inv_chord_per_m: 1.0 / l,
            cos_phi: dx / l,
            sin_phi: duy / l,
        }
    }

    /// Forces and moments the element exerts on its two particles (§2.5 steps 3–4), in the
    /// element DOF order: on p (F_x, F_y, −M₁), on q (−F_x, −F_y, −M₂); see
    /// [`end_forces`](Self::end_forces).
    #[inline(always)]
    pub fn particle_forces(&self, u: &[f64; 6]) -> [f64; 6] {
        let f = self.end_forces(&self.deformation(u));
        [f.fx_n, f.fy_n, -f.m1_n_m, -f.fx_n, -f.fy_n, -f.m2_n_m]
    }

    /// End forces of deformation `d` (§2.5 steps 3–4): N = EAΔe/l₀, M₁ = (EI/l₀)(4θ₁ + 2θ₂),
    /// M₂ = (EI/l₀)(2θ₁ + 4θ₂), V = (M₁ + M₂)/l, F_x = Nc + Vs, F_y = Ns − Vc.
    #[inline(always)]
    pub fn end_forces(&self, d: &Deformation) -> EndForces {
        let k = self.ei_n_m2 / self.length_m;
        let n = self.ea_n * d.stretch_m / self.length_m;
        let m1 = k * (4.0 * d.theta1_rad + 2.0 * d.theta2_rad);
        let m2 = k * (2.0 * d.theta1_rad + 4.0 * d.theta2_rad);
        let v = (m1 + m2) * d.inv_chord_per_m;
        EndForces {
            fx_n: n * d.cos_phi + v * d.sin_phi,
            fy_n: n * d.sin_phi - v * d.cos_phi,
            m1_n_m: m1,
            m2_n_m: m2,
        }
    }

    /// Strain energy EAΔe²/(2l₀) + (2EI/l₀)(θ₁² + θ₁θ₂ + θ₂²) [J] (§2.7 energy check).
    pub fn strain_energy_j(&self, u: &[f64; 6]) -> f64 {
        let d = self.deformation(u);
        let (t1, t2) = (d.theta1_rad, d.theta2_rad);
        self.ea_n * d.stretch_m * d.stretch_m / (2.0 * self.length_m)
            + 2.0 * self.ei_n_m2 / self.length_m * (t1 * t1 + t1 * t2 + t2 * t2)
    }

    /// Standard 6×6 Euler–Bernoulli frame stiffness k_e (row-major) in the element DOF order;
    /// for small displacements the particle forces equal −k_e·u.
    pub fn linear_stiffness(&self) -> [[f64; 6]; 6] {
        let l = self.length_m;
        let a = self.ea_n / l;
        let b = 12.0 * self.ei_n_m2 / (l * l * l);
        let c = 6.0 * self.ei_n_m2 / (l * l);
        let d = 4.0 * self.ei_n_m2 / l;
        let e = 2.0 * self.ei_n_m2 / l;
        [
            [a, 0.0, 0.0, -a, 0.0, 0.0],
            [0.0, b, c, 0.0, -b, c],
            [0.0, c, d, 0.0, -c, e],
            [-a, 0.0, 0.0, a, 0.0, 0.0],
            [0.0, -b, -c, 0.0, b, -c],
            [0.0, c, e, 0.0, -c, d],
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn section() -> Section {
        Section {
            ea_n: 6.348e10,
            ei_n_m2: 3.15e10,
            length_m: 1.0,
        }
    }

    #[test]
    fn rigid_rotation_gives_zero_force() {
        let s = section();
        let phi: f64 = 0.3;
        // Particle q rotated rigidly about p by φ; both particles rotated by φ.
        let u = [
            0.0,
            0.0,
            phi,
            s.length_m * (phi.cos() - 1.0),
            s.length_m * phi.sin(),
            phi,
        ];
        let f = s.particle_forces(&u);
        // Residual scale: round-off of EA·Δe/l₀ with Δe ~ ε·l₀.
        let scale = s.ea_n * f64::EPSILON * 10.0;
        for fi in f {
            assert!(fi.abs() < scale, "{f:?}");
        }
    }

    #[test]
    fn small_displacement_forces_equal_minus_k_u() {
        let s = section();
        let k = s.linear_stiffness();
        let u = [1.0e-7, -2.0e-7, 3.0e-7, -0.5e-7, 1.5e-7, -1.0e-7];
        let f = s.particle_forces(&u);
        let max_row = (0..6)
            .map(|i| (0..6).map(|j| (k[i][j] * u[j]).abs()).sum::<f64>())
            .fold(0.0, f64::max);
        for i in 0..6 {
            let lin: f64 = -(0..6).map(|j| k[i][j] * u[j]).sum::<f64>();
            // Geometric terms (V sin φ, N(cos φ − 1), …) are O(|φ|) times the largest force,
            // |φ| ≈ |Δu_y|/l₀ = 3.5e-7 here; bound 3|φ|·max_i Σ_j |k_ij u_j|.
            let scale = 3.0 * 3.5e-7 * max_row;
            assert!((f[i] - lin).abs() <= scale, "dof {i}: {} vs {}", f[i], lin);
        }
    }

    #[test]
    fn forces_are_minus_gradient_of_strain_energy() {
        let s = section();
        let u = [2.0e-4, -3.0e-3, 4.0e-3, -1.0e-4, 1.0e-3, -2.0e-3];
        let f = s.particle_forces(&u);
        for i in 0..6 {
            let h = 1e-9;
            let (mut up, mut um) = (u, u);
            up[i] += h;
            um[i] -= h;
            let grad = (s.strain_energy_j(&up) - s.strain_energy_j(&um)) / (2.0 * h);
            // Central-difference error O(h²) plus round-off ~ E·ε/h; the energy is ~1e5 J.
            let tol = 1e-5 * f[i].abs().max(1e3);
            assert!((f[i] + grad).abs() < tol, "dof {i}: {} vs {}", f[i], -grad);
        }
    }

    #[test]
    fn fast_deformation_matches_exact_formulas() {
        let s = section();
        let cases = [
            [1e-9, -2e-7, 3e-4, 4e-9, 1.3e-5, -2e-4],
            [0.0, 0.0, 0.0, -3e-6, -4e-3, 1e-3],
            [2e-5, 1e-3, 0.0, -2e-5, -8e-3, 0.0],
            [0.0, 0.0, 0.0, 1e-12, 1e-12, 0.0],
        ];
        for u in cases {
            let (f, e) = (s.deformation(&u), s.deformation_exact(&u));
            let close = |a: f64, b: f64, scale: f64| (a - b).abs() <= 8.0 * f64::EPSILON * scale;
            assert!(
                close(f.stretch_m, e.stretch_m, e.stretch_m.abs().max(1e-30)),
                "{f:?} {e:?}"
            );
            assert!(close(
                f.theta1_rad,
                e.theta1_rad,
                u[2].abs() + e.sin_phi.abs()
            ));
            assert!(close(
                f.theta2_rad,
                e.theta2_rad,
                u[5].abs() + e.sin_phi.abs()
            ));
            assert!(close(f.chord_m, e.chord_m, 1.0) && close(f.cos_phi, e.cos_phi, 1.0));
            assert!(close(f.sin_phi, e.sin_phi, e.sin_phi.abs()));
        }
    }
}
