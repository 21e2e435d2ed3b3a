//! A small dense linear solver (the radio fits' normal equations).

/// Solves the augmented system `a` (n rows of n + 1) by Gaussian elimination with partial
/// pivoting; `None` when singular.
#[must_use]
pub fn solve(mut a: Vec<Vec<f64>>) -> Option<Vec<f64>> {
    let n = a.len();
    for c in 0..n {
        let p = (c..n).max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))?;
        if a[p][c].abs() < 1e-9 {
            return None;
        }
        a.swap(c, p);
        let pivot = a[c].clone();
        for (r, row) in a.iter_mut().enumerate() {
            if r == c {
                continue;
            }
            let f = row[c] / pivot[c];
            if f != 0.0 {
                for (v, pv) in row.iter_mut().zip(&pivot).skip(c) {
                    *v -= f * pv;
                }
            }
        }
    }
    Some((0..n).map(|i| a[i][n] / a[i][i]).collect())
}
