//! How often the CARE solver meets its checks on random systems of the property test's kind
//! (`cargo bench -p control --bench care_random [-- COUNT]`, default 200,000 draws): n 2–6
//! states, m 1–3 inputs, A and B uniform in ±2, Q = CᵀC + 0.1 I with C uniform in ±1, R diagonal
//! in 0.1–10; counted by how controllable (A, B) is (`riccati::controllability_ratio`: smallest
//! over largest singular value of the controllability matrix). A fixed seed: the same draws.

use nalgebra::DMatrix;

/// xorshift64: enough for test draws, and no dependency.
struct Rng(u64);

impl Rng {
    fn unit(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
}

fn main() {
    let draws: usize = std::env::args().skip(1).find_map(|a| a.parse().ok()).unwrap_or(200_000);
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    // Bands of controllability: [1e-4, 1e-3) and [1e-3, 1].
    let mut rows = [(0usize, 0usize, 0.0f64); 2];
    for _ in 0..draws {
        let n = 2 + (rng.unit() * 5.0) as usize;
        let m = 1 + (rng.unit() * 3.0) as usize;
        let a = DMatrix::from_fn(n, n, |_, _| rng.uniform(-2.0, 2.0));
        let b = DMatrix::from_fn(n, m, |_, _| rng.uniform(-2.0, 2.0));
        let c = DMatrix::from_fn(n, n, |_, _| rng.uniform(-1.0, 1.0));
        let q = c.transpose() * &c + DMatrix::identity(n, n) * 0.1;
        let r = DMatrix::from_diagonal(&nalgebra::DVector::from_fn(m, |_, _| rng.uniform(0.1, 10.0)));
        let ratio = control::riccati::controllability_ratio(&a, &b);
        let band = match ratio {
            x if x >= 1e-3 => 1,
            x if x >= 1e-4 => 0,
            _ => continue,
        };
        let row = &mut rows[band];
        row.0 += 1;
        match control::riccati::care(&a, &b, &q, &r) {
            Ok(care) => row.2 = row.2.max(care.residual),
            Err(_) => row.1 += 1,
        }
    }
    println!("{:<26} {:>9} {:>8} {:>24}", "controllability ratio", "systems", "refused", "worst accepted residual");
    for (name, (tried, refused, worst)) in ["1e-4 .. 1e-3", "1e-3 .. 1"].iter().zip(rows) {
        println!("{name:<26} {tried:>9} {refused:>8} {worst:>24.1e}");
    }
}
