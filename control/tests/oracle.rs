//! The solvers against python-control 0.10.2 / SLICOT (fixture made by
//! scripts/fixtures/care_lyap_cases.py): stable, unstable, badly scaled and X-15 cases.
//! Compared by residual, closed-loop eigenvalues and whole-matrix relative differences (entries
//! that decoupling makes zero are noise in both, so element-wise comparison would be wrong).

use control::{lyapunov, riccati};
use nalgebra::{Complex, DMatrix};
use serde_json::Value;

fn fixture() -> Value {
    let path = format!("{}/tests/fixtures/care_lyap_cases.json", env!("CARGO_MANIFEST_DIR"));
    serde_json::from_str(&std::fs::read_to_string(&path).expect("fixture")).expect("json")
}

fn matrix(v: &Value) -> DMatrix<f64> {
    let rows: Vec<Vec<f64>> = v.as_array().unwrap().iter().map(|r| r.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()).collect();
    DMatrix::from_fn(rows.len(), rows[0].len(), |i, j| rows[i][j])
}

fn eigenvalues(v: &Value) -> Vec<Complex<f64>> {
    v.as_array().unwrap().iter().map(|e| Complex::new(e["re"].as_f64().unwrap(), e["im"].as_f64().unwrap())).collect()
}

/// Largest distance from each eigenvalue to the nearest of the others, relative to its size.
fn spectra_match(ours: &[Complex<f64>], theirs: &[Complex<f64>], tol: f64) -> bool {
    ours.len() == theirs.len()
        && ours.iter().all(|a| theirs.iter().any(|b| (a - b).norm() <= tol * b.norm().max(1.0)))
        && theirs.iter().all(|b| ours.iter().any(|a| (a - b).norm() <= tol * b.norm().max(1.0)))
}

#[test]
fn care_agrees_with_python_control() {
    let fx = fixture();
    let cases = fx["care"].as_array().unwrap();
    assert!(cases.len() >= 8);
    for c in cases {
        let name = c["name"].as_str().unwrap();
        let (a, b, q, r) = (matrix(&c["a"]), matrix(&c["b"]), matrix(&c["q"]), matrix(&c["r"]));
        let l = riccati::lqr(&a, &b, &q, &r).unwrap_or_else(|e| panic!("{name}: {e}"));
        let p_ref = matrix(&c["p"]);
        let k_ref = matrix(&c["k"]);
        let dp = (&l.care.p - &p_ref).norm() / p_ref.norm();
        let dk = (&l.k_feedback - &k_ref).norm() / k_ref.norm();
        eprintln!("{name}: residual {:.1e} (python-control {:.1e}), ΔP {dp:.1e}, ΔK {dk:.1e}, {} sign iterations", l.care.residual, c["residual"].as_f64().unwrap(), l.care.sign_iterations);
        assert!(l.care.residual < 1e-10, "{name}: residual {}", l.care.residual);
        // SLICOT's P is good to ~11 digits on the worst case (its own Newton step moves it 1e-11).
        assert!(dp < 1e-9, "{name}: P differs by {dp}");
        assert!(dk < 1e-9, "{name}: K differs by {dk}");
        assert!(spectra_match(&l.closed_loop_eigenvalues, &eigenvalues(&c["closed_loop_eigenvalues"]), 1e-8), "{name}: closed-loop eigenvalues differ");
    }
}

#[test]
fn lyapunov_agrees_with_python_control() {
    let fx = fixture();
    for c in fx["lyapunov"].as_array().unwrap() {
        let name = c["name"].as_str().unwrap();
        let (a, q, x_ref) = (matrix(&c["a"]), matrix(&c["q"]), matrix(&c["x"]));
        let x = lyapunov::solve(&a, &q).unwrap_or_else(|e| panic!("{name}: {e}"));
        let dx = (&x.x - &x_ref).norm() / x_ref.norm();
        eprintln!("{name}: residual {:.1e}, ΔX {dx:.1e}", x.residual);
        assert!(x.residual < 1e-10, "{name}: residual {}", x.residual);
        assert!(dx < 1e-9, "{name}: X differs by {dx}");
    }
}
