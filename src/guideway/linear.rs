//! The linearised lumped particle model of one span: masses, stiffness, bare modes and
//! static solves (model-vfife.md §2.3, §5; the critical time step of §2.9 is in `span_eigen`).
//!
//! DOFs of particle p are (u_x, u_y, β) at indices 3p, 3p+1, 3p+2. The supports (pin: u_x = u_y
//! = 0 at particle 0, roller: u_y = 0 at particle N_e) are removed from the free DOF set.

use nalgebra::{DMatrix, DVector};

use super::element::Section;
use super::hermite;
use super::params::{GuidewayParams, RotaryInertia};
use crate::error::{Error, Result};

/// Lumped particle masses of one span (§2.3).
#[derive(Debug, Clone, PartialEq)]
pub struct ParticleMasses {
    /// Translational mass M_p of each particle [kg] (used for u_x and u_y).
    pub mass_kg: Vec<f64>,
    /// Rotational inertia J_p of each particle [kg·m²].
    pub inertia_kg_m2: Vec<f64>,
}

/// Lumped masses: M_p = m l_e (interior), m l_e/2 (span end); J_p by the chosen rule times the
/// inertia scale (§2.3).
pub fn particle_masses(p: &GuidewayParams) -> ParticleMasses {
    let n_e = p.elements_per_span();
    let le = p.element_length_m;
    let half = p.mass_per_length_kg_m * le / 2.0;
    let mut mass_kg = vec![2.0 * half; n_e + 1];
    mass_kg[0] = half;
    mass_kg[n_e] = half;
    let r2 = match p.rotary_inertia {
        RotaryInertia::LumpedRod => le * le / 12.0,
        RotaryInertia::Section => p.ei_n_m2 / p.ea_n,
    };
    let inertia_kg_m2 = mass_kg
        .iter()
        .map(|m| m * r2 * p.rotary_inertia_scale)
        .collect();
    ParticleMasses {
        mass_kg,
        inertia_kg_m2,
    }
}

/// Element section of the mesh.
pub fn section(p: &GuidewayParams) -> Section {
    Section {
        ea_n: p.ea_n,
        ei_n_m2: p.ei_n_m2,
        length_m: p.element_length_m,
    }
}

/// Kind of a bare-span mode, by the larger share of modal kinetic energy (analysis.md §16).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BareModeKind {
    /// Share in u_y and β larger.
    Bending,
    /// Share in u_x larger.
    Axial,
}

impl BareModeKind {
    /// Name used in output files.
    pub fn as_str(self) -> &'static str {
        match self {
            BareModeKind::Bending => "bending",
            BareModeKind::Axial => "axial",
        }
    }
}

/// One natural mode of the discretised bare span.
#[derive(Debug, Clone, PartialEq)]
pub struct BareMode {
    /// Natural frequency [Hz].
    pub frequency_hz: f64,
    /// Bending or axial.
    pub kind: BareModeKind,
    /// Mode shape over all 3(N_e+1) DOFs (supports zero), mass-normalised.
    pub shape: Vec<f64>,
}

/// Linear model of one span with the supports removed.
#[derive(Debug, Clone)]
pub struct SpanModel {
    /// Indices (into the 3(N_e+1) particle DOFs) of the free DOFs.
    pub free: Vec<usize>,
    /// Diagonal mass of the free DOFs.
    pub mass: DVector<f64>,
    /// Stiffness of the free DOFs.
    pub stiffness: DMatrix<f64>,
    n_dof: usize,
    element_length_m: f64,
    n_e: usize,
}

impl SpanModel {
    /// Assembles M (lumped) and K (element k_e of §2.5 summed) for one span.
    pub fn new(p: &GuidewayParams) -> Result<Self> {
        p.validate()?;
        let n_e = p.elements_per_span();
        let n_dof = 3 * (n_e + 1);
        // K of all DOFs, K and M^-1/2 K M^-1/2 of the free ones, the eigenvectors: dense
        crate::limits::check_memory(
            "guideway.element_length_m",
            p.element_length_m,
            4.0 * 8.0 * (n_dof as f64).powi(2),
            &format!(
                "4 dense {n_dof}×{n_dof} matrices for the bare modes of a span of {n_e} elements"
            ),
        )?;
        let sec = section(p);
        let ke = sec.linear_stiffness();
        let mut k_full = DMatrix::<f64>::zeros(n_dof, n_dof);
        for e in 0..n_e {
            for a in 0..6 {
                for b in 0..6 {
                    k_full[(3 * e + a, 3 * e + b)] += ke[a][b];
                }
            }
        }
        let masses = particle_masses(p);
        let constrained = [0, 1, 3 * n_e + 1];
        let free: Vec<usize> = (0..n_dof).filter(|i| !constrained.contains(i)).collect();
        let mass = DVector::from_iterator(
            free.len(),
            free.iter().map(|&i| {
                if i % 3 == 2 {
                    masses.inertia_kg_m2[i / 3]
                } else {
                    masses.mass_kg[i / 3]
                }
            }),
        );
        let stiffness = DMatrix::from_fn(free.len(), free.len(), |r, c| k_full[(free[r], free[c])]);
        Ok(Self {
            free,
            mass,
            stiffness,
            n_dof,
            element_length_m: p.element_length_m,
            n_e,
        })
    }

