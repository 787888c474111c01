//! The continuous algebraic Riccati equation Aᵀ P + P A − P B R⁻¹ Bᵀ P + Q = 0, and LQR.
//!
//! No Rust crate gives a CARE solver that checks its own answer and handles unstable A, so it
//! is written here, in the two classical stages:
//!
//! 1. **Matrix sign function** of the Hamiltonian H = [A, −G; −Q, −Aᵀ], G = B R⁻¹ Bᵀ, by the
//!    Newton iteration Z ← (Z/c + c Z⁻¹)/2 with determinant scaling c = |det Z|^(1/2n)
//!    (Byers 1987). It needs no eigenvectors, works for unstable A, and converges quadratically
//!    once the eigenvalues are near ±1. With W = sign(H), the stable invariant subspace
//!    [I; P] is the null space of W + I, so P solves [W₁₂; W₂₂ + I] P = −[W₁₁ + I; W₂₁]
//!    (least squares, by SVD).
//! 2. **Newton–Kleinman** refinement: K = R⁻¹BᵀP, A_c = A − BK, then P solves the Lyapunov
//!    equation A_cᵀ P + P A_c = −(Q + KᵀRK). Each step squares the error of a stabilizing P, so
//!    two steps take the sign-function answer to the working precision.
//!
//! Every solve checks itself — P symmetric, closed loop stable, relative residual below 1e-10 —
//! and reports a failed check as an error.

use crate::error::ControlError;
use crate::linalg::{check_finite, frobenius, max_real_eigenvalue, relative_asymmetry, symmetrize};
use crate::lyapunov;
use nalgebra::{Complex, DMatrix};

/// Required relative residual of the Riccati equation.
pub const RESIDUAL_LIMIT: f64 = 1e-10;
const SIGN_TOLERANCE: f64 = 1e-13;
const SIGN_MAX_ITERATIONS: usize = 100;
/// Most Newton–Kleinman refinement steps after the sign-function solution. Each is kept only
/// while it lowers the residual, and refinement stops once the residual is at round-off
/// ([`REFINED_RESIDUAL`]): well-conditioned problems take one or two steps, ill-conditioned ones
/// (a weakly controllable, weakly damped mode) more — two fixed steps left 12 of 200,000
/// random systems of the property test's kind at 1e-10 to 1e-4, this leaves 3, all with a
/// controllability ratio below 1e-3 (`cargo bench -p control --bench care_random`).
const NEWTON_KLEINMAN_STEPS: usize = 8;
/// Residual below which refinement stops.
const REFINED_RESIDUAL: f64 = 1e-14;

/// A solved CARE with its checks.
#[derive(Debug, Clone, PartialEq)]
pub struct Care {
    pub p: DMatrix<f64>,
    /// Relative residual (see [`residual`]).
    pub residual: f64,
    pub sign_iterations: usize,
}

/// An LQR design: the CARE solution and the gain in both conventions.
#[derive(Debug, Clone, PartialEq)]
pub struct Lqr {
    pub care: Care,
    /// The usual m×n gain of u = −K x: K = R⁻¹BᵀP.
    pub k_feedback: DMatrix<f64>,
    /// The paper's n×m gain of u = Kᵀ x: K = −P B R⁻¹ (so A_m = A + B Kᵀ).
    pub k_paper: DMatrix<f64>,
    /// Eigenvalues of A − B R⁻¹ Bᵀ P.
    pub closed_loop_eigenvalues: Vec<Complex<f64>>,
}

/// How controllable (A, B) is: the smallest singular value of [B AB … Aⁿ⁻¹B] over its largest
/// (0 when uncontrollable). The CARE's conditioning falls with it: see
/// `cargo bench -p control --bench care_random`.
pub fn controllability_ratio(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    let (n, m) = (a.nrows(), b.ncols());
    let mut blocks = vec![b.clone()];
    for _ in 1..n {
        let next = a * blocks.last().unwrap();
        blocks.push(next);
    }
    let c = DMatrix::from_fn(n, n * m, |i, j| blocks[j / m][(i, j % m)]);
    let s = c.singular_values();
    s.min() / s.max()
}

