//! The paper-002 maglev car: carriage + n bogies (12 DOFs for n = 5), 2 air springs per bogie,
//! 4 PD-controlled magnet points per bogie (model-vfife.md §3).
//!
//! DOFs y = (z_c, θ_c, z_b1, θ_b1, …, z_bn, θ_bn), upward / nose-up positive, from the static
//! equilibrium on rigid ground. Equations (§3.4):
//!
//! m_c z̈_c = −m_c g + Σf_n,  J_c θ̈_c = Σ s_n f_n,
//! m_b z̈_bi = −m_b g − Σ_{n∈i} f_n + Σ_j F_ij,  J_b θ̈_bi = −Σ_{n∈i} r_n f_n + Σ_j d_j F_ij,
//!
//! with f_n = f₀ + k_c δ_n + c_c δ̇_n, δ_n = (z_b + r_nθ_b) − (z_c + s_nθ_c), f₀ = m_c g/(2n), and
//! the magnet forces of §3.5 at gaps h_ij = h_eq + w + r − (z_bi + d_jθ_bi). Integrated by the
//! undamped central difference y_{n+1} = 2y_n − y_{n−1} + Δt²Q_n/M; δ̇ and ḣ are backward
//! differences (§3.6).

use super::magnet::{MagnetLaw, MagnetOutput, MagnetParams, PdMagnet, TangentMagnet};
use super::{BodyForces, ChannelSpec, Event, EventLog, Rail, Vehicle};
use crate::error::{Error, Result};
use crate::numerics::simd::{Simd, multiversioned};
use crate::units::unit;

/// Car parameters (defaults: model-vfife.md §3.2–3.3).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct MaglevCarParams {
    /// Carriage mass m_c [kg].
    pub carriage_mass_kg: f64,
    /// Carriage pitch inertia J_c [kg·m²].
    pub carriage_pitch_inertia_kg_m2: f64,
    /// Bogie mass m_b [kg].
    pub bogie_mass_kg: f64,
    /// Bogie pitch inertia J_b [kg·m²].
    pub bogie_pitch_inertia_kg_m2: f64,
    /// Number of bogies n.
    pub bogies: usize,
    /// Bogie pitch (centre spacing) [m]; centres symmetric about the carriage CG.
    pub bogie_spacing_m: f64,
    /// Air-spring offset a from the bogie centre (springs at ±a) [m].
    pub air_spring_offset_m: f64,
    /// Air-spring stiffness k_c [N/m] (each).
    pub air_spring_stiffness_n_m: f64,
    /// Air-spring damping c_c [N·s/m] (each).
    pub air_spring_damping_n_s_m: f64,
    /// Magnet lever arm l_b: magnet points at ±l_b, ±l_b/2 from the bogie centre [m].
    pub magnet_lever_arm_m: f64,
    /// Controller (K_e may be left to the default via [`MaglevCarParams::paper002`]).
    pub magnet: MagnetParams,
    /// Gravity g [m/s²].
    pub gravity_m_s2: f64,
}

impl MaglevCarParams {
    /// The paper-002 car with its default controller.
    pub fn paper002() -> Self {
        let (m_c, m_b, n, g) = (1.04e4, 2.23e3, 5usize, 9.81);
        let f_s = (m_c + n as f64 * m_b) * g / (4 * n) as f64;
        Self {
            carriage_mass_kg: m_c,
            carriage_pitch_inertia_kg_m2: 3.85e5,
            bogie_mass_kg: m_b,
            bogie_pitch_inertia_kg_m2: 1.15e3,
            bogies: n,
            bogie_spacing_m: 3.15,
            air_spring_offset_m: 1.15,
            air_spring_stiffness_n_m: 1.6e5,
            air_spring_damping_n_s_m: 1.0e4,
            magnet_lever_arm_m: 0.575,
            magnet: MagnetParams::paper002(f_s),
            gravity_m_s2: g,
        }
    }

    /// Static load per magnet point F_s = (m_c + n m_b) g / (4n) [N].
    pub fn static_magnet_force_n(&self) -> f64 {
        (self.carriage_mass_kg + self.bogies as f64 * self.bogie_mass_kg) * self.gravity_m_s2
            / (4 * self.bogies) as f64
    }

