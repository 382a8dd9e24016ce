//! Cubic Hermite interpolation on a beam element and consistent nodal loads
//! (model-vfife.md §2.10).
//!
//! With ξ ∈ [0, 1] the position in an element of length l_e:
//! N₁ = 1 − 3ξ² + 2ξ³, N₂ = l_e(ξ − 2ξ² + ξ³), N₃ = 3ξ² − 2ξ³, N₄ = l_e(−ξ² + ξ³).
//! u_y(x) = N₁u_yp + N₂β_p + N₃u_yq + N₄β_q; a vertical point force P_y loads the particles with
//! (N₁P_y, N₂P_y, N₃P_y, N₄P_y) on (F_y,p, M_z,p, F_y,q, M_z,q).

/// Shape-function values N₁…N₄ at ξ for element length `l_e_m`.
#[inline(always)]
pub fn shape(xi: f64, l_e_m: f64) -> [f64; 4] {
    let x2 = xi * xi;
    let x3 = x2 * xi;
    [
        1.0 - 3.0 * x2 + 2.0 * x3,
        l_e_m * (xi - 2.0 * x2 + x3),
        3.0 * x2 - 2.0 * x3,
        l_e_m * (x3 - x2),
    ]
}

/// Derivatives dN/dx = (dN/dξ)/l_e at ξ (slope weights for u_yp, β_p, u_yq, β_q); `l_e_m` is the
/// f64 length or its [`Divisor`](crate::numerics::Divisor) (the same values, bit for bit).
#[inline(always)]
pub fn shape_dx<D: Copy>(xi: f64, l_e_m: D) -> [f64; 4]
where
    f64: std::ops::Div<D, Output = f64>,
{
    let x2 = xi * xi;
    [
        (-6.0 * xi + 6.0 * x2) / l_e_m,
        1.0 - 4.0 * xi + 3.0 * x2,
        (6.0 * xi - 6.0 * x2) / l_e_m,
        3.0 * x2 - 2.0 * xi,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Hermite interpolation reproduces any cubic exactly, with its slope.
    #[test]
    fn reproduces_cubics() {
        let l = 0.7;
        let f = |x: f64| 0.3 - 1.2 * x + 0.8 * x * x - 2.1 * x * x * x;
        let df = |x: f64| -1.2 + 1.6 * x - 6.3 * x * x;
        let dofs = [f(0.0), df(0.0), f(l), df(l)];
        for k in 0..=10 {
            let xi = k as f64 / 10.0;
            let n = shape(xi, l);
            let dn = shape_dx(xi, l);
            let v: f64 = (0..4).map(|i| n[i] * dofs[i]).sum();
            let s: f64 = (0..4).map(|i| dn[i] * dofs[i]).sum();
            assert!((v - f(xi * l)).abs() < 1e-14);
            assert!((s - df(xi * l)).abs() < 1e-13);
        }
    }

    /// Consistent loads are statically equivalent: ΣF = P and the moment about p is P·x.
    #[test]
    fn consistent_load_is_statically_equivalent() {
        let l = 1.3;
        for k in 0..=8 {
            let xi = k as f64 / 8.0;
            let n = shape(xi, l);
            assert!((n[0] + n[2] - 1.0).abs() < 1e-15);
            // Moment about p (counter-clockwise +): particle moments plus F_y,q·l = P·ξl.
            assert!((n[1] + n[3] + n[2] * l - xi * l).abs() < 1e-15);
        }
    }
}
