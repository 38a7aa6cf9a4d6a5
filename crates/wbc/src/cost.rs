//! The QP's cost ½ yᵀ H y + gᵀ y as tasks add to it: each task adds ½ w ‖A y − b‖² terms, w its
//! weight (set by the controller, changed at run time).

use nalgebra::DMatrix;

/// Where a task adds its terms: H and g of the QP (row-major, n × n and n), scaled by the task's
/// weight. Nothing is added while the weight is 0.
#[derive(Debug)]
pub struct Cost<'a> {
    h: &'a mut [f64],
    g: &'a mut [f64],
    n: usize,
    weight: f64,
    cols: &'a mut Vec<usize>,
}

impl<'a> Cost<'a> {
    pub(crate) fn new(
        h: &'a mut [f64],
        g: &'a mut [f64],
        n: usize,
        weight: f64,
        cols: &'a mut Vec<usize>,
    ) -> Self {
        Self {
            h,
            g,
            n,
            weight,
            cols,
        }
    }

    /// The task's weight w.
    #[must_use]
    pub fn weight(&self) -> f64 {
        self.weight
    }

    /// Adds ½ w Σ_r ρ_r (a_r q̈ − b_r)² for the rows of `a` (r × nv, on the joint accelerations),
    /// with per-row weights ρ (`row_weights`, length r).
    pub fn add_rows(&mut self, a: &DMatrix<f64>, b: &[f64], row_weights: &[f64]) {
        if self.weight == 0.0 {
            return;
        }
        let (rows, nv, n, w) = (a.nrows(), a.ncols(), self.n, self.weight);
        // Only the columns where a has an entry: a frame's Jacobian is zero off its chain.
        self.cols.clear();
        let data = a.as_slice();
        for i in 0..nv {
            if data[i * rows..(i + 1) * rows].iter().any(|&x| x != 0.0) {
                self.cols.push(i);
            }
        }
        for (ci, &i) in self.cols.iter().enumerate() {
            let col_i = &data[i * rows..(i + 1) * rows];
            for &j in &self.cols[ci..] {
                let col_j = &data[j * rows..(j + 1) * rows];
                let mut v = 0.0;
                for r in 0..rows {
                    v += col_i[r] * col_j[r] * row_weights[r];
                }
                self.h[i * n + j] += w * v;
                if j != i {
                    self.h[j * n + i] += w * v;
                }
            }
            let mut v = 0.0;
            for r in 0..rows {
                v += col_i[r] * b[r] * row_weights[r];
            }
            self.g[i] -= w * v;
        }
    }

    /// Adds ½ w ρ (y_var − target)² on one variable.
    pub fn add_entry(&mut self, var: usize, rho: f64, target: f64) {
        if self.weight == 0.0 {
            return;
        }
        self.h[var * self.n + var] += self.weight * rho;
        self.g[var] -= self.weight * rho * target;
    }

    /// Adds ½ w ρ (Σ c_i y_{v_i} − b)² for a sparse row given as (variable, coefficient) pairs.
    pub fn add_sparse_row(&mut self, row: &[(usize, f64)], b: f64, rho: f64) {
        if self.weight == 0.0 {
            return;
        }
        let (n, w) = (self.n, self.weight * rho);
        for &(i, ci) in row {
            for &(j, cj) in row {
                self.h[i * n + j] += w * ci * cj;
            }
            self.g[i] -= w * ci * b;
        }
    }
}