    /// Bogie centre offsets s_b,i, front first: ((n−1)/2 − i)·spacing.
    pub fn bogie_offsets_m(&self) -> Vec<f64> {
        let c = (self.bogies as f64 - 1.0) / 2.0;
        (0..self.bogies)
            .map(|i| (c - i as f64) * self.bogie_spacing_m)
            .collect()
    }

    /// Offsets of the carriage floor points over the front and rear secondary suspension (the
    /// outermost air springs, s_b,1 + a and s_b,n − a), the comfort points of analysis.md §12.1.
    pub fn comfort_point_offsets_m(&self) -> [f64; 2] {
        let s = self.bogie_offsets_m();
        [
            s[0] + self.air_spring_offset_m,
            s[s.len() - 1] - self.air_spring_offset_m,
        ]
    }

    /// Magnet offsets d_j from the bogie centre in travel order (front first):
    /// +l_b, +l_b/2, −l_b/2, −l_b (magnet n = 4(i−1) + (5 − j), §3.6).
    pub fn magnet_offsets_in_bogie_m(&self) -> [f64; 4] {
        let l = self.magnet_lever_arm_m;
        [l, 0.5 * l, -0.5 * l, -l]
    }

    /// Offsets of all magnet points from the carriage CG, in travel order.
    pub fn magnet_offsets_m(&self) -> Vec<f64> {
        let d = self.magnet_offsets_in_bogie_m();
        self.bogie_offsets_m()
            .iter()
            .flat_map(|sb| d.iter().map(move |dj| sb + dj))
            .collect()
    }

    /// Checks every field (errors name `vehicle.<field>` and the allowed range); the inputs
    /// before what is derived from them (ke from the masses, gap and current). Upper bounds are
    /// far beyond any built vehicle; they keep the matrices finite.
    pub fn validate(&self) -> Result<()> {
        if self.bogies == 0 || self.bogies > 100 {
            return Err(Error::invalid(
                "vehicle.bogies",
                self.bogies,
                "must be in 1..=100",
            ));
        }
        let check = |name: &str, v: f64, unit: &str, max: f64| {
            crate::error::check_positive_at_most(format!("vehicle.{name}"), v, max, unit)
        };
        check("carriage_mass_kg", self.carriage_mass_kg, "kg", 1e6)?;
        check(
            "carriage_pitch_inertia_kg_m2",
            self.carriage_pitch_inertia_kg_m2,
            "kg*m^2",
            1e9,
        )?;
        check("bogie_mass_kg", self.bogie_mass_kg, "kg", 1e6)?;
        check(
            "bogie_pitch_inertia_kg_m2",
            self.bogie_pitch_inertia_kg_m2,
            "kg*m^2",
            1e9,
        )?;
        check("bogie_spacing_m", self.bogie_spacing_m, "m", 100.0)?;
        check("air_spring_offset_m", self.air_spring_offset_m, "m", 100.0)?;
        check(
            "air_spring_stiffness_n_m",
            self.air_spring_stiffness_n_m,
            "N/m",
            1e10,
        )?;
        check(
            "air_spring_damping_n_s_m",
            self.air_spring_damping_n_s_m,
            "N*s/m",
            1e10,
        )?;
        check("magnet_lever_arm_m", self.magnet_lever_arm_m, "m", 100.0)?;
        check("gravity_m_s2", self.gravity_m_s2, "m/s^2", 100.0)?;
        let m = &self.magnet;
        check("equilibrium_current_a", m.equilibrium_current_a, "A", 1e5)?;
        // the scenario gives the gap in mm
        check("nominal_gap_mm", m.nominal_gap_m * 1e3, "mm", 500.0)?;
        check("ke_n_m2_a2", m.ke_n_m2_a2, "N*m^2/A^2", 1e6)?;
        check("kd_a_s_m", m.kd_a_s_m, "A*s/m", 1e9)?;
        let kp_min = m.equilibrium_current_a / m.nominal_gap_m;
        if !(m.kp_a_m.is_finite() && m.kp_a_m > kp_min && m.kp_a_m <= 1e9) {
            return Err(Error::invalid(
                "vehicle.kp_a_m",
                m.kp_a_m,
                format!(
                    "must exceed I0/h0 = {kp_min:.1} A/m (static levitation stability, §3.5) and \
                     be at most 1e9 A/m"
                ),
            ));
        }
        if let Some(max) = m.max_current_a
            && !(max.is_finite() && max > m.equilibrium_current_a)
        {
            return Err(Error::invalid(
                "vehicle.max_current_a",
                max,
                "must exceed equilibrium_current_a",
            ));
        }
        Ok(())
    }
}