/// Relative residual ‖AᵀP + PA − PGP + Q‖_F / (‖AᵀP‖_F + ‖PA‖_F + ‖PGP‖_F + ‖Q‖_F).
pub fn residual(a: &DMatrix<f64>, b: &DMatrix<f64>, q: &DMatrix<f64>, r_inv: &DMatrix<f64>, p: &DMatrix<f64>) -> f64 {
    let atp = a.transpose() * p;
    let pa = p * a;
    let pgp = p * b * r_inv * b.transpose() * p;
    let res = &atp + &pa - &pgp + q;
    frobenius(&res) / (frobenius(&atp) + frobenius(&pa) + frobenius(&pgp) + frobenius(q)).max(f64::MIN_POSITIVE)
}

fn check_shapes(a: &DMatrix<f64>, b: &DMatrix<f64>, q: &DMatrix<f64>, r: &DMatrix<f64>) -> Result<(), ControlError> {
    let (n, m) = (a.nrows(), b.ncols());
    if a.ncols() != n || b.nrows() != n || q.shape() != (n, n) || r.shape() != (m, m) || n == 0 || m == 0 {
        return Err(ControlError::Dimensions(format!("A {:?}, B {:?}, Q {:?}, R {:?}: need A n×n, B n×m, Q n×n, R m×m", a.shape(), b.shape(), q.shape(), r.shape())));
    }
    for (what, m) in [("A", a), ("B", b), ("Q", q), ("R", r)] {
        check_finite(what, m)?;
    }
    for (what, m) in [("Q", q), ("R", r)] {
        let asym = relative_asymmetry(m);
        if asym > 1e-12 {
            return Err(ControlError::NotSymmetric { what, asymmetry: asym });
        }
    }
    Ok(())
}

/// ln|det M| and the inverse of a square matrix, from one LU factorization.
fn log_det_and_inverse(m: &DMatrix<f64>) -> Option<(f64, DMatrix<f64>)> {
    let lu = m.clone().lu();
    let u = lu.u();
    let log_det = u.diagonal().iter().map(|d| d.abs().ln()).sum::<f64>();
    let inv = lu.try_inverse()?;
    log_det.is_finite().then_some((log_det, inv))
}

/// sign(H) by the scaled Newton iteration; returns the sign and the iteration count.
fn matrix_sign(h: &DMatrix<f64>) -> Result<(DMatrix<f64>, usize), ControlError> {
    let n2 = h.nrows() as f64;
    let mut z = h.clone();
    let (mut change, mut previous) = (f64::INFINITY, f64::INFINITY);
    for k in 1..=SIGN_MAX_ITERATIONS {
        let (log_det, inv) = log_det_and_inverse(&z).ok_or(ControlError::Singular("Hamiltonian iterate"))?;
        // Determinant scaling speeds the first iterations; near convergence c → 1.
        let c = (log_det / n2).exp();
        let next = (&z / c + &inv * c) * 0.5;
        change = frobenius(&(&next - &z)) / frobenius(&next);
        z = next;
        if !change.is_finite() {
            break;
        }
        // Converged, or stalled at round-off after quadratic convergence (Newton–Kleinman then
        // takes P the rest of the way).
        if change <= SIGN_TOLERANCE || (change < 1e-8 && change > 0.5 * previous) {
            return Ok((z, k));
        }
        previous = change;
    }
    Err(ControlError::SignNoConvergence { iterations: SIGN_MAX_ITERATIONS, change })
}