    /// All natural modes, ascending: eigen-solve of M^{-1/2} K M^{-1/2}.
    pub fn bare_modes(&self) -> Result<Vec<BareMode>> {
        let n = self.free.len();
        let s: Vec<f64> = self.mass.iter().map(|m| 1.0 / m.sqrt()).collect();
        let a = DMatrix::from_fn(n, n, |r, c| s[r] * self.stiffness[(r, c)] * s[c]);
        let eig = a.symmetric_eigen();
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&i, &j| eig.eigenvalues[i].total_cmp(&eig.eigenvalues[j]));
        let mut modes = Vec::with_capacity(n);
        for i in order {
            let lam = eig.eigenvalues[i];
            if !(lam.is_finite() && lam > 0.0) {
                return Err(Error::Numerical(format!(
                    "span stiffness matrix has a non-positive eigenvalue {lam:e}"
                )));
            }
            let mut shape = vec![0.0; self.n_dof];
            let (mut axial, mut bending) = (0.0, 0.0);
            for (r, &dof) in self.free.iter().enumerate() {
                let phi = eig.eigenvectors[(r, i)] * s[r];
                shape[dof] = phi;
                let ke = self.mass[r] * phi * phi;
                if dof % 3 == 0 {
                    axial += ke;
                } else {
                    bending += ke;
                }
            }
            modes.push(BareMode {
                frequency_hz: lam.sqrt() / (2.0 * std::f64::consts::PI),
                kind: if axial > bending {
                    BareModeKind::Axial
                } else {
                    BareModeKind::Bending
                },
                shape,
            });
        }
        Ok(modes)
    }

    /// Static displacement of all 3(N_e+1) DOFs under vertical point forces `(x_local_m, P_y_N)`
    /// (upward positive) applied as consistent nodal loads (§2.10); K u = f.
    pub fn static_displacement(&self, loads: &[(f64, f64)]) -> Result<Vec<f64>> {
        let le = self.element_length_m;
        let mut f_full = vec![0.0; self.n_dof];
        for &(x, py) in loads {
            let span = le * self.n_e as f64;
            if !(0.0..=span).contains(&x) {
                return Err(Error::invalid(
                    "load position x_local_m",
                    x,
                    format!("must lie on the span [0, {span}] m"),
                ));
            }
            let e = ((x / le).floor() as usize).min(self.n_e - 1);
            let xi = x / le - e as f64;
            let n = hermite::shape(xi, le);
            f_full[3 * e + 1] += n[0] * py;
            f_full[3 * e + 2] += n[1] * py;
            f_full[3 * e + 4] += n[2] * py;
            f_full[3 * e + 5] += n[3] * py;
        }
        let f = DVector::from_iterator(self.free.len(), self.free.iter().map(|&i| f_full[i]));
        let chol =
            self.stiffness.clone().cholesky().ok_or_else(|| {
                Error::Numerical("span stiffness is not positive definite".into())
            })?;
        let u = chol.solve(&f);
        let mut out = vec![0.0; self.n_dof];
        for (r, &i) in self.free.iter().enumerate() {
            out[i] = u[r];
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bending(modes: &[BareMode]) -> Vec<f64> {
        modes
            .iter()
            .filter(|m| m.kind == BareModeKind::Bending)
            .map(|m| m.frequency_hz)
            .collect()
    }

    /// Done-means: the first three bending frequencies of the discretised span (l_e = 0.5 m)
    /// lie within 0.3 % of (n²π/2L²)√(EI/m). Spec §5 also gives the discretised values.
    #[test]
    fn bare_frequencies_match_closed_form() {
        let p = GuidewayParams::paper002(0.5);
        let f = bending(&SpanModel::new(&p).unwrap().bare_modes().unwrap());
        for j in 1..=3 {
            let exact = p.omega_bare_rad_s(j) / (2.0 * std::f64::consts::PI);
            let err = (f[j - 1] - exact).abs() / exact;
            eprintln!(
                "bare f{j}: {} Hz vs {exact} Hz, rel. error {err:.2e}",
                f[j - 1]
            );
            assert!(
                err < 3e-3,
                "mode {j}: {} Hz vs {exact} Hz ({err:e})",
                f[j - 1]
            );
        }
        // Spec §5 table: 7.135, 28.53, 64.12 Hz at 0.5 m (printed to 4 digits).
        for (got, want) in f.iter().zip([7.135, 28.53, 64.12]) {
            assert!((got - want).abs() < 0.006, "{got} vs {want}");
        }
    }

    #[test]
    fn discretised_frequencies_at_one_metre_match_spec_table() {
        let p = GuidewayParams::paper002(1.0);
        let modes = SpanModel::new(&p).unwrap().bare_modes().unwrap();
        let f = bending(&modes);
        for (got, want) in f.iter().zip([7.131, 28.46, 63.82]) {
            assert!((got - want).abs() < 0.006, "{got} vs {want}");
        }
        // First axial mode of the pin–roller (fixed–free) rod: c/(4L) = 38.7 Hz.
        let axial = modes
            .iter()
            .find(|m| m.kind == BareModeKind::Axial)
            .unwrap();
        assert!(
            (axial.frequency_hz - 38.7).abs() < 0.06,
            "{}",
            axial.frequency_hz
        );
    }

    /// Static mid-span deflection under a central point load equals −PL³/(48EI) exactly
    /// (Hermite elements are nodally exact for point loads).
    #[test]
    fn static_point_load_is_exact() {
        let p = GuidewayParams::paper002(1.0);
        let m = SpanModel::new(&p).unwrap();
        let load = 211_405.5;
        let u = m.static_displacement(&[(12.0, -load)]).unwrap();
        let want = -load * 24f64.powi(3) / (48.0 * p.ei_n_m2);
        assert!((u[3 * 12 + 1] - want).abs() < 1e-9 * want.abs());
    }
}