/// The car and its state.
pub struct MaglevCar {
    p: MaglevCarParams,
    /// The magnets' law: PD, or its tangent ([`MaglevCar::linearised`]).
    law: Law,
    bogie_s_m: Vec<f64>,
    magnet_d_m: [f64; 4],
    offsets_m: Vec<f64>,
    mass: Vec<f64>,
    gap_eq_m: f64,
    f_s_n: f64,
    f0_n: f64,
    /// Length of the step that ended at n (the backward differences span it) [s].
    dt_s: f64,
    /// Length of the next step (differs after [`Vehicle::change_time_step`]) [s].
    dt_next_s: f64,
    y: Vec<f64>,
    y_prev: Vec<f64>,
    q: Vec<f64>,
    magnets: MagnetStates,
    body_forces: Option<Box<dyn BodyForces + Send + Sync>>,
    body_buf: Vec<f64>,
    events: EventLog,
    car_accel_m_s2: f64,
    car_pitch_accel_rad_s2: f64,
    /// Offsets of the comfort points over the front and rear secondary suspension [m].
    comfort_s_m: [f64; 2],
    /// Vector instructions the magnet pass runs with.
    simd: Simd,
}

/// The state of every magnet, structure of arrays: entry m is magnet m + 1 in travel order
/// (magnet j of bogie i at m = 4i + j).
#[derive(Debug, Clone)]
struct MagnetStates {
    /// Height z_m = z_b + d_j θ_b of the magnet at step n [m].
    height_m: Vec<f64>,
    /// Gap h at step n [m].
    gap_m: Vec<f64>,
    /// Gap at step n − 1 [m] (NaN before the first step: no rate yet).
    gap_prev_m: Vec<f64>,
    /// Applied current at step n [A].
    current_a: Vec<f64>,
    /// Attraction at step n [N].
    force_n: Vec<f64>,
}

/// What the magnet pass found: every gap open and finite, and whether any current clamped.
#[derive(Debug, Clone, Copy)]
struct MagnetPass {
    gaps_open: bool,
    clamped: bool,
}

/// The backward-difference gap rate ḣ = (h − h_prev)/Δt (§3.5), 0 at the first step (no
/// previous gap: NaN).
#[inline(always)]
fn gap_rate(h: f64, h_prev: f64, inv_dt: f64) -> f64 {
    if h_prev.is_nan() {
        0.0
    } else {
        (h - h_prev) * inv_dt
    }
}

/// The law of a car's magnets.
#[derive(Debug, Clone, Copy)]
enum Law {
    /// The PD-controlled magnet (§3.5).
    Pd(PdMagnet),
    /// Its tangent at the levitation equilibrium (methods.md §2).
    Tangent(TangentMagnet),
}

impl MagnetLaw for Law {
    #[inline(always)]
    fn evaluate(&self, gap_m: f64, gap_rate_m_s: f64) -> MagnetOutput {
        match self {
            Law::Pd(l) => l.evaluate(gap_m, gap_rate_m_s),
            Law::Tangent(l) => l.evaluate(gap_m, gap_rate_m_s),
        }
    }
}

multiversioned! {
    /// [`MagnetStates::update`] with the car's law for a [`Simd`] level (the law chosen outside
    /// the loop over the magnets).
    fn update_magnets(
        mg: &mut MagnetStates,
        law: &Law,
        gap_eq_m: f64,
        inv_dt: f64,
        rail: &Rail,
        force_out: &mut [f64],
    ) -> MagnetPass {
        match law {
            Law::Pd(l) => mg.update(l, gap_eq_m, inv_dt, rail, force_out),
            Law::Tangent(l) => mg.update(l, gap_eq_m, inv_dt, rail, force_out),
        }
    }
}

