//! Anderson acceleration of fixed-point iterations (type II, with a small Tikhonov term), used to
//! speed up the release's local–global iteration. The caller guards every accelerated step (here
//! by the release's energy) and falls back to the plain step when it does not help.

use std::collections::VecDeque;

use rayon::prelude::*;

/// Elements per block of the extrapolation (a block of every column stays in the cache).
const BLOCK: usize = 4096;

/// Iterates remembered by Anderson acceleration.
pub const ANDERSON_DEPTH: usize = 5;

/// Anderson acceleration of a fixed-point iteration `x ← G(x)`: from the last few residuals
/// `f = G(x) − x` it extrapolates `G(x) − ΔG γ` with `γ` minimising `|f − ΔF γ|`. The caller
/// guards every accelerated step by the energy and falls back to the plain one.
///
/// A step makes three passes over the vectors: the new differences, the inner products (the
/// Gram matrix of the differences is kept, so only the newest column's are computed) and the
/// extrapolation; the vectors' storage is reused from step to step.
pub struct Anderson {
    depth: usize,
    /// `f` and `g` of the last step.
    previous: Option<(Vec<f64>, Vec<f64>)>,
    /// Columns of ΔF and ΔG, oldest first.
    delta_f: VecDeque<Vec<f64>>,
    delta_g: VecDeque<Vec<f64>>,
    /// `gram[i][j] = ΔFᵢ · ΔFⱼ` for the columns kept.
    gram: VecDeque<VecDeque<f64>>,
    /// Storage of forgotten columns, and of the accelerated iterate.
    spare: Vec<Vec<f64>>,
    out: Vec<f64>,
}

impl Anderson {
    /// An accelerator that remembers the last `depth` iterates.
    pub fn new(depth: usize) -> Self {
        Self {
            depth,
            previous: None,
            delta_f: VecDeque::new(),
            delta_g: VecDeque::new(),
            gram: VecDeque::new(),
            spare: Vec::new(),
            out: Vec::new(),
        }
    }

    /// Forgets the history (after a rejected step).
    pub fn reset(&mut self) {
        self.previous = None;
        self.spare.extend(self.delta_f.drain(..).chain(self.delta_g.drain(..)));
        self.gram.clear();
    }

    /// Records `x`, `g = G(x)` and returns the accelerated next iterate (None until there is
    /// history, or when it is not finite).
    pub fn step(&mut self, x: &[f64], g: &[f64]) -> Option<&[f64]> {
        let Some((mut f, mut previous_g)) = self.previous.take() else {
            let f = g.par_iter().zip(x).map(|(a, b)| a - b).collect();
            self.previous = Some((f, g.to_vec()));
            return None;
        };
        // the storage of the column that falls out of the history, or new
        let (mut df, mut dg) = if self.delta_f.len() == self.depth {
            self.gram.pop_front();
            self.gram.iter_mut().for_each(|row| {
                row.pop_front();
            });
            (self.delta_f.pop_front().unwrap_or_default(), self.delta_g.pop_front().unwrap_or_default())
        } else {
            (self.spare.pop().unwrap_or_default(), self.spare.pop().unwrap_or_default())
        };
        df.resize(x.len(), 0.0);
        dg.resize(x.len(), 0.0);
        // Δf = f − f_prev, Δg = g − g_prev, and f, g kept for the next step, in place
        (&mut df, &mut dg, &mut f, &mut previous_g, g, x).into_par_iter().for_each(|(df, dg, pf, pg, g, x)| {
            let fe = g - x;
            *df = fe - *pf;
            *pf = fe;
            *dg = g - *pg;
            *pg = *g;
        });
        self.delta_f.push_back(df);
        self.delta_g.push_back(dg);
        let k = self.delta_f.len();
        // the newest column's inner products with every column, and every column's with f
        let columns: Vec<&[f64]> = self.delta_f.iter().map(Vec::as_slice).collect();
        let (cross, rhs) = rayon::join(|| dots(columns[k - 1], &columns), || dots(&f, &columns));
        for (row, c) in self.gram.iter_mut().zip(&cross) {
            row.push_back(*c);
        }
        self.gram.push_back(cross.into());
        self.previous = Some((f, previous_g));
        // normal equations (ΔFᵀΔF + εI) γ = ΔFᵀ f, k ≤ depth
        let mut a: Vec<Vec<f64>> = self.gram.iter().map(|row| row.iter().copied().collect()).collect();
        let trace: f64 = (0..k).map(|i| a[i][i]).sum();
        for (i, row) in a.iter_mut().enumerate() {
            row[i] += 1e-10 * trace.max(f64::MIN_POSITIVE);
        }
        let gamma = solve_dense(a, rhs)?;
        // g − ΔG γ, the columns subtracted in order, per block of elements on every thread
        let delta_g = &self.delta_g;
        self.out.clear();
        self.out.extend_from_slice(g);
        let finite = self
            .out
            .par_chunks_mut(BLOCK)
            .enumerate()
            .map(|(b, block)| {
                let at = b * BLOCK..b * BLOCK + block.len();
                for (gi, d) in gamma.iter().zip(delta_g) {
                    block.iter_mut().zip(&d[at.clone()]).for_each(|(o, d)| *o -= gi * d);
                }
                block.iter().all(|v| v.is_finite())
            })
            .reduce(|| true, |a, b| a & b);
        finite.then_some(self.out.as_slice())
    }
}

/// `a · b` for every `b` of `bs`, each summed in index order as [`Iterator::sum`] sums, in one
/// pass over `a` (the sums advance together, so they overlap).
fn dots(a: &[f64], bs: &[&[f64]]) -> Vec<f64> {
    let mut sums = vec![-0.0; bs.len()];
    for (e, x) in a.iter().enumerate() {
        for (s, b) in sums.iter_mut().zip(bs) {
            *s += x * b[e];
        }
    }
    sums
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
            x = aa.step(&x, &gx).map_or(gx, <[f64]>::to_vec);
        }
        assert!((x[0] - fixed[0]).abs() < 1e-6 && (x[1] - fixed[1]).abs() < 1e-6, "{x:?} vs {fixed:?}");
    }
}
