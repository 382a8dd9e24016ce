//! Multi-span VFIFE guideway (model-vfife.md §2).
//!
//! N_s independent pin–roller spans; each span is a chain of particles with lumped mass and
//! rotational inertia joined by planar beam elements whose internal forces come from the
//! fictitious reverse motion ([`element`]). The state is advanced by the explicit central
//! difference with mass-proportional damping (§2.7):
//!
//! X_{n+1} = c₁(2X_n + Δt² F_n/M) − c₂X_{n−1},  c₁ = 1/(1 + a₀Δt/2),  c₂ = c₁(1 − a₀Δt/2).
//!
//! The state is stored as structure-of-arrays over all particles of all spans. Each run of
//! consecutive active spans is advanced as one chain in two branch-free, vectorising passes
//! (compiled per [`Simd`] level): element end forces into scratch arrays allocated once (zero at
//! the joints between spans), then the particle update of each DOF; the update allocates
//! nothing. A span that is unloaded and at rest stays at rest exactly (spans share no force), so
//! it is skipped until the first point load lands on it. The force points of a vehicle are
//! located, interpolated and loaded all at once ([`points`]).

pub mod element;
pub mod hermite;
pub mod linear;
pub mod moving_load_series;
pub mod params;
pub mod points;
pub mod span_eigen;

pub use linear::{BareMode, BareModeKind, SpanModel};
pub use params::{GuidewayParams, RotaryInertia};
pub use points::PointLocations;
pub use span_eigen::{critical_time_step_s, inertia_scale_f1_shift};

use std::ops::Range;

use crate::error::{Error, Result};
use crate::numerics::simd::{Simd, multiversioned};
use crate::numerics::{Divisor, small_index};
use element::Section;

/// Where a track position falls on the mesh (§2.10).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshPoint {
    /// Span index (0-based).
    pub span: usize,
    /// Global index of the element's left particle p.
    pub particle: usize,
    /// Position in the element, ξ ∈ [0, 1].
    pub xi: f64,
    /// Shape functions N₁…N₄ at ξ ([`hermite::shape`]): interpolation and load weights.
    pub shape: [f64; 4],
}

/// The discretised guideway and its dynamic state.
#[derive(Debug, Clone)]
pub struct Guideway {
    params: GuidewayParams,
    section: Section,
    n_e: usize,
    /// The mesh's counts as f64, for the index arithmetic of [`Guideway::locate`].
    mesh_counts: MeshCounts,
    /// l_e as a divisor (a multiplication for the power-of-two lengths 1 m, 0.5 m, …).
    element_length: Divisor,
    dt_s: f64,
    c1: f64,
    c2: f64,
    // State X_n and X_{n−1}, force accumulator F_n, Δt²/M per particle.
    ux: Vec<f64>,
    uy: Vec<f64>,
    beta: Vec<f64>,
    ux_prev: Vec<f64>,
    uy_prev: Vec<f64>,
    beta_prev: Vec<f64>,
    fx: Vec<f64>,
    fy: Vec<f64>,
    mz: Vec<f64>,
    dt2_over_m: Vec<f64>,
    dt2_over_j: Vec<f64>,
    active: Vec<bool>,
    span_updates: u64,
    mid_accel_m_s2: Vec<f64>,
    /// Mid-span u_y at n − 1 of each span, saved before an update overwrites it (scratch).
    mid_prev_m: Vec<f64>,
    // Element end forces of the spans being advanced (scratch).
    span_forces: SpanForces,
    /// Vector instructions the span update and the point passes run with, detected once.
    simd: Simd,
}

/// The last span index N_s − 1, the last element index N_e − 1 and N_e + 1, as f64.
#[derive(Debug, Clone, Copy, PartialEq)]
struct MeshCounts {
    last_span: f64,
    last_element: f64,
    particles_per_span: f64,
}