impl MagnetStates {
    /// Gaps h = h_eq + w + r − z_m, backward-difference rates (0 at the first step) and the
    /// magnet law, for all magnets in one pass without branches on the data (it vectorises);
    /// the attractions also into `force_out`. A gap that is closed or non-finite is only
    /// flagged: [`MaglevCar::gap_error`] names the first.
    #[inline(always)]
    fn update<L: MagnetLaw>(
        &mut self,
        law: &L,
        gap_eq_m: f64,
        inv_dt: f64,
        rail: &Rail,
        force_out: &mut [f64],
    ) -> MagnetPass {
        let n = self.gap_m.len();
        let (w, r, z) = (&rail.w_m[..n], &rail.r_m[..n], &self.height_m[..n]);
        let (gap, gap_prev) = (&mut self.gap_m[..n], &self.gap_prev_m[..n]);
        let (current, force, out) = (
            &mut self.current_a[..n],
            &mut self.force_n[..n],
            &mut force_out[..n],
        );
        let (mut gaps_open, mut clamped) = (true, false);
        for m in 0..n {
            let h = gap_eq_m + w[m] + r[m] - z[m];
            gaps_open &= h.is_finite() & (h > 0.0);
            let o = law.evaluate(h, gap_rate(h, gap_prev[m], inv_dt));
            clamped |= o.clamp.is_some();
            gap[m] = h;
            current[m] = o.current_a;
            force[m] = o.force_n;
            out[m] = o.force_n;
        }
        MagnetPass { gaps_open, clamped }
    }
}

impl std::fmt::Debug for MaglevCar {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MaglevCar")
            .field("params", &self.p)
            .finish_non_exhaustive()
    }
}

impl MaglevCar {
    /// Builds the car (validated) in static equilibrium on rigid ground.
    pub fn new(p: MaglevCarParams) -> Result<Self> {
        p.validate()?;
        let f_s_n = p.static_magnet_force_n();
        let gap_eq_m = p.magnet.equilibrium_gap_m(f_s_n)?;
        let n = p.bogies;
        let mut mass = vec![p.carriage_mass_kg, p.carriage_pitch_inertia_kg_m2];
        for _ in 0..n {
            mass.extend([p.bogie_mass_kg, p.bogie_pitch_inertia_kg_m2]);
        }
        let n_dof = mass.len();
        let n_mag = 4 * n;
        Ok(Self {
            law: Law::Pd(PdMagnet { params: p.magnet }),
            bogie_s_m: p.bogie_offsets_m(),
            magnet_d_m: p.magnet_offsets_in_bogie_m(),
            offsets_m: p.magnet_offsets_m(),
            mass,
            gap_eq_m,
            f_s_n,
            f0_n: p.carriage_mass_kg * p.gravity_m_s2 / (2 * n) as f64,
            dt_s: f64::NAN,
            dt_next_s: f64::NAN,
            y: vec![0.0; n_dof],
            y_prev: vec![0.0; n_dof],
            q: vec![0.0; n_dof],
            magnets: MagnetStates {
                height_m: vec![0.0; n_mag],
                gap_m: vec![gap_eq_m; n_mag],
                gap_prev_m: vec![f64::NAN; n_mag],
                current_a: vec![p.magnet.commanded_current_a(gap_eq_m, 0.0); n_mag],
                force_n: vec![f_s_n; n_mag],
            },
            body_forces: None,
            body_buf: vec![0.0; n + 1],
            events: EventLog::default(),
            car_accel_m_s2: 0.0,
            car_pitch_accel_rad_s2: 0.0,
            comfort_s_m: p.comfort_point_offsets_m(),
            simd: Simd::detect(),
            p,
        })
    }

    /// The car linearised about its levitation equilibrium (methods.md §2): every magnet follows
    /// the [`TangentMagnet`] law (k_h, k_ḣ of the PD law at h_eq, no current clamping); the air
    /// springs and the rigid bodies are linear already. Used by the pseudo-excitation method.
    pub fn linearised(p: MaglevCarParams) -> Result<Self> {
        let mut car = Self::new(p)?;
        car.law = Law::Tangent(TangentMagnet::new(&car.p.magnet, car.gap_eq_m, car.f_s_n));
        Ok(car)
    }

