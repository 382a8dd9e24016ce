//! All force points of a vehicle on the mesh at once (model-vfife.md §2.10).
//!
//! A passage locates its points, interpolates the deflection under them and applies their loads
//! every step. Done point by point through [`MeshPoint`]s these are short dependent chains with
//! a branch each; here each is one pass over structure-of-arrays buffers, compiled for the
//! widest [`Simd`](crate::numerics::simd::Simd) level: the location and the shape functions of
//! all points vectorise, and a point on rigid ground is computed at x = 0 and masked. Each entry
//! has the bits of the single-point method it stands for (the passes call those methods).

use super::{Guideway, MeshPoint};
use crate::numerics::simd::multiversioned;

/// Where every force point falls on the mesh at one step: entry i is point i, as
/// [`Guideway::locate`] would give it (`None` on rigid ground).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PointLocations {
    /// Whether the point is on the guideway (else on rigid ground: no deflection, no load).
    on_mesh: Vec<bool>,
    span: Vec<usize>,
    particle: Vec<usize>,
    xi: Vec<f64>,
    /// Shape functions N₁…N₄, one buffer each.
    shape: [Vec<f64>; 4],
}

impl PointLocations {
    /// Buffers for `points` points (all on rigid ground until located).
    pub fn new(points: usize) -> Self {
        Self {
            on_mesh: vec![false; points],
            span: vec![0; points],
            particle: vec![0; points],
            xi: vec![0.0; points],
            shape: std::array::from_fn(|_| vec![0.0; points]),
        }
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.on_mesh.len()
    }

    /// Whether there are no points.
    pub fn is_empty(&self) -> bool {
        self.on_mesh.is_empty()
    }

    /// Point `i`, as [`Guideway::locate`] gives it.
    #[inline(always)]
    pub fn get(&self, i: usize) -> Option<MeshPoint> {
        self.on_mesh[i].then(|| self.mesh_point(i))
    }

    /// Point `i` as located (the point at x = 0 for a point on rigid ground).
    #[inline(always)]
    fn mesh_point(&self, i: usize) -> MeshPoint {
        self.first(self.len()).mesh_point(i)
    }

    /// The first `n` entries of every buffer, as slices of that length: a loop over i < n
    /// indexes them without bounds checks.
    #[inline(always)]
    fn first(&self, n: usize) -> Located<'_> {
        Located {
            on_mesh: &self.on_mesh[..n],
            span: &self.span[..n],
            particle: &self.particle[..n],
            xi: &self.xi[..n],
            shape: [
                &self.shape[0][..n],
                &self.shape[1][..n],
                &self.shape[2][..n],
                &self.shape[3][..n],
            ],
        }
    }
}

/// [`PointLocations`] cut to a common length ([`PointLocations::first`]).
struct Located<'a> {
    on_mesh: &'a [bool],
    span: &'a [usize],
    particle: &'a [usize],
    xi: &'a [f64],
    shape: [&'a [f64]; 4],
}

impl Located<'_> {
    /// Point `i` as located.
    #[inline(always)]
    fn mesh_point(&self, i: usize) -> MeshPoint {
        MeshPoint {
            span: self.span[i],
            particle: self.particle[i],
            xi: self.xi[i],
            shape: [
                self.shape[0][i],
                self.shape[1][i],
                self.shape[2][i],
                self.shape[3][i],
            ],
        }
    }
}

impl Guideway {
    /// Locates every station of `x_m` into `at` (which must have as many entries): entry i is
    /// [`locate`](Self::locate)`(x_m[i])`, bit for bit.
    pub fn locate_points(&self, x_m: &[f64], at: &mut PointLocations) {
        assert_eq!(x_m.len(), at.len(), "one location per station");
        locate_all(self.simd, self, x_m, at)
    }

    /// The deflection under every located point into `w_m` (one entry per point): entry i is
    /// [`deflection_at`](Self::deflection_at) of point i, 0 on rigid ground.
    pub fn deflections_at(&self, at: &PointLocations, w_m: &mut [f64]) {
        assert_eq!(w_m.len(), at.len(), "one deflection per point");
        deflections_all(self.simd, self, at, w_m)
    }

    /// Deflection and slope under every located point (one entry per point): entry i is
    /// [`deflection_and_slope_at`](Self::deflection_and_slope_at) of point i, (0, 0) on rigid
    /// ground.
    pub fn deflections_and_slopes_at(
        &self,
        at: &PointLocations,
        w_m: &mut [f64],
        slope: &mut [f64],
    ) {
        assert_eq!(w_m.len(), at.len(), "one deflection per point");
        assert_eq!(slope.len(), at.len(), "one slope per point");
        deflections_and_slopes_all(self.simd, self, at, w_m, slope)
    }

    /// Applies the downward force `force_n[i]` of every located point on the mesh as the point
    /// load P_y = −F ([`add_point_load_at`](Self::add_point_load_at)), in the order of the points
    /// (the order of the sums on a shared particle); points on rigid ground load nothing. One
    /// force per point.
    pub fn add_downward_forces(&mut self, at: &PointLocations, force_n: &[f64]) {
        assert_eq!(force_n.len(), at.len(), "one force per point");
        let at = at.first(at.len().min(force_n.len()));
        for (i, (&on, f)) in at.on_mesh.iter().zip(force_n).enumerate() {
            if on {
                self.add_point_load_at(at.mesh_point(i), -f);
            }
        }
    }
}

