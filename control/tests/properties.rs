//! Property tests: on random stabilizable systems the CARE and Lyapunov solvers meet their
//! residual, symmetry and stability checks.

use control::{lyapunov, riccati};
use nalgebra::DMatrix;
use proptest::prelude::*;

// A generic random (A, B) is controllable, but the test keeps only comfortably controllable
// ones (`riccati::controllability_ratio` above 1e-3). Below that the CARE can be so
// ill-conditioned that no solver in double precision meets the 1e-10 residual: of 200,000
// systems of this kind (`cargo bench -p control --bench care_random`), 3 of the 9,834 with the
// ratio in 1e-4..1e-3 stay above it; none of the 189,098 above 1e-3 do (worst residual 2.1e-12).

fn system() -> impl Strategy<Value = (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>, DMatrix<f64>)> {
    (2usize..=6, 1usize..=3).prop_flat_map(|(n, m)| {
        (proptest::collection::vec(-2.0f64..2.0, n * n), proptest::collection::vec(-2.0f64..2.0, n * m), proptest::collection::vec(-1.0f64..1.0, n * n), proptest::collection::vec(0.1f64..10.0, m))
            .prop_map(move |(a, b, c, r)| {
                let a = DMatrix::from_row_slice(n, n, &a);
                let b = DMatrix::from_row_slice(n, m, &b);
                let c = DMatrix::from_row_slice(n, n, &c);
                let q = c.transpose() * c + DMatrix::identity(n, n) * 0.1;
                (a, b, q, DMatrix::from_diagonal(&nalgebra::DVector::from_vec(r)))
            })
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    #[test]
    fn care_meets_its_checks_on_random_systems((a, b, q, r) in system()) {
        prop_assume!(riccati::controllability_ratio(&a, &b) > 1e-3);
        let l = riccati::lqr(&a, &b, &q, &r).map_err(|e| TestCaseError::fail(format!("{e}")))?;
        prop_assert!(l.care.residual < 1e-10);
        prop_assert!(l.closed_loop_eigenvalues.iter().all(|e| e.re < 0.0));
        prop_assert!((&l.care.p - l.care.p.transpose()).norm() == 0.0);
        // P is positive definite for Q > 0.
        prop_assert!(l.care.p.clone().symmetric_eigenvalues().min() > 0.0);
    }

    #[test]
    fn lyapunov_meets_its_checks_on_random_stable_matrices((a, _b, q, _r) in system()) {
        // Shift A to be Hurwitz with a margin.
        let shift = a.complex_eigenvalues().iter().map(|e| e.re).fold(f64::NEG_INFINITY, f64::max) + 0.5;
        let a = &a - DMatrix::identity(a.nrows(), a.nrows()) * shift.max(0.0);
        let x = lyapunov::solve(&a, &q).map_err(|e| TestCaseError::fail(format!("{e}")))?;
        prop_assert!(x.residual < 1e-10);
        prop_assert!(x.x.clone().symmetric_eigenvalues().min() > 0.0);
    }
}
