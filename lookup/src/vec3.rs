//! 3-vector and 3x3-matrix helpers of the haptic bound (fixed arrays, no
//! allocation, no panic).

/// Every component finite.
pub(crate) fn finite3(v: &[f64; 3]) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// `-v`.
pub(crate) fn neg(v: [f64; 3]) -> [f64; 3] {
    [-v[0], -v[1], -v[2]]
}

/// `a . b`.
pub(crate) fn dot(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// `|a|`.
pub(crate) fn norm(a: &[f64; 3]) -> f64 {
    libm::sqrt(dot(a, a))
}

/// `R^T v`.
pub(crate) fn rt(r: &[[f64; 3]; 3], v: &[f64; 3]) -> [f64; 3] {
    [
        r[0][0] * v[0] + r[1][0] * v[1] + r[2][0] * v[2],
        r[0][1] * v[0] + r[1][1] * v[1] + r[2][1] * v[2],
        r[0][2] * v[0] + r[1][2] * v[1] + r[2][2] * v[2],
    ]
}

/// `R v`.
pub(crate) fn rv(r: &[[f64; 3]; 3], v: &[f64; 3]) -> [f64; 3] {
    [dot(&r[0], v), dot(&r[1], v), dot(&r[2], v)]
}

/// `s v`.
pub(crate) fn scale(s: f64, v: [f64; 3]) -> [f64; 3] {
    [s * v[0], s * v[1], s * v[2]]
}

/// `v / |v|` with its length, when the length is positive and finite.
pub(crate) fn unit(v: &[f64; 3]) -> Option<([f64; 3], f64)> {
    let len = norm(v);
    (len > 0.0 && len.is_finite()).then(|| ([v[0] / len, v[1] / len, v[2] / len], len))
}