impl Guideway {
    /// Builds the mesh at rest (X₀ = X₋₁ = 0) with time step `dt_s`, which must lie in
    /// (0, Δt_crit) (see [`critical_time_step_s`]).
    pub fn new(params: GuidewayParams, dt_s: f64) -> Result<Self> {
        params.validate()?;
        let dt_crit = critical_time_step_s(&params)?;
        if !(dt_s.is_finite() && dt_s > 0.0 && dt_s < dt_crit) {
            return Err(Error::invalid(
                "time_step_s",
                dt_s,
                format!(
                    "must be in (0, {dt_crit:.4e}) s: the stability limit Δt_crit = 2/ω_max \
                     of the guideway mesh (element_length_m = {})",
                    params.element_length_m
                ),
            ));
        }
        let n_e = params.elements_per_span();
        let masses = linear::particle_masses(&params);
        let n_p = params.spans * (n_e + 1);
        let mut dt2_over_m = Vec::with_capacity(n_p);
        let mut dt2_over_j = Vec::with_capacity(n_p);
        for _ in 0..params.spans {
            dt2_over_m.extend(masses.mass_kg.iter().map(|m| dt_s * dt_s / m));
            dt2_over_j.extend(masses.inertia_kg_m2.iter().map(|j| dt_s * dt_s / j));
        }
        let h = 0.5 * params.a0_per_s() * dt_s;
        let c1 = 1.0 / (1.0 + h);
        Ok(Self {
            section: linear::section(&params),
            n_e,
            mesh_counts: MeshCounts {
                last_span: (params.spans - 1) as f64,
                last_element: (n_e - 1) as f64,
                particles_per_span: (n_e + 1) as f64,
            },
            element_length: Divisor::new(params.element_length_m),
            dt_s,
            c1,
            c2: c1 * (1.0 - h),
            ux: vec![0.0; n_p],
            uy: vec![0.0; n_p],
            beta: vec![0.0; n_p],
            ux_prev: vec![0.0; n_p],
            uy_prev: vec![0.0; n_p],
            beta_prev: vec![0.0; n_p],
            fx: vec![0.0; n_p],
            fy: vec![0.0; n_p],
            mz: vec![0.0; n_p],
            dt2_over_m,
            dt2_over_j,
            active: vec![false; params.spans],
            span_updates: 0,
            mid_accel_m_s2: vec![0.0; params.spans],
            span_forces: SpanForces::new(n_p),
            mid_prev_m: vec![0.0; params.spans],
            simd: Simd::detect(),
            params,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &GuidewayParams {
        &self.params
    }

    /// Time step [s].
    pub fn dt_s(&self) -> f64 {
        self.dt_s
    }

    /// Elements per span.
    pub fn elements_per_span(&self) -> usize {
        self.n_e
    }

    /// Total length N_s·L [m].
    pub fn length_m(&self) -> f64 {
        self.params.spans as f64 * self.params.span_length_m
    }

    /// Locates track position `x_m`: span k = ⌊x/L⌋ (half-open), element
    /// e = min(⌊x_l/l_e⌋, N_e − 1), ξ = x_l/l_e − e. `None` on rigid ground (x < 0 or x ≥ N_s L).
    /// ⌊·⌋ is `trunc` in f64 (the quotients are ≥ 0 but for a round-off x_l < 0, which gives
    /// e = 0 and ξ = x_l/l_e slightly below 0, as the saturating cast `as usize` did), the index
    /// arithmetic exact in f64.
    #[inline]
    pub fn locate(&self, x_m: f64) -> Option<MeshPoint> {
        self.is_on_mesh(x_m).then(|| self.locate_on_mesh(x_m))
    }

    /// Whether track position `x_m` lies on the guideway, 0 ≤ x < N_s L (else rigid ground).
    #[inline(always)]
    fn is_on_mesh(&self, x_m: f64) -> bool {
        x_m >= 0.0 && x_m < self.length_m()
    }

    /// [`locate`](Self::locate) for a position on the guideway.
    #[inline(always)]
    fn locate_on_mesh(&self, x_m: f64) -> MeshPoint {
        let (l, p) = (self.params.span_length_m, &self.mesh_counts);
        // ⌊·⌋ of a quotient ≥ 0 by trunc, the index arithmetic in f64 (exact for integers
        // below 2⁵³): the same values as the integer casts, and it vectorises; `abs` makes a
        // −0 index (x = −0, or a round-off x_l < 0 with s ∈ (−1, 0)) the +0 the casts gave.
        let span = (x_m / l).trunc().min(p.last_span).abs();
        let xl = x_m - span * l;
        let s = xl / self.element_length;
        let e = s.trunc().min(p.last_element).abs();
        let xi = s - e;
        MeshPoint {
            span: small_index(span),
            particle: small_index(span * p.particles_per_span + e),
            xi,
            shape: hermite::shape(xi, self.params.element_length_m),
        }
    }

    /// Deflection w = u_y and slope ∂w/∂x at `x_m` by Hermite interpolation of X_n (§2.10);
    /// (0, 0) on rigid ground.
    #[inline]
    pub fn deflection_and_slope(&self, x_m: f64) -> (f64, f64) {
        self.locate(x_m)
            .map_or((0.0, 0.0), |mp| self.deflection_and_slope_at(mp))
    }

    /// The deflection of [`deflection_and_slope_at`](Self::deflection_and_slope_at) alone:
    /// w = N·(u_yp, β_p, u_yq, β_q).
    #[inline]
    pub fn deflection_at(&self, mp: MeshPoint) -> f64 {
        let p = mp.particle;
        let n = mp.shape;
        n[0] * self.uy[p] + n[1] * self.beta[p] + n[2] * self.uy[p + 1] + n[3] * self.beta[p + 1]
    }

    /// [`deflection_and_slope`](Self::deflection_and_slope) at a located point.
    #[inline]
    pub fn deflection_and_slope_at(&self, mp: MeshPoint) -> (f64, f64) {
        let p = mp.particle;
        let d = [self.uy[p], self.beta[p], self.uy[p + 1], self.beta[p + 1]];
        let dn = hermite::shape_dx(mp.xi, self.element_length);
        let s = dn[0] * d[0] + dn[1] * d[1] + dn[2] * d[2] + dn[3] * d[3];
        (self.deflection_at(mp), s)
    }

    /// Adds a vertical point force `py_n` (upward positive; a magnet gives P_y = −F) at `x_m` as
    /// a consistent nodal load for the next [`advance`](Self::advance); ignored on rigid ground.
    #[inline]
    pub fn add_point_load(&mut self, x_m: f64, py_n: f64) {
        if let Some(mp) = self.locate(x_m) {
            self.add_point_load_at(mp, py_n);
        }
    }

    /// [`add_point_load`](Self::add_point_load) at a located point.
    #[inline]
    pub fn add_point_load_at(&mut self, mp: MeshPoint, py_n: f64) {
        self.active[mp.span] = true;
        let n = mp.shape;
        let p = mp.particle;
        self.fy[p] += n[0] * py_n;
        self.mz[p] += n[1] * py_n;
        self.fy[p + 1] += n[2] * py_n;
        self.mz[p + 1] += n[3] * py_n;
    }

    /// Stops updating span `k` (0-based) from the next [`advance`](Self::advance) on, until a
    /// point load lands on it again: for a span no point will load any more and nobody reads
    /// (its state is then left as it is, meaningless; exact for every other span, which it
    /// does not touch).
    pub fn stop_span(&mut self, k: usize) {
        self.active[k] = false;
    }

    /// One central-difference step X_n → X_{n+1} of every active span: internal forces (§2.5–2.6)
    /// added to the loads, update (§2.7), supports (pin and roller), loads cleared.
    pub fn advance(&mut self) {
        let n_p = self.n_e + 1;
        let dt2 = self.dt_s * self.dt_s;
        let half = self.n_e / 2;
        let mid = move |span: usize| span * n_p + half;
        let mut span = 0;
        while span < self.params.spans {
            if !self.active[span] {
                span += 1;
                continue;
            }
            // a run of consecutive active spans, advanced in one call
            let first = span;
            while span < self.params.spans && self.active[span] {
                self.mid_prev_m[span] = self.uy_prev[mid(span)];
                span += 1;
            }
            self.span_updates += (span - first) as u64;
            self.advance_spans(first..span);
            for k in first..span {
                let i = mid(k);
                self.mid_accel_m_s2[k] =
                    (self.uy_prev[i] - 2.0 * self.uy[i] + self.mid_prev_m[k]) / dt2;
            }
        }
        std::mem::swap(&mut self.ux, &mut self.ux_prev);
        std::mem::swap(&mut self.uy, &mut self.uy_prev);
        std::mem::swap(&mut self.beta, &mut self.beta_prev);
    }

    /// [`advance_spans_passes`](Self::advance_spans_passes) compiled for the widest [`Simd`]
    /// level.
    #[inline]
    fn advance_spans(&mut self, spans: Range<usize>) {
        advance_spans_with(self.simd, self, spans)
    }

    /// Consecutive spans `spans` as one chain of particles: element pass over the chain, the
    /// end forces of the joints between spans (no element) set to zero, so that every particle
    /// gets the forces it gets span by span, bit for bit; then the particle pass of each DOF
    /// into the `*_prev` vectors (which then hold X_{n+1}), loads cleared; supports (§2.7):
    /// u_x = u_y = 0 at each pin, u_y = 0 at each roller. Allocates nothing. Always inlined, so
    /// that each [`Simd`] level compiles it (and the passes it inlines) for its instruction set.
    #[inline(always)]
    fn advance_spans_passes(&mut self, spans: Range<usize>) {
        let n_p = self.n_e + 1;
        let r = spans.start * n_p..spans.end * n_p;
        let n = r.len();
        let f = &mut self.span_forces;
        let x = [
            &self.ux[r.clone()],
            &self.uy[r.clone()],
            &self.beta[r.clone()],
        ];
        element_pass(&self.section, x, f);
        f.cut_at_joints(n_p, n);
        let c = (self.c1, self.c2);
        let (m, j) = (&self.dt2_over_m[r.clone()], &self.dt2_over_j[r.clone()]);
        let ux_next = &mut self.ux_prev[r.clone()];
        update_dof(c, x[0], ux_next, &mut self.fx[r.clone()], m, &f.fx, &f.fx);
        let uy_next = &mut self.uy_prev[r.clone()];
        update_dof(c, x[1], uy_next, &mut self.fy[r.clone()], m, &f.fy, &f.fy);
        for start in (0..n).step_by(n_p) {
            ux_next[start] = 0.0;
            uy_next[start] = 0.0;
            uy_next[start + n_p - 1] = 0.0;
        }
        let (beta_next, mz) = (&mut self.beta_prev[r.clone()], &mut self.mz[r]);
        update_dof(c, x[2], beta_next, mz, j, &f.neg_m1, &f.m2);
    }

    /// Span updates done so far (one per active span and [`advance`](Self::advance)): the work
    /// the skipping of spans at rest or left behind saves is visible here.
    pub fn span_updates(&self) -> u64 {
        self.span_updates
    }

    /// Mid-span u_y of span `k` (0-based) [m].
    pub fn mid_displacement_m(&self, k: usize) -> f64 {
        self.uy[k * (self.n_e + 1) + self.n_e / 2]
    }

    /// Mid-span accelerations (X_{n+1} − 2X_n + X_{n−1})/Δt² of every span, in span order,
    /// from the last [`advance`](Self::advance) [m/s²].
    pub fn mid_accelerations_m_s2(&self) -> &[f64] {
        &self.mid_accel_m_s2
    }

    /// Rotation β at the start (left support) of span `k` [rad].
    pub fn start_rotation_rad(&self, k: usize) -> f64 {
        self.beta[k * (self.n_e + 1)]
    }

    /// Rotation β at the end (right support) of span `k` [rad].
    pub fn end_rotation_rad(&self, k: usize) -> f64 {
        self.beta[k * (self.n_e + 1) + self.n_e]
    }

    /// The first non-finite particle DOF, as (span, particle in span), if any.
    pub fn first_non_finite(&self) -> Option<(usize, usize)> {
        let n_p = self.n_e + 1;
        (0..self.ux.len())
            .find(|&i| {
                !(self.ux[i].is_finite() && self.uy[i].is_finite() && self.beta[i].is_finite())
            })
            .map(|i| (i / n_p, i % n_p))
    }

    /// Current state X_n as (u_x, u_y, β) over all particles (span-major).
    pub fn state(&self) -> (&[f64], &[f64], &[f64]) {
        (&self.ux, &self.uy, &self.beta)
    }

    /// Sets X₀ = `(ux, uy, beta)` with zero initial velocity: X₋₁ = X₀ + Δt² F₀/(2M) with F₀ the
    /// internal forces at X₀ (start-up of §2.7, Ẋ₀ = 0); the supports are imposed on both.
    /// Activates every span.
    pub fn start_from_rest(&mut self, ux: &[f64], uy: &[f64], beta: &[f64]) -> Result<()> {
        let n = self.ux.len();
        if ux.len() != n || uy.len() != n || beta.len() != n {
            return Err(Error::invalid(
                "initial state length",
                ux.len(),
                format!("each of u_x, u_y, β must have {n} entries"),
            ));
        }
        self.ux.copy_from_slice(ux);
        self.uy.copy_from_slice(uy);
        self.beta.copy_from_slice(beta);
        self.fx.fill(0.0);
        self.fy.fill(0.0);
        self.mz.fill(0.0);
        self.accumulate_internal_forces();
        for i in 0..n {
            self.ux_prev[i] = self.ux[i] + 0.5 * self.dt2_over_m[i] * self.fx[i];
            self.uy_prev[i] = self.uy[i] + 0.5 * self.dt2_over_m[i] * self.fy[i];
            self.beta_prev[i] = self.beta[i] + 0.5 * self.dt2_over_j[i] * self.mz[i];
        }
        let n_p = self.n_e + 1;
        for span in 0..self.params.spans {
            let (a, b) = (span * n_p, (span + 1) * n_p - 1);
            for v in [&mut self.ux, &mut self.ux_prev] {
                v[a] = 0.0;
            }
            for v in [&mut self.uy, &mut self.uy_prev] {
                v[a] = 0.0;
                v[b] = 0.0;
            }
        }
        self.fx.fill(0.0);
        self.fy.fill(0.0);
        self.mz.fill(0.0);
        self.active.fill(true);
        Ok(())
    }

    fn accumulate_internal_forces(&mut self) {
        let n_p = self.n_e + 1;
        for span in 0..self.params.spans {
            for e in 0..self.n_e {
                let p = span * n_p + e;
                let f = self.section.particle_forces(&[
                    self.ux[p],
                    self.uy[p],
                    self.beta[p],
                    self.ux[p + 1],
                    self.uy[p + 1],
                    self.beta[p + 1],
                ]);
                self.fx[p] += f[0];
                self.fy[p] += f[1];
                self.mz[p] += f[2];
                self.fx[p + 1] += f[3];
                self.fy[p + 1] += f[4];
                self.mz[p + 1] += f[5];
            }
        }
    }

    /// Strain energy Σ_e [EAΔe²/(2l₀) + (2EI/l₀)(θ₁² + θ₁θ₂ + θ₂²)] of X_n [J] (§2.7).
    pub fn strain_energy_j(&self) -> f64 {
        let n_p = self.n_e + 1;
        let mut e_j = 0.0;
        for span in 0..self.params.spans {
            for e in 0..self.n_e {
                let p = span * n_p + e;
                e_j += self.section.strain_energy_j(&[
                    self.ux[p],
                    self.uy[p],
                    self.beta[p],
                    self.ux[p + 1],
                    self.uy[p + 1],
                    self.beta[p + 1],
                ]);
            }
        }
        e_j
    }

    /// Kinetic energy ½ΣM Ẋ² with Ẋ_n = (X_{n+1} − X_{n−1})/(2Δt), given X_{n−1} (`older`) while
    /// the guideway holds X_{n+1} [J] (§2.7 energy check).
    pub fn kinetic_energy_central_j(&self, older: (&[f64], &[f64], &[f64])) -> f64 {
        let dt2 = self.dt_s * self.dt_s;
        let inv = 1.0 / (2.0 * self.dt_s);
        let mut e = 0.0;
        for i in 0..self.ux.len() {
            let m = dt2 / self.dt2_over_m[i];
            let j = dt2 / self.dt2_over_j[i];
            let vx = (self.ux[i] - older.0[i]) * inv;
            let vy = (self.uy[i] - older.1[i]) * inv;
            let vb = (self.beta[i] - older.2[i]) * inv;
            e += 0.5 * (m * (vx * vx + vy * vy) + j * vb * vb);
        }
        e
    }
}

multiversioned! {
    /// [`Guideway::advance_spans_passes`] for a [`Simd`] level.
    fn advance_spans_with(g: &mut Guideway, spans: Range<usize>) {
        g.advance_spans_passes(spans)
    }
}

/// End forces of the elements of a chain of particles (one span, or consecutive spans),
/// structure-of-arrays (§2.5 step 4): element e at index e + 1, index 0 and the index after the
/// last element zero. Particle i then receives (§2.6) F_x = fx[i + 1] − fx[i],
/// F_y = fy[i + 1] − fy[i], M = neg_m1[i + 1] − m2[i], span ends included.
#[derive(Debug, Clone)]
struct SpanForces {
    fx: Vec<f64>,
    fy: Vec<f64>,
    neg_m1: Vec<f64>,
    m2: Vec<f64>,
}

impl SpanForces {
    /// Room for chains of up to `particles` particles.
    fn new(particles: usize) -> Self {
        Self {
            fx: vec![0.0; particles + 1],
            fy: vec![0.0; particles + 1],
            neg_m1: vec![0.0; particles + 1],
            m2: vec![0.0; particles + 1],
        }
    }

    /// For a chain of `n` particles made of spans of `n_p` particles: zero end forces at the
    /// joints between spans (the element pass computed a fictitious element there) and after the
    /// last particle (a longer chain may have written there before).
    #[inline(always)]
    fn cut_at_joints(&mut self, n_p: usize, n: usize) {
        for joint in (n_p..=n).step_by(n_p) {
            for v in [&mut self.fx, &mut self.fy, &mut self.neg_m1, &mut self.m2] {
                v[joint] = 0.0;
            }
        }
    }
}

/// Element pass (§2.5): end forces of every element of a span at X_n = `x` (u_x, u_y, β) into
/// `f`, by the branch-free series of [`Section::deformation_fast`] for all, then by
/// [`Section::deformation_exact`] for those outside its range, if any.
#[inline(always)]
fn element_pass(sec: &Section, x: [&[f64]; 3], f: &mut SpanForces) {
    let n = x[0].len();
    let (fx, fy) = (&mut f.fx[1..n], &mut f.fy[1..n]);
    let (neg_m1, m2) = (&mut f.neg_m1[1..n], &mut f.m2[1..n]);
    if !element_forces_fast(sec, x, fx, fy, neg_m1, m2) {
        element_forces_exact_outside(sec, x, fx, fy, neg_m1, m2);
    }
}

/// The DOFs (u_p, u_q) of element e of `x`, from slices of equal length N_e.
#[inline(always)]
fn element_dofs(x0: [&[f64]; 3], x1: [&[f64]; 3], e: usize) -> [f64; 6] {
    [x0[0][e], x0[1][e], x0[2][e], x1[0][e], x1[1][e], x1[2][e]]
}

/// Left (particles 0…N_e − 1) and right (1…N_e) ends of the elements of `x`.
#[inline(always)]
fn element_ends(x: [&[f64]; 3], n_e: usize) -> ([&[f64]; 3], [&[f64]; 3]) {
    (x.map(|v| &v[..n_e]), x.map(|v| &v[1..=n_e]))
}

/// Fast path for every element, branch-free (vectorises); whether all were in its range.
/// The outputs are separate `&mut` parameters so that the compiler knows they alias nothing.
#[inline(always)]
fn element_forces_fast(
    sec: &Section,
    x: [&[f64]; 3],
    fx: &mut [f64],
    fy: &mut [f64],
    neg_m1: &mut [f64],
    m2: &mut [f64],
) -> bool {
    let n_e = fx.len();
    let (x0, x1) = element_ends(x, n_e);
    let (fy, neg_m1, m2) = (&mut fy[..n_e], &mut neg_m1[..n_e], &mut m2[..n_e]);
    let mut all_in_range = true;
    for e in 0..n_e {
        let (d, in_range) = sec.deformation_fast(&element_dofs(x0, x1, e));
        all_in_range &= in_range;
        let ef = sec.end_forces(&d);
        (fx[e], fy[e], neg_m1[e], m2[e]) = (ef.fx_n, ef.fy_n, -ef.m1_n_m, ef.m2_n_m);
    }
    all_in_range
}

/// The exact formulas for the elements outside the fast path's range.
#[cold]
fn element_forces_exact_outside(
    sec: &Section,
    x: [&[f64]; 3],
    fx: &mut [f64],
    fy: &mut [f64],
    neg_m1: &mut [f64],
    m2: &mut [f64],
) {
    let n_e = fx.len();
    let (x0, x1) = element_ends(x, n_e);
    for e in 0..n_e {
        let u = element_dofs(x0, x1, e);
        if !sec.deformation_fast(&u).1 {
            let ef = sec.end_forces(&sec.deformation_exact(&u));
            (fx[e], fy[e], neg_m1[e], m2[e]) = (ef.fx_n, ef.fy_n, -ef.m1_n_m, ef.m2_n_m);
        }
    }
}

/// Particle pass of one DOF (§2.6–2.7): F = F_ext + hi[i + 1] − lo[i] (see [`SpanForces`]),
/// X_{n+1} = c₁(2X_n + Δt²F/M) − c₂X_{n−1} written over X_{n−1} in `x_prev`, load cleared.
/// `dt2_over_m` is Δt²/M (or Δt²/J); `c` is (c₁, c₂).
#[inline(always)]
fn update_dof(
    c: (f64, f64),
    x: &[f64],
    x_prev: &mut [f64],
    load: &mut [f64],
    dt2_over_m: &[f64],
    hi: &[f64],
    lo: &[f64],
) {
    let n_p = x.len();
    let (x_prev, load, dt2_over_m) = (&mut x_prev[..n_p], &mut load[..n_p], &dt2_over_m[..n_p]);
    let (hi, lo) = (&hi[1..=n_p], &lo[..n_p]);
    for i in 0..n_p {
        let f = load[i] + (hi[i] - lo[i]);
        x_prev[i] = c.0 * (2.0 * x[i] + dt2_over_m[i] * f) - c.1 * x_prev[i];
        load[i] = 0.0;
    }
}

#[cfg(test)]
mod tests;