multiversioned! {
    /// [`Guideway::locate_points`] for a [`Simd`](crate::numerics::simd::Simd) level.
    fn locate_all(g: &Guideway, x_m: &[f64], at: &mut PointLocations) {
        // every buffer cut to n entries: the loop indexes them without bounds checks
        let n = x_m.len().min(at.len());
        let x_m = &x_m[..n];
        let (on_mesh, span) = (&mut at.on_mesh[..n], &mut at.span[..n]);
        let (particle, xi) = (&mut at.particle[..n], &mut at.xi[..n]);
        let [n1, n2, n3, n4] = &mut at.shape;
        let mut shape = [&mut n1[..n], &mut n2[..n], &mut n3[..n], &mut n4[..n]];
        for i in 0..n {
            let on = g.is_on_mesh(x_m[i]);
            let mp = g.locate_on_mesh(if on { x_m[i] } else { 0.0 });
            (on_mesh[i], span[i], particle[i], xi[i]) = (on, mp.span, mp.particle, mp.xi);
            for (n_k, v) in shape.iter_mut().zip(mp.shape) {
                n_k[i] = v;
            }
        }
    }
}

multiversioned! {
    /// [`Guideway::deflections_at`] for a [`Simd`](crate::numerics::simd::Simd) level.
    fn deflections_all(g: &Guideway, at: &PointLocations, w_m: &mut [f64]) {
        let at = at.first(at.len().min(w_m.len()));
        for (i, (w, &on)) in w_m.iter_mut().zip(at.on_mesh).enumerate() {
            let v = g.deflection_at(at.mesh_point(i));
            *w = if on { v } else { 0.0 };
        }
    }
}

multiversioned! {
    /// [`Guideway::deflections_and_slopes_at`] for a [`Simd`](crate::numerics::simd::Simd) level.
    fn deflections_and_slopes_all(
        g: &Guideway,
        at: &PointLocations,
        w_m: &mut [f64],
        slope: &mut [f64],
    ) {
        let at = at.first(at.len().min(w_m.len()).min(slope.len()));
        for (i, ((w, s), &on)) in w_m.iter_mut().zip(slope).zip(at.on_mesh).enumerate() {
            let (v, dv) = g.deflection_and_slope_at(at.mesh_point(i));
            (*w, *s) = if on { (v, dv) } else { (0.0, 0.0) };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::guideway::{GuidewayParams, critical_time_step_s};
    use crate::numerics::simd::Simd;

    /// Every pass equals its single-point method bit for bit, with every vector level the CPU
    /// offers: on a deformed 5-span guideway, stations on rigid ground before and after it, at
    /// span joints and element ends, and just inside both ends.
    #[test]
    fn batch_passes_equal_the_single_point_methods() {
        let p = GuidewayParams::paper002(1.0);
        let dt = 0.8 * critical_time_step_s(&p).unwrap();
        let mut g = Guideway::new(p, dt).unwrap();
        let n = g.uy.len();
        for i in 0..n {
            g.uy[i] = 1e-3 * (0.37 * i as f64).sin();
            g.beta[i] = 2e-4 * (0.91 * i as f64).cos();
        }
        let len = g.length_m();
        let mut xs = vec![-3.0, -1e-12, 0.0, 1e-12, 23.999_999, 24.0, 48.0, 61.5];
        xs.extend((0..40).map(|k| 0.013 + 2.9937 * k as f64));
        xs.extend([len.next_down(), len, len + 2.0, f64::NAN]);
        let m = xs.len();
        for simd in Simd::available() {
            g.simd = simd;
            let mut at = PointLocations::new(m);
            g.locate_points(&xs, &mut at);
            let (mut w, mut w2, mut s) = (vec![0.0; m], vec![0.0; m], vec![0.0; m]);
            g.deflections_at(&at, &mut w);
            g.deflections_and_slopes_at(&at, &mut w2, &mut s);
            for (i, &x) in xs.iter().enumerate() {
                let want = g.locate(x);
                assert_eq!(at.get(i), want, "{simd:?}: x = {x}");
                let (dw, ds) = want.map_or((0.0, 0.0), |mp| g.deflection_and_slope_at(mp));
                let w1 = want.map_or(0.0, |mp| g.deflection_at(mp));
                assert_eq!(w[i].to_bits(), w1.to_bits(), "{simd:?}: x = {x}");
                assert_eq!(w2[i].to_bits(), dw.to_bits(), "{simd:?}: x = {x}");
                assert_eq!(s[i].to_bits(), ds.to_bits(), "{simd:?}: x = {x}");
            }
            let forces: Vec<f64> = (0..m).map(|i| 1e4 * (1.0 + i as f64)).collect();
            let mut one_by_one = g.clone();
            g.add_downward_forces(&at, &forces);
            for (&x, f) in xs.iter().zip(&forces) {
                one_by_one.add_point_load(x, -f);
            }
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&g.fy), bits(&one_by_one.fy), "{simd:?}");
            assert_eq!(bits(&g.mz), bits(&one_by_one.mz), "{simd:?}");
            assert_eq!(g.active, one_by_one.active);
            assert!(g.fy.iter().any(|&f| f != 0.0));
            g.fy.fill(0.0);
            g.mz.fill(0.0);
        }
    }
}