/// Solves the CARE, stabilizing solution.
pub fn care(a: &DMatrix<f64>, b: &DMatrix<f64>, q: &DMatrix<f64>, r: &DMatrix<f64>) -> Result<Care, ControlError> {
    check_shapes(a, b, q, r)?;
    let n = a.nrows();
    let r_inv = r.clone().try_inverse().ok_or(ControlError::Singular("R"))?;
    let g = b * &r_inv * b.transpose();
    let mut h = DMatrix::<f64>::zeros(2 * n, 2 * n);
    h.view_mut((0, 0), (n, n)).copy_from(a);
    h.view_mut((0, n), (n, n)).copy_from(&(-&g));
    h.view_mut((n, 0), (n, n)).copy_from(&(-q));
    h.view_mut((n, n), (n, n)).copy_from(&(-a.transpose()));
    let (w, sign_iterations) = matrix_sign(&h)?;

    let eye = DMatrix::<f64>::identity(n, n);
    let mut lhs = DMatrix::<f64>::zeros(2 * n, n);
    lhs.view_mut((0, 0), (n, n)).copy_from(&w.view((0, n), (n, n)));
    lhs.view_mut((n, 0), (n, n)).copy_from(&(w.view((n, n), (n, n)) + &eye));
    let mut rhs = DMatrix::<f64>::zeros(2 * n, n);
    rhs.view_mut((0, 0), (n, n)).copy_from(&(-(w.view((0, 0), (n, n)) + &eye)));
    rhs.view_mut((n, 0), (n, n)).copy_from(&(-w.view((n, 0), (n, n))));
    let mut raw = lhs.svd(true, true).solve(&rhs, 1e-14).map_err(|_| ControlError::Singular("sign-function subspace"))?;

    let mut best = residual(a, b, q, &r_inv, &symmetrize(&raw));
    for _ in 0..NEWTON_KLEINMAN_STEPS {
        if best.is_finite() && best < REFINED_RESIDUAL {
            break;
        }
        let p = symmetrize(&raw);
        let k = &r_inv * b.transpose() * &p;
        let a_c = a - b * &k;
        if max_real_eigenvalue(&a_c) >= 0.0 {
            break; // not stabilizing: refinement would not converge; the checks below decide
        }
        let rhs = symmetrize(&(q + k.transpose() * r * &k));
        let next = lyapunov::solve_unchecked(&a_c, &rhs)?;
        let next_residual = residual(a, b, q, &r_inv, &symmetrize(&next));
        // Kept only if better (a NaN start is always improved on); otherwise refinement is at
        // its floor.
        if !(next_residual < best || best.is_nan()) {
            break;
        }
        (raw, best) = (next, next_residual);
    }

    // The binding checks are the symmetrized P's residual and stability; the raw asymmetry only
    // names the likelier cause when the residual fails (see `lyapunov::ASYMMETRY_LIMIT`).
    let asymmetry = relative_asymmetry(&raw);
    let p = symmetrize(&raw);
    let residual = residual(a, b, q, &r_inv, &p);
    // A NaN residual fails too.
    if residual.is_nan() || residual >= RESIDUAL_LIMIT {
        if asymmetry > lyapunov::ASYMMETRY_LIMIT {
            return Err(ControlError::NotSymmetric { what: "P", asymmetry });
        }
        return Err(ControlError::Residual { equation: "Riccati", residual, limit: RESIDUAL_LIMIT });
    }
    let max_real = max_real_eigenvalue(&(a - &g * &p));
    if max_real >= 0.0 {
        return Err(ControlError::Unstable { max_real });
    }
    Ok(Care { p, residual, sign_iterations })
}

