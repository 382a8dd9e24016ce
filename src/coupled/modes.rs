//! Modes of the coupled linearised system with the car frozen at a position (model-vfife.md §5).
//!
//! The span containing the car centre is represented by J sine modes φ_j = sin(jπx_l/L) (modal
//! mass M_j = mL/2, stiffness M_jω_j², damping a₀M_j); the car by its 2 + 2n DOFs. Each air
//! spring adds k_c aaᵀ, c_c aaᵀ with δ = a·u; each magnet adds k_m bbᵀ, c_m bbᵀ with
//! b·u = w(x_i) − z_m,i (beam part zero for a magnet off that span: rigid ground). The
//! first-order system A = [[0, I], [−M⁻¹K, −M⁻¹C]] is solved for its complex eigenvalues λ, in
//! the undamped modal coordinates of the symmetric-definite pair (K, M) so that no solver can
//! loop ([`FirstOrder`]); eigenvectors by inverse iteration. f = |λ|/2π, ζ = −Re λ/|λ|; overdamped (real) eigenvalues
//! are not listed.

use nalgebra::{Complex, DMatrix, DVector};

use crate::error::{Error, Result};
use crate::guideway::GuidewayParams;
use crate::vehicle::MaglevCarParams;

/// Beam or vehicle mode, by the larger share of modal kinetic energy.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FrozenModeKind {
    /// Beam modal coordinates dominate.
    Beam,
    /// Car DOFs dominate.
    Vehicle,
}

impl FrozenModeKind {
    /// Name used in output files.
    pub fn as_str(self) -> &'static str {
        match self {
            FrozenModeKind::Beam => "beam",
            FrozenModeKind::Vehicle => "vehicle",
        }
    }
}

/// One oscillatory mode of the frozen system.
#[derive(Debug, Clone, PartialEq)]
pub struct FrozenMode {
    /// Undamped natural frequency |λ|/2π [Hz].
    pub frequency_hz: f64,
    /// Damping ratio −Re λ/|λ|.
    pub damping_ratio: f64,
    /// Beam or vehicle.
    pub kind: FrozenModeKind,
    /// Kinetic-energy share of beam mode 1.
    pub beam_mode1_share: f64,
}

/// The oscillatory modes, ascending in frequency.
#[derive(Debug, Clone, PartialEq)]
pub struct FrozenModes {
    /// Span (1-based) containing the car centre, the one represented by modes.
    pub span: usize,
    /// Car-centre position [m].
    pub car_position_m: f64,
    /// Modes, ascending frequency.
    pub modes: Vec<FrozenMode>,
}

impl FrozenModes {
    /// The loaded first frequency: the mode with the largest kinetic-energy share in beam mode 1.
    pub fn loaded_first(&self) -> Option<&FrozenMode> {
        self.modes
            .iter()
            .max_by(|a, b| a.beam_mode1_share.total_cmp(&b.beam_mode1_share))
    }
}