    /// Whether the magnets follow the tangent law ([`MaglevCar::linearised`]).
    pub fn is_linearised(&self) -> bool {
        matches!(self.law, Law::Tangent(_))
    }

    /// Adds white-noise mass excitation (§3.8): forces on carriage, bogie 1…n.
    pub fn with_body_forces(mut self, forces: Box<dyn BodyForces + Send + Sync>) -> Self {
        self.body_forces = Some(forces);
        self
    }

    /// The parameters.
    pub fn params(&self) -> &MaglevCarParams {
        &self.p
    }

    /// Equilibrium gap h_eq [m].
    pub fn equilibrium_gap_m(&self) -> f64 {
        self.gap_eq_m
    }

    /// Static magnet force F_s [N].
    pub fn static_magnet_force_n(&self) -> f64 {
        self.f_s_n
    }

    /// Generalised coordinates y_n.
    pub fn state(&self) -> &[f64] {
        &self.y
    }

    /// Carriage vertical acceleration of the last step, Q_n/m_c = (y_{n+1} − 2y_n + y_{n−1})/Δt².
    pub fn car_accel_m_s2(&self) -> f64 {
        self.car_accel_m_s2
    }

    /// Air-spring compressions δ_n of every spring for state `y` (bogie i, springs at +a, −a).
    #[inline]
    fn spring_compression(&self, y: &[f64], bogie: usize, r_m: f64) -> f64 {
        let s_n = self.bogie_s_m[bogie] + r_m;
        (y[2 + 2 * bogie] + r_m * y[3 + 2 * bogie]) - (y[0] + s_n * y[1])
    }
}

impl MaglevCar {
    /// The error of the first magnet (in travel order) whose gap the pass flagged: a divergence
    /// if no motion within one step explains it (non-finite, or through the rail by more than
    /// the equilibrium gap), else a contact.
    #[cold]
    fn gap_error(&self, t_s: f64, rail: &Rail) -> Error {
        let (m, h) = self
            .magnets
            .gap_m
            .iter()
            .copied()
            .enumerate()
            .find(|&(_, h)| !(h.is_finite() && h > 0.0))
            .expect("the pass flagged a gap");
        let station_m = rail.x_m[m];
        if !h.is_finite() || h < -self.gap_eq_m {
            Error::Diverged {
                t_s,
                detail: format!(
                    "magnet {} gap {h:.3e} m at station x = {station_m:.3} m (beyond −{:.3e} m, \
                     the equilibrium gap); reduce simulation.time_step_s or check the guideway \
                     and vehicle parameters",
                    m + 1,
                    self.gap_eq_m
                ),
            }
        } else {
            Error::Contact {
                magnet: m + 1,
                t_s,
                station_m,
                gap_m: h,
            }
        }
    }

    /// Counts the clamping of this step, magnet by magnet in travel order (the law again, on
    /// the gaps and rates of the pass; only the PD law clamps). Called only on a step on which
    /// the pass flagged a clamp.
    fn record_clamping(&mut self, t_s: f64, rail: &Rail, inv_dt: f64) {
        let mg = &self.magnets;
        for m in 0..mg.gap_m.len() {
            let (h, h_prev) = (mg.gap_m[m], mg.gap_prev_m[m]);
            if let Some(kind) = self.law.evaluate(h, gap_rate(h, h_prev, inv_dt)).clamp {
                self.events.record(kind, m + 1, t_s, rail.x_m[m]);
            }
        }
    }