/// The LQR gain minimizing ∫ xᵀQx + uᵀRu for ẋ = Ax + Bu.
pub fn lqr(a: &DMatrix<f64>, b: &DMatrix<f64>, q: &DMatrix<f64>, r: &DMatrix<f64>) -> Result<Lqr, ControlError> {
    let care = care(a, b, q, r)?;
    let r_inv = r.clone().try_inverse().ok_or(ControlError::Singular("R"))?;
    let k_feedback = &r_inv * b.transpose() * &care.p;
    let k_paper = -k_feedback.transpose();
    let closed_loop_eigenvalues = (a - b * &k_feedback).complex_eigenvalues().iter().copied().collect();
    Ok(Lqr { care, k_feedback, k_paper, closed_loop_eigenvalues })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn m(rows: usize, cols: usize, v: &[f64]) -> DMatrix<f64> {
        DMatrix::from_row_slice(rows, cols, v)
    }

    #[test]
    fn double_integrator_has_the_analytic_solution() {
        // P = [√3 1; 1 √3] for A = [0 1; 0 0], B = [0; 1], Q = I, R = 1.
        let l = lqr(&m(2, 2, &[0.0, 1.0, 0.0, 0.0]), &m(2, 1, &[0.0, 1.0]), &DMatrix::identity(2, 2), &m(1, 1, &[1.0])).unwrap();
        let s3 = 3f64.sqrt();
        assert!((l.care.p.clone() - m(2, 2, &[s3, 1.0, 1.0, s3])).norm() < 1e-12);
        assert!((l.k_feedback.clone() - m(1, 2, &[1.0, s3])).norm() < 1e-12);
        assert!((l.k_paper.clone() + m(2, 1, &[1.0, s3])).norm() < 1e-12);
    }

    #[test]
    fn unstable_scalar_plant() {
        // a = 1, b = 1, q = 1, r = 1: 2P − P² + 1 = 0 → P = 1 + √2, closed loop −√2.
        let l = lqr(&m(1, 1, &[1.0]), &m(1, 1, &[1.0]), &m(1, 1, &[1.0]), &m(1, 1, &[1.0])).unwrap();
        assert!((l.care.p[(0, 0)] - (1.0 + 2f64.sqrt())).abs() < 1e-13);
        assert!((l.closed_loop_eigenvalues[0].re + 2f64.sqrt()).abs() < 1e-12);
    }

    /// A random 6-state system (found by the property test in CI) whose Newton–Kleinman
    /// Lyapunov solve left P asymmetric by 8.4e-8 — round-off on an ill-conditioned operator —
    /// while the symmetrized P met the Riccati equation to 4.4e-13 and stabilized. It was refused
    /// for the asymmetry alone; it must be accepted.
    #[test]
    fn an_asymmetric_raw_solution_with_a_good_residual_is_accepted() {
        let a = DMatrix::from_column_slice(
            6,
            6,
            &[
                0.2792374022160861,
                -0.3785142554019278,
                -1.1771499638620002,
                1.994412339259703,
                0.8597839522466452,
                -0.40193320985590597,
                -0.5038970415807055,
                1.8990582327830066,
                0.9331149092332723,
                0.0,
                1.4749544206788405,
                -0.8335588859478258,
                -0.1536892209708879,
                -1.5513196586938094,
                0.0,
                0.0,
                -0.5913361857528927,
                -1.3989046667983673,
                -0.6900560144926035,
                0.508172519106616,
                0.0,
                -0.623333643818255,
                -1.4576642278730192,
                0.0,
                0.6789108956604941,
                0.0,
                0.5051677952193904,
                -1.785944002697652,
                0.8813408284115093,
                0.0,
                -0.1842212496930045,
                -0.721971318400569,
                0.2828525731279583,
                -1.2458001755571555,
                0.0,
                -0.9229819828435476,
            ],
        );
        let b = m(6, 1, &[-0.6584904558667216, -1.5546876509291063, -1.5848192736987, 0.0, 0.0, -1.8697724934251925]);
        let mut q = DMatrix::identity(6, 6) * 0.1;
        (q[(1, 1)], q[(4, 4)]) = (0.14179359583354587, 0.10695289379806634);
        let l = lqr(&a, &b, &q, &m(1, 1, &[0.1])).unwrap();
        assert!(l.care.residual < 1e-11, "{}", l.care.residual);
        assert!(l.closed_loop_eigenvalues.iter().all(|e| e.re < 0.0));
        assert!(l.care.p.clone().symmetric_eigenvalues().min() > 0.0);
    }

    #[test]
    fn unstabilizable_plant_is_an_error() {
        // The unstable mode x₂ is not reached by the input.
        let r = care(&m(2, 2, &[-1.0, 0.0, 0.0, 1.0]), &m(2, 1, &[1.0, 0.0]), &DMatrix::identity(2, 2), &m(1, 1, &[1.0]));
        assert!(r.is_err(), "{r:?}");
    }

    #[test]
    fn bad_inputs_are_typed_errors() {
        let a = DMatrix::identity(2, 2);
        assert!(matches!(care(&a, &m(3, 1, &[1.0, 0.0, 0.0]), &a, &m(1, 1, &[1.0])), Err(ControlError::Dimensions(_))));
        assert!(matches!(care(&m(2, 2, &[f64::NAN, 0.0, 0.0, 1.0]), &m(2, 1, &[1.0, 1.0]), &a, &m(1, 1, &[1.0])), Err(ControlError::NonFinite("A"))));
        assert!(matches!(care(&a, &m(2, 1, &[1.0, 1.0]), &m(2, 2, &[1.0, 2.0, 0.0, 1.0]), &m(1, 1, &[1.0])), Err(ControlError::NotSymmetric { .. })));
    }
}
