//! Polynomials in x (m) with coefficients in increasing powers: the exact
//! fields and penetrations of the contact tests, and their closed-form
//! integrals.

/// Polynomial in x (m), increasing powers.
pub type Poly = Vec<f64>;

pub fn eval(p: &[f64], x: f64) -> f64 {
    p.iter().rev().fold(0.0, |s, c| s * x + c)
}

pub fn deriv(p: &[f64]) -> Poly {
    if p.len() < 2 {
        return vec![0.0];
    }
    (1..p.len()).map(|k| k as f64 * p[k]).collect()
}

pub fn mul(a: &[f64], b: &[f64]) -> Poly {
    let mut p = vec![0.0; a.len() + b.len() - 1];
    for (i, x) in a.iter().enumerate() {
        for (j, y) in b.iter().enumerate() {
            p[i + j] += x * y;
        }
    }
    p
}

pub fn add(a: &[f64], b: &[f64]) -> Poly {
    (0..a.len().max(b.len()))
        .map(|k| a.get(k).unwrap_or(&0.0) + b.get(k).unwrap_or(&0.0))
        .collect()
}

pub fn scale(a: &[f64], s: f64) -> Poly {
    a.iter().map(|x| x * s).collect()
}

/// int_a^b p dx by the antiderivative.
pub fn integral(p: &[f64], a: f64, b: f64) -> f64 {
    let anti = |x: f64| {
        p.iter()
            .enumerate()
            .map(|(k, c)| c * x.powi(k as i32 + 1) / (k as f64 + 1.0))
            .sum::<f64>()
    };
    anti(b) - anti(a)
}

/// The cubic Bezier curve of control points `p` on `[0, 1]`,
/// `(1-x)^3 p0 + 3 (1-x)^2 x p1 + 3 (1-x) x^2 p2 + x^3 p3`, in monomials.
pub fn cubic_bezier(p: [f64; 4]) -> Poly {
    vec![
        p[0],
        3.0 * (p[1] - p[0]),
        3.0 * (p[0] - 2.0 * p[1] + p[2]),
        p[3] - p[0] + 3.0 * (p[1] - p[2]),
    ]
}