    /// The generalised forces Q_n of §3.4 from the air springs (at y_n, rates over the last
    /// step), the magnet attractions of the pass and the body forces, summed in the order of the
    /// equations. The sums are kept in locals, so they stay in registers.
    fn sum_generalised_forces(&mut self, t_s: f64) {
        let g = self.p.gravity_m_s2;
        let a = self.p.air_spring_offset_m;
        let (kc, cc) = (
            self.p.air_spring_stiffness_n_m,
            self.p.air_spring_damping_n_s_m,
        );
        let inv_dt = 1.0 / self.dt_s;
        let mut q0 = -self.p.carriage_mass_kg * g;
        let mut q1 = 0.0;
        for (i, f_mag) in self.magnets.force_n.chunks_exact(4).enumerate() {
            let mut qz = -self.p.bogie_mass_kg * g;
            let mut qt = 0.0;
            for r in [a, -a] {
                let d = self.spring_compression(&self.y, i, r);
                let d_prev = self.spring_compression(&self.y_prev, i, r);
                let f = self.f0_n + kc * d + cc * (d - d_prev) * inv_dt;
                q0 += f;
                q1 += (self.bogie_s_m[i] + r) * f;
                qz -= f;
                qt -= r * f;
            }
            for (dj, f) in self.magnet_d_m.iter().zip(f_mag) {
                qz += f;
                qt += dj * f;
            }
            self.q[2 + 2 * i] = qz;
            self.q[3 + 2 * i] = qt;
        }
        self.q[0] = q0;
        self.q[1] = q1;
        if let Some(bf) = &self.body_forces {
            bf.forces_n(t_s, &mut self.body_buf);
            self.q[0] += self.body_buf[0];
            for i in 0..self.p.bogies {
                self.q[2 + 2 * i] += self.body_buf[1 + i];
            }
        }
    }
}

impl Vehicle for MaglevCar {
    fn point_offsets_m(&self) -> &[f64] {
        &self.offsets_m
    }

    fn prepare(&mut self, dt_s: f64) -> Result<()> {
        self.dt_s = super::check_time_step(dt_s)?;
        self.dt_next_s = dt_s;
        self.y.fill(0.0);
        self.y_prev.fill(0.0);
        self.magnets.gap_m.fill(self.gap_eq_m);
        self.magnets.gap_prev_m.fill(f64::NAN);
        self.magnets.force_n.fill(self.f_s_n);
        self.events.clear();
        self.car_accel_m_s2 = 0.0;
        self.car_pitch_accel_rad_s2 = 0.0;
        Ok(())
    }

    fn compute_forces(&mut self, t_s: f64, rail: &Rail, force_n: &mut [f64]) -> Result<()> {
        let inv_dt = 1.0 / self.dt_s;
        for (i, z) in self.magnets.height_m.chunks_exact_mut(4).enumerate() {
            let (z_b, theta_b) = (self.y[2 + 2 * i], self.y[3 + 2 * i]);
            for (z, dj) in z.iter_mut().zip(self.magnet_d_m) {
                *z = z_b + dj * theta_b;
            }
        }
        let (mg, gap_eq) = (&mut self.magnets, self.gap_eq_m);
        let pass = update_magnets(self.simd, mg, &self.law, gap_eq, inv_dt, rail, force_n);
        if !pass.gaps_open {
            return Err(self.gap_error(t_s, rail));
        }
        if pass.clamped {
            self.record_clamping(t_s, rail, inv_dt);
        }
        self.sum_generalised_forces(t_s);
        Ok(())
    }

    fn advance(&mut self, t_s: f64) -> Result<()> {
        let (dt, dt_next) = (self.dt_s, self.dt_next_s);
        for k in 0..self.y.len() {
            let next = super::central_difference_step(
                self.y[k],
                self.y_prev[k],
                self.q[k],
                self.mass[k],
                dt,
                dt_next,
            );
            if !next.is_finite() {
                return Err(Error::Diverged {
                    t_s,
                    detail: format!(
                        "vehicle state became non-finite (DOF {k}); reduce simulation.time_step_s"
                    ),
                });
            }
            self.y_prev[k] = self.y[k];
            self.y[k] = next;
        }
        let mg = &mut self.magnets;
        mg.gap_prev_m.copy_from_slice(&mg.gap_m);
        self.dt_s = dt_next;
        self.car_accel_m_s2 = self.q[0] / self.mass[0];
        self.car_pitch_accel_rad_s2 = self.q[1] / self.mass[1];
        Ok(())
    }