/// Builds and solves the frozen system with the car centre at `car_position_m` and `beam_modes`
/// sine modes (spec: 8).
pub fn frozen_car_modes(
    gp: &GuidewayParams,
    car: &MaglevCarParams,
    car_position_m: f64,
    beam_modes: usize,
) -> Result<FrozenModes> {
    gp.validate()?;
    car.validate()?;
    let total = gp.spans as f64 * gp.span_length_m;
    if !(car_position_m.is_finite() && (0.0..total).contains(&car_position_m)) {
        return Err(Error::invalid(
            "--car-position-m",
            car_position_m,
            format!("the car centre must lie on the guideway, in [0, {total}) m"),
        ));
    }
    if beam_modes == 0 {
        return Err(Error::invalid("beam modes", beam_modes, "must be ≥ 1"));
    }
    let span = ((car_position_m / gp.span_length_m).floor() as usize).min(gp.spans - 1);
    let span_start = span as f64 * gp.span_length_m;
    let nb = beam_modes;
    let nv = 2 + 2 * car.bogies;
    let n = nb + nv;
    let mut mass = vec![0.0; n];
    let mut k = DMatrix::<f64>::zeros(n, n);
    let mut c = DMatrix::<f64>::zeros(n, n);
    let modal_mass = gp.mass_per_length_kg_m * gp.span_length_m / 2.0;
    for j in 0..nb {
        let w = gp.omega_bare_rad_s(j + 1);
        mass[j] = modal_mass;
        k[(j, j)] = modal_mass * w * w;
        c[(j, j)] = gp.a0_per_s() * modal_mass;
    }
    mass[nb] = car.carriage_mass_kg;
    mass[nb + 1] = car.carriage_pitch_inertia_kg_m2;
    for i in 0..car.bogies {
        mass[nb + 2 + 2 * i] = car.bogie_mass_kg;
        mass[nb + 3 + 2 * i] = car.bogie_pitch_inertia_kg_m2;
    }
    let mut add = |vec: &[f64], kk: f64, cc: f64| {
        for r in 0..n {
            for s in 0..n {
                k[(r, s)] += kk * vec[r] * vec[s];
                c[(r, s)] += cc * vec[r] * vec[s];
            }
        }
    };
    let f_s = car.static_magnet_force_n();
    let (km, cm) = car
        .magnet
        .linearised(car.magnet.equilibrium_gap_m(f_s)?, f_s);
    let bogie_s = car.bogie_offsets_m();
    let d = car.magnet_offsets_in_bogie_m();
    let a = car.air_spring_offset_m;
    let mut v = vec![0.0; n];
    for (i, sb) in bogie_s.iter().enumerate() {
        let (zb, tb) = (nb + 2 + 2 * i, nb + 3 + 2 * i);
        for r in [a, -a] {
            v.fill(0.0);
            v[zb] = 1.0;
            v[tb] = r;
            v[nb] = -1.0;
            v[nb + 1] = -(sb + r);
            add(
                &v,
                car.air_spring_stiffness_n_m,
                car.air_spring_damping_n_s_m,
            );
        }
        for dj in d {
            v.fill(0.0);
            let xl = car_position_m + sb + dj - span_start;
            if (0.0..gp.span_length_m).contains(&xl) {
                for (j, vj) in v.iter_mut().take(nb).enumerate() {
                    *vj = ((j + 1) as f64 * std::f64::consts::PI * xl / gp.span_length_m).sin();
                }
            }
            v[zb] = -1.0;
            v[tb] = -dj;
            add(&v, km, cm);
        }
    }
    let solved = FirstOrder::solve(&mass, &k, &c)?;
    let mut modes = Vec::new();
    for lam in solved.lambdas.iter() {
        let mag = lam.norm();
        if !(lam.re.is_finite() && lam.im.is_finite()) {
            return Err(Error::Numerical(
                "frozen-system eigenvalue is not finite".into(),
            ));
        }
        if lam.im <= 1e-9 * mag {
            continue;
        }
        let ke = solved.kinetic_energy(*lam)?;
        let total: f64 = ke.iter().sum();
        let beam: f64 = ke[..nb].iter().sum();
        modes.push(FrozenMode {
            frequency_hz: mag / (2.0 * std::f64::consts::PI),
            damping_ratio: -lam.re / mag,
            kind: if beam > total - beam {
                FrozenModeKind::Beam
            } else {
                FrozenModeKind::Vehicle
            },
            beam_mode1_share: ke[0] / total,
        });
    }
    modes.sort_by(|a, b| a.frequency_hz.total_cmp(&b.frequency_hz));
    Ok(FrozenModes {
        span: span + 1,
        car_position_m,
        modes,
    })
}

/// Iteration cap of the symmetric eigen-solver per matrix dimension (it converges in a few
/// sweeps per eigenvalue; the cap only turns a stall into an error).
const ITERATIONS_PER_DIM: usize = 200;

/// The first-order system M ü + C u̇ + K u = 0 (M diagonal > 0, K and C symmetric), solved so
/// that nothing can loop.
///
/// 1. Symmetric-definite step: K̃ = M^{-1/2} K M^{-1/2} = Φ Ω² Φᵀ (symmetric eigen, always
///    converges; K̃ must be positive definite).
/// 2. In the undamped modal coordinates z = (Ω q, q̇) with x = M^{1/2}u = Φ q the system is
///    ż = [[0, Ω], [−Ω, −C̃]] z, C̃ = Φᵀ M^{-1/2} C M^{-1/2} Φ: a similarity transform of
///    [[0, I], [−M⁻¹K, −M⁻¹C]] with the same eigenvalues, balanced by construction (entries of
///    the size of Ω), solved by [`crate::numerics::eigen::complex_eigenvalues`] (bounded).
/// 3. Eigenvectors by inverse iteration on that matrix; the kinetic energy of DOF r is |x_r|².
struct FirstOrder {
    /// [[0, Ω], [−Ω, −C̃]] as a complex matrix (for inverse iteration).
    system: DMatrix<Complex<f64>>,
    /// Undamped modal matrix Φ (orthonormal columns).
    phi: DMatrix<f64>,
    /// Undamped natural frequencies ω_j [rad/s].
    omega: DVector<f64>,
    /// Eigenvalues of the damped system.
    lambdas: Vec<Complex<f64>>,
}

