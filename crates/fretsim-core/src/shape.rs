//! Beam shape functions on one element, xi in [0, 1] from node A to node E.
//!
//! Bending (Hermite cubics), element length Le:
//! N1 = 1 - 3 xi^2 + 2 xi^3, N2 = Le (xi - 2 xi^2 + xi^3),
//! N3 = 3 xi^2 - 2 xi^3,     N4 = Le (-xi^2 + xi^3),
//! so that w(xi) = N1 w_A + N2 s_A + N3 w_E + N4 s_E with s = dw/dx.
//! Axial and torsion (linear): psi1 = 1 - xi, psi2 = xi.

/// Hermite bending shape functions [N1, N2, N3, N4] at `xi` (N2, N4 in m).
#[inline]
pub fn hermite(xi: f64, le: f64) -> [f64; 4] {
    let x2 = xi * xi;
    let x3 = x2 * xi;
    [
        1.0 - 3.0 * x2 + 2.0 * x3,
        le * (xi - 2.0 * x2 + x3),
        3.0 * x2 - 2.0 * x3,
        le * (-x2 + x3),
    ]
}

/// Derivatives d/dx (not d/dxi) of the Hermite functions at `xi` (1/m for
/// N1, N3; dimensionless for N2, N4).
#[inline]
pub fn hermite_dx(xi: f64, le: f64) -> [f64; 4] {
    let x2 = xi * xi;
    [
        (-6.0 * xi + 6.0 * x2) / le,
        1.0 - 4.0 * xi + 3.0 * x2,
        (6.0 * xi - 6.0 * x2) / le,
        -2.0 * xi + 3.0 * x2,
    ]
}

/// Linear shape functions [psi1, psi2] at `xi`.
#[inline]
pub fn linear(xi: f64) -> [f64; 2] {
    [1.0 - xi, xi]
}

/// Gauss-Legendre abscissae on [-1, 1], 4 points (exact to degree 7).
pub const GAUSS4_X: [f64; 4] = [
    -0.861_136_311_594_052_6,
    -0.339_981_043_584_856_26,
    0.339_981_043_584_856_26,
    0.861_136_311_594_052_6,
];
/// Gauss-Legendre weights on [-1, 1], 4 points.
pub const GAUSS4_W: [f64; 4] = [
    0.347_854_845_137_453_85,
    0.652_145_154_862_546_1,
    0.652_145_154_862_546_1,
    0.347_854_845_137_453_85,
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hermite_interpolates_nodal_values_and_slopes() {
        let le = 0.02;
        let n0 = hermite(0.0, le);
        let n1 = hermite(1.0, le);
        assert_eq!(n0, [1.0, 0.0, 0.0, 0.0]);
        assert!((n1[2] - 1.0).abs() < 1e-15 && n1[0].abs() < 1e-15);
        let d0 = hermite_dx(0.0, le);
        let d1 = hermite_dx(1.0, le);
        assert!((d0[1] - 1.0).abs() < 1e-15 && (d1[3] - 1.0).abs() < 1e-15);
        // derivative consistent with finite differences
        let xi = 0.37;
        let h = 1e-6;
        let a = hermite(xi + h, le);
        let b = hermite(xi - h, le);
        let d = hermite_dx(xi, le);
        for k in 0..4 {
            let fd = (a[k] - b[k]) / (2.0 * h * le);
            assert!((fd - d[k]).abs() < 1e-6 * (1.0 + d[k].abs()), "k={k}");
        }
    }

    #[test]
    fn gauss4_integrates_degree_seven_exactly() {
        // int_{-1}^{1} x^6 dx = 2/7
        let s: f64 = GAUSS4_X.iter().zip(GAUSS4_W).map(|(x, w)| w * x.powi(6)).sum();
        assert!((s - 2.0 / 7.0).abs() < 1e-15);
    }
}