    fn channels(&self) -> Vec<ChannelSpec> {
        let mut c = vec![
            ChannelSpec::new("car_disp_m", unit::M).analysed_by_default(),
            ChannelSpec::new("car_pitch_rad", unit::RAD),
            ChannelSpec::new("car_accel_m_s2", unit::M_PER_S2)
                .analysed_by_default()
                .comfort_point("centre"),
            ChannelSpec::new("car_pitch_accel_rad_s2", unit::RAD_PER_S2),
            ChannelSpec::new("car_front_accel_m_s2", unit::M_PER_S2).comfort_point("front"),
            ChannelSpec::new("car_rear_accel_m_s2", unit::M_PER_S2).comfort_point("rear"),
        ];
        for m in 1..=self.offsets_m.len() {
            // the leading magnet stands for all of them by default
            let headline = |c: ChannelSpec| if m == 1 { c.analysed_by_default() } else { c };
            c.push(headline(ChannelSpec::new(
                format!("magnet{m}_gap_dev_m"),
                unit::M,
            )));
            c.push(ChannelSpec::new(format!("magnet{m}_current_a"), unit::A));
            c.push(headline(ChannelSpec::new(
                format!("magnet{m}_force_n"),
                unit::N,
            )));
        }
        c
    }

    fn record(&self, out: &mut [f64]) {
        // y_prev holds y_n after advance(); the forces and gaps are those of step n.
        out[0] = self.y_prev[0];
        out[1] = self.y_prev[1];
        out[2] = self.car_accel_m_s2;
        out[3] = self.car_pitch_accel_rad_s2;
        // floor points at offset s: z̈_c + s θ̈_c (analysis.md §12.1)
        for (o, s) in out[4..6].iter_mut().zip(self.comfort_s_m) {
            *o = self.car_accel_m_s2 + s * self.car_pitch_accel_rad_s2;
        }
        for m in 0..self.offsets_m.len() {
            out[6 + 3 * m] = self.magnets.gap_m[m] - self.gap_eq_m;
            out[7 + 3 * m] = self.magnets.current_a[m];
            out[8 + 3 * m] = self.magnets.force_n[m];
        }
    }

    fn events(&self) -> &[Event] {
        self.events.events()
    }

    /// Gap and spring rates are backward differences (§3.5): no slopes.
    fn needs_rail_slopes(&self) -> bool {
        false
    }

    /// The smallest limit over carriage bounce and pitch on the air springs and bogie bounce and
    /// pitch on the air springs and the linearised magnets (k_m, c_m of §3.5), each mode taken
    /// alone: about 9e-4 s for paper 002, set by the magnet damping on a bogie (§2.9).
    fn rigid_ground_step_limit_s(&self) -> Option<f64> {
        let p = &self.p;
        let (k_m, c_m) = self.p.magnet.linearised(self.gap_eq_m, self.f_s_n);
        let (k_a, c_a) = (p.air_spring_stiffness_n_m, p.air_spring_damping_n_s_m);
        let a = p.air_spring_offset_m;
        let d2: f64 = self.magnet_d_m.iter().map(|d| d * d).sum();
        let springs = 2.0 * p.bogies as f64;
        let s2: f64 = self
            .bogie_s_m
            .iter()
            .map(|s| (s + a).powi(2) + (s - a).powi(2))
            .sum();
        // (stiffness, damping, inertia) of each mode
        let modes = [
            (springs * k_a, springs * c_a, p.carriage_mass_kg),
            (s2 * k_a, s2 * c_a, p.carriage_pitch_inertia_kg_m2),
            (
                4.0 * k_m + 2.0 * k_a,
                4.0 * c_m + 2.0 * c_a,
                p.bogie_mass_kg,
            ),
            (
                d2 * k_m + 2.0 * a * a * k_a,
                d2 * c_m + 2.0 * a * a * c_a,
                p.bogie_pitch_inertia_kg_m2,
            ),
        ];
        modes
            .iter()
            .map(|&(k, c, m)| super::lagged_damping_step_limit_s(k / m, c / m))
            .reduce(f64::min)
    }

    fn change_time_step(&mut self, dt_s: f64) -> Result<()> {
        self.dt_next_s = super::check_time_step(dt_s)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests;
