//! Anderson acceleration of fixed-point iterations (type II, with a small Tikhonov term), used to
//! speed up the release's local–global iteration. The caller guards every accelerated step (here
//! by the release's energy) and falls back to the plain step when it does not help.

/// Iterates remembered by Anderson acceleration.
pub const ANDERSON_DEPTH: usize = 5;

/// Anderson acceleration of a fixed-point iteration `x ← G(x)`: from the last few residuals
/// `f = G(x) − x` it extrapolates `G(x) − ΔG γ` with `γ` minimising `|f − ΔF γ|`. The caller
/// guards every accelerated step by the energy and falls back to the plain one.
pub struct Anderson {
    depth: usize,
    previous: Option<(Vec<f64>, Vec<f64>)>,
    delta_f: Vec<Vec<f64>>,
    delta_g: Vec<Vec<f64>>,
}

impl Anderson {
    /// An accelerator that remembers the last `depth` iterates.
    pub fn new(depth: usize) -> Self {
        Self { depth, previous: None, delta_f: Vec::new(), delta_g: Vec::new() }
    }

    /// Forgets the history (after a rejected step).
    pub fn reset(&mut self) {
        self.previous = None;
        self.delta_f.clear();
        self.delta_g.clear();
    }

    /// Records `x`, `g = G(x)` and returns the accelerated next iterate (None until there is
    /// history).
    pub fn step(&mut self, x: &[f64], g: &[f64]) -> Option<Vec<f64>> {
        let f: Vec<f64> = g.iter().zip(x).map(|(a, b)| a - b).collect();
        if let Some((pf, pg)) = self.previous.take() {
            self.delta_f.push(f.iter().zip(&pf).map(|(a, b)| a - b).collect());
            self.delta_g.push(g.iter().zip(&pg).map(|(a, b)| a - b).collect());
            if self.delta_f.len() > self.depth {
                self.delta_f.remove(0);
                self.delta_g.remove(0);
            }
        }
        self.previous = Some((f.clone(), g.to_vec()));
        let k = self.delta_f.len();
        if k == 0 {
            return None;
        }
        // normal equations (ΔFᵀΔF + εI) γ = ΔFᵀ f, k ≤ depth
        let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
        let mut a = vec![vec![0.0; k]; k];
        let mut rhs = vec![0.0; k];
        for i in 0..k {
            for j in 0..=i {
                let v = dot(&self.delta_f[i], &self.delta_f[j]);
                a[i][j] = v;
                a[j][i] = v;
            }
            rhs[i] = dot(&self.delta_f[i], &f);
        }
        let trace: f64 = (0..k).map(|i| a[i][i]).sum();
        for (i, row) in a.iter_mut().enumerate() {
            row[i] += 1e-10 * trace.max(f64::MIN_POSITIVE);
        }
        let gamma = solve_dense(a, rhs)?;
        let mut out = g.to_vec();
        for (i, gi) in gamma.iter().enumerate() {
            for (o, d) in out.iter_mut().zip(&self.delta_g[i]) {
                *o -= gi * d;
            }
        }
        out.iter().all(|v| v.is_finite()).then_some(out)
    }
}

/// Gaussian elimination with partial pivoting for a small dense system.
pub fn solve_dense(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Option<Vec<f64>> {
    let n = b.len();
    for c in 0..n {
        let p = (c..n).max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))?;
        if a[p][c].abs() < 1e-300 {
            return None;
        }
        a.swap(c, p);
        b.swap(c, p);
        for r in c + 1..n {
            let f = a[r][c] / a[c][c];
            for k in c..n {
                a[r][k] -= f * a[c][k];
            }
            b[r] -= f * b[c];
        }
    }
    let mut x = vec![0.0; n];
    for r in (0..n).rev() {
        let s: f64 = (r + 1..n).map(|k| a[r][k] * x[k]).sum();
        x[r] = (b[r] - s) / a[r][r];
    }
    Some(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn anderson_solves_a_linear_fixed_point_in_a_few_steps() {
        // x ← A x + b with a slow contraction: plain iteration needs hundreds of steps
        let g = |x: &[f64]| vec![0.99 * x[0] + 0.01 * x[1] + 1.0, 0.02 * x[0] + 0.97 * x[1] - 2.0];
        let fixed = solve_dense(vec![vec![0.01, -0.01], vec![-0.02, 0.03]], vec![1.0, -2.0]).unwrap();
        let mut aa = Anderson::new(ANDERSON_DEPTH);
        let mut x = vec![0.0, 0.0];
        for _ in 0..4 {
            let gx = g(&x);
            x = aa.step(&x, &gx).unwrap_or(gx);
        }
        assert!((x[0] - fixed[0]).abs() < 1e-6 && (x[1] - fixed[1]).abs() < 1e-6, "{x:?} vs {fixed:?}");
    }
}