impl FirstOrder {
    fn solve(mass: &[f64], k: &DMatrix<f64>, c: &DMatrix<f64>) -> Result<Self> {
        let n = mass.len();
        let s: Vec<f64> = mass.iter().map(|m| 1.0 / m.sqrt()).collect();
        let scaled = |a: &DMatrix<f64>| DMatrix::from_fn(n, n, |r, q| s[r] * a[(r, q)] * s[q]);
        let k_s = scaled(k);
        let eig = nalgebra::SymmetricEigen::try_new(k_s, f64::EPSILON, ITERATIONS_PER_DIM * n)
            .ok_or_else(|| {
                Error::Numerical(format!(
                    "frozen-car stiffness eigenproblem ({n} DOFs) did not converge"
                ))
            })?;
        if let Some(w2) = eig
            .eigenvalues
            .iter()
            .find(|w2| !(w2.is_finite() && **w2 > 0.0))
        {
            return Err(Error::Numerical(format!(
                "frozen-car stiffness matrix is not positive definite (eigenvalue {w2:e})"
            )));
        }
        let omega = eig.eigenvalues.map(f64::sqrt);
        let phi = eig.eigenvectors;
        let c_modal = phi.transpose() * scaled(c) * &phi;
        let mut a = DMatrix::<f64>::zeros(2 * n, 2 * n);
        for j in 0..n {
            a[(j, n + j)] = omega[j];
            a[(n + j, j)] = -omega[j];
            for l in 0..n {
                a[(n + j, n + l)] = -c_modal[(j, l)];
            }
        }
        let lambdas = crate::numerics::eigen::complex_eigenvalues(&a, "frozen-car modes")?;
        Ok(Self {
            system: a.map(|x| Complex::new(x, 0.0)),
            phi,
            omega,
            lambdas,
        })
    }

    /// Kinetic energy m_r|u_r|² = |x_r|² of every DOF in the mode of eigenvalue `lam`.
    fn kinetic_energy(&self, lam: Complex<f64>) -> Result<Vec<f64>> {
        let n = self.omega.len();
        let z = eigenvector(&self.system, lam)?;
        let q: Vec<Complex<f64>> = (0..n).map(|j| z[j] / self.omega[j]).collect();
        Ok((0..n)
            .map(|r| {
                (0..n)
                    .map(|j| q[j] * self.phi[(r, j)])
                    .sum::<Complex<f64>>()
                    .norm_sqr()
            })
            .collect())
    }
}

/// Eigenvector of `a` for eigenvalue `lam` by three steps of inverse iteration with the shift
/// λ(1 + 1e-10(1 + i)) (keeps the shifted matrix invertible).
fn eigenvector(a: &DMatrix<Complex<f64>>, lam: Complex<f64>) -> Result<DVector<Complex<f64>>> {
    let n = a.nrows();
    let mu = lam * Complex::new(1.0 + 1e-10, 1e-10);
    let shifted = a - DMatrix::<Complex<f64>>::identity(n, n) * mu;
    let lu = shifted.lu();
    let mut x = DVector::from_element(n, Complex::new(1.0, 0.3));
    for _ in 0..3 {
        x = lu
            .solve(&x)
            .ok_or_else(|| Error::Numerical("frozen-system inverse iteration failed".into()))?;
        let norm = x.norm();
        x /= Complex::new(norm, 0.0);
    }
    Ok(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Spec §5: frozen loaded first frequency with the car centred on span 3 ≈ 6.67 Hz
    /// (ζ ≈ 0.049); done-means tolerance 1 %.
    #[test]
    fn loaded_first_frequency_car_centred() {
        let gp = GuidewayParams::paper002(1.0);
        let m = frozen_car_modes(&gp, &MaglevCarParams::paper002(), 60.0, 8).unwrap();
        assert_eq!(m.span, 3);
        let f1 = m.loaded_first().unwrap();
        eprintln!("frozen loaded f1 (car centred): {f1:?}");
        assert_eq!(f1.kind, FrozenModeKind::Beam);
        assert!((f1.frequency_hz - 6.67).abs() < 0.01 * 6.67, "{f1:?}");
        assert!((f1.damping_ratio - 0.049).abs() < 0.0015, "{f1:?}");
    }

    /// Spec §5: car centre over a support ≈ 7.04 Hz; with the car far away the bare f₁ returns.
    #[test]
    fn loaded_first_frequency_other_positions() {
        let gp = GuidewayParams::paper002(1.0);
        let car = MaglevCarParams::paper002();
        let f = frozen_car_modes(&gp, &car, 72.0, 8).unwrap();
        let f1 = f.loaded_first().unwrap().frequency_hz;
        eprintln!("frozen loaded f1 (car over support): {f1} Hz");
        assert!((f1 - 7.04).abs() < 0.01 * 7.04, "{f1}");
        // Vehicle modes present: carriage bounce on the air springs near 1.97 Hz.
        assert!(
            f.modes
                .iter()
                .any(|m| m.kind == FrozenModeKind::Vehicle && (m.frequency_hz - 1.97).abs() < 0.1)
        );
    }
}
