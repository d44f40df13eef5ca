//! Small dense Cholesky on fixed arrays (fast without optimisation too).

/// Factors the leading `n × n` block of the symmetric matrix `a` in place into
/// its lower Cholesky factor `L` (`a = L Lᵀ`), reading only its lower triangle.
/// False if not positive definite.
pub(crate) fn cholesky<const N: usize>(a: &mut [[f64; N]; N], n: usize) -> bool {
    for j in 0..n {
        let d = a[j][j] - dot(&a[j][..j], &a[j][..j]);
        if !(d > 0.0 && d.is_finite()) {
            return false;
        }
        let d = d.sqrt();
        a[j][j] = d;
        for i in j + 1..n {
            a[i][j] = (a[i][j] - dot(&a[i][..j], &a[j][..j])) / d;
        }
    }
    true
}

/// Solves `L Lᵀ x = b` in place in the leading `n` entries of `b`, with `l`
/// from [`cholesky`].
pub(crate) fn solve<const N: usize>(l: &[[f64; N]; N], n: usize, b: &mut [f64; N]) {
    for i in 0..n {
        b[i] = (b[i] - dot(&l[i][..i], &b[..i])) / l[i][i];
    }
    for i in (0..n).rev() {
        let tail: f64 = l[i + 1..n].iter().zip(&b[i + 1..n]).map(|(row, x)| row[i] * x).sum();
        b[i] = (b[i] - tail) / l[i][i];
    }
}

/// `a · b` over the shorter of the two.
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}
