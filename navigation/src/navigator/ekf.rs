//! The covariance of the error-state filter and its two operations, for a
//! state of nine navigation errors followed by bias states that evolve on
//! their own (first-order Gauss–Markov, redundant-IMU seed Eq. 36):
//! Φ = [[Φ_nn, Φ_nb], [0, diag(d)]]. The block form makes a propagation
//! cost 9·m² rather than (9 + m)³, which is what lets the extended
//! mechanization carry sixty bias states.

use nalgebra::{DMatrix, DVector, SMatrix};

pub(super) const NAV: usize = 9;

/// The transition and process noise of one propagation interval.
pub(super) struct Transition<'a> {
    pub phi_nn: SMatrix<f64, NAV, NAV>,
    /// 9 × m.
    pub phi_nb: DMatrix<f64>,
    pub q_nn: SMatrix<f64, NAV, NAV>,
    /// exp(−β·Δt) per bias state.
    pub decay: &'a DVector<f64>,
    /// m × m.
    pub q_bb: &'a DMatrix<f64>,
}

/// What one measurement update estimated.
pub(super) struct Correction {
    /// The error-state estimate, estimate − truth, to be removed.
    pub dx: DVector<f64>,
    /// νᵀS⁻¹ν.
    pub nis: f64,
}

#[derive(Debug, Clone)]
pub(super) struct Covariance {
    p: DMatrix<f64>,
}

impl Covariance {
    pub fn new(p0: DMatrix<f64>) -> Self {
        Self { p: p0 }
    }

    pub fn len(&self) -> usize {
        self.p.nrows()
    }

    #[cfg(test)]
    pub fn matrix(&self) -> &DMatrix<f64> {
        &self.p
    }

    pub fn nav(&self) -> SMatrix<f64, NAV, NAV> {
        self.p.fixed_view::<NAV, NAV>(0, 0).into_owned()
    }

    /// P ← Φ P Φᵀ + Q, block by block.
    pub fn propagate(&mut self, t: &Transition) {
        let n = self.p.nrows();
        let m = n - NAV;
        let p_nn = self.nav();
        let p_nb = self.p.view((0, NAV), (NAV, m)).into_owned();
        let p_bb = self.p.view((NAV, NAV), (m, m));
        let phi_nn = DMatrix::from_column_slice(NAV, NAV, t.phi_nn.as_slice());
        // X = Φ_nn P_nb + Φ_nb P_bb: the new cross block before its decay.
        let x = &phi_nn * &p_nb + &t.phi_nb * p_bb;
        let top = &phi_nn * DMatrix::from_column_slice(NAV, NAV, p_nn.as_slice()) + &t.phi_nb * p_nb.transpose();
        let new_nn = &top * phi_nn.transpose() + &x * t.phi_nb.transpose();
        for r in 0..NAV {
            for c in 0..NAV {
                self.p[(r, c)] = 0.5 * (new_nn[(r, c)] + new_nn[(c, r)]) + t.q_nn[(r, c)];
            }
        }
        for j in 0..m {
            let d = t.decay[j];
            for r in 0..NAV {
                let v = x[(r, j)] * d;
                self.p[(r, NAV + j)] = v;
                self.p[(NAV + j, r)] = v;
            }
        }
        for j in 0..m {
            for i in 0..m {
                let v = self.p[(NAV + i, NAV + j)] * t.decay[i] * t.decay[j] + t.q_bb[(i, j)];
                self.p[(NAV + i, NAV + j)] = v;
            }
        }
    }

    /// The update with y = H·δx + v, cov(v) = R: returns the estimate
    /// K·y and shrinks P (P − K S Kᵀ, symmetrised). `None`, changing
    /// nothing, when S is not positive definite.
    pub fn update(&mut self, h: &DMatrix<f64>, y: &DVector<f64>, r: &DMatrix<f64>) -> Option<Correction> {
        let pht = &self.p * h.transpose();
        let s = h * &pht + r;
        let chol = s.clone().cholesky()?;
        let s_inv_y = chol.solve(y);
        let nis = y.dot(&s_inv_y);
        // K = P Hᵀ S⁻¹; K S Kᵀ = P Hᵀ S⁻¹ H P.
        let kt = chol.solve(&pht.transpose());
        let dx = &pht * &s_inv_y;
        self.p -= &pht * kt;
        let sym = (&self.p + self.p.transpose()) * 0.5;
        self.p = sym;
        Some(Correction { dx, nis })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The block propagation is Φ P Φᵀ + Q of the full matrices.
    #[test]
    fn block_propagation_equals_the_dense_product() {
        let m = 4;
        let n = NAV + m;
        let a = DMatrix::from_fn(n, n, |r, c| ((r * 7 + c * 3) % 11) as f64 * 0.1 - 0.4);
        let p0 = &a * a.transpose() + DMatrix::identity(n, n);
        let phi_nn = SMatrix::<f64, NAV, NAV>::from_fn(|r, c| if r == c { 1.0 } else { 0.01 * (r + 2 * c) as f64 });
        let phi_nb = DMatrix::from_fn(NAV, m, |r, c| 0.02 * (r as f64 - c as f64));
        let decay = DVector::from_fn(m, |i, _| 0.9 - 0.1 * i as f64);
        let q_bb = DMatrix::from_fn(m, m, |r, c| if r == c { 0.3 } else { 0.05 });
        let q_nn = SMatrix::<f64, NAV, NAV>::identity() * 0.2;
        let mut cov = Covariance::new(p0.clone());
        cov.propagate(&Transition { phi_nn, phi_nb: phi_nb.clone(), q_nn, decay: &decay, q_bb: &q_bb });

        let mut phi = DMatrix::zeros(n, n);
        phi.view_mut((0, 0), (NAV, NAV)).copy_from(&phi_nn);
        phi.view_mut((0, NAV), (NAV, m)).copy_from(&phi_nb);
        for i in 0..m {
            phi[(NAV + i, NAV + i)] = decay[i];
        }
        let mut q = DMatrix::zeros(n, n);
        q.view_mut((0, 0), (NAV, NAV)).copy_from(&q_nn);
        q.view_mut((NAV, NAV), (m, m)).copy_from(&q_bb);
        let dense = &phi * p0 * phi.transpose() + q;
        assert!((cov.matrix() - &dense).abs().max() < 1e-12, "{}", (cov.matrix() - dense).abs().max());
    }

    /// A scalar closed form: prior σ² = 4, measurement σ² = 1 of the state
    /// itself: posterior 0.8, gain 0.8, NIS y²/5.
    #[test]
    fn a_scalar_update_is_the_textbook_one() {
        let n = NAV + 1;
        let mut cov = Covariance::new(DMatrix::identity(n, n) * 4.0);
        let mut h = DMatrix::zeros(1, n);
        h[(0, 2)] = 1.0;
        let c = cov.update(&h, &DVector::from_element(1, 2.0), &DMatrix::identity(1, 1)).unwrap();
        assert!((c.dx[2] - 1.6).abs() < 1e-12);
        assert!((c.nis - 0.8).abs() < 1e-12);
        assert!((cov.matrix()[(2, 2)] - 0.8).abs() < 1e-12);
        assert_eq!(cov.matrix()[(3, 3)], 4.0);
    }
}
