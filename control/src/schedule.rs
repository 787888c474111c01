//! The gain schedule: operating points over (V, h), each with its trim, linear model, LQR gain,
//! reference model and Lyapunov matrix, and their interpolation at the current X_g = (V, h).
//!
//! Design (offline, once): at every grid point that trims, X_p* and U1* from [`flight::trim`],
//! A_p, B_p from [`flight::linearize`], K_i by LQR with Bryson-rule weights, the reference model
//! A_m,i = A_p,i + B_p,i K_iᵀ (checked Hurwitz) and P_i from A_m,iᵀ P + P A_m,i = −Q.
//!
//! Interpolation (online, every tick): bilinear on cells whose four corners trimmed;
//! barycentric on the triangle of the three present corners where one is missing; outside the
//! covered region (beyond the grid, or in cells with fewer than three corners, or in the missing
//! corner of a triangle cell) the point is first moved to the nearest covered point, in grid
//! units, and reported as clamped. Inside the covered region the result is continuous: shared
//! cell edges interpolate linearly between the same two corners from either side.

use crate::error::ControlError;
use crate::lyapunov;
use crate::riccati;
use flight::linearize::OperatingPoints;
use flight::trim::TrimPoint;
use nalgebra::{Complex, DMatrix, SMatrix, SVector};
use serde::{Deserialize, Serialize};

pub type Mat5 = SMatrix<f64, 5, 5>;
pub type Mat53 = SMatrix<f64, 5, 3>;
pub type Vec5 = SVector<f64, 5>;
pub type Vec3 = SVector<f64, 3>;

/// The design weights, diagonal. Serialised with the schedule so a run is reproducible.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Weights {
    /// Bryson's rule: the largest acceptable excursion of each state [α β p q r], rad and rad/s.
    pub state_max: [f64; 5],
    /// Bryson's rule: the largest input of each channel [δa δe δr], rad (the saturation limits).
    pub input_max: [f64; 3],
    /// Diagonal of the Lyapunov Q for P (A_mᵀP + PA_m = −Q).
    pub lyapunov_q: [f64; 5],
    /// No reference-model pole may be faster than this, rad/s: at each point the input weights
    /// are raised (R = diag(ρ_a, ρ_e, ρ_r)·R_Bryson, each ρ ≥ 1 by bisection, the longitudinal
    /// and lateral blocks separately) until it holds.
    pub max_pole_rad_s: f64,
}

impl Default for Weights {
    /// Excursions α 2°, β 1°, p 10°/s, q 5°/s, r 5°/s — what a pilot would call a tight loop at
    /// q̄ of a few hundred psf; inputs at the paper's saturation limits 30°, 30°, 15°, so the
    /// design spends authority in proportion to what each channel has. Lyapunov Q = I.
    ///
    /// Bryson's weights alone put the roll and pitch-rate poles at −100 to −600 rad/s where q̄
    /// is high (2,800 psf at 5,000 ft/s and 60,000 ft): far beyond the actuators (τ = 0.05 s,
    /// 20 rad/s) and beyond RK4's stability at dt = 0.01 s. So the poles are capped at 12 rad/s
    /// (60 % of the actuator bandwidth) by raising R where needed; this also keeps the reference
    /// models of neighbouring points alike, which Assumption 3 (slowly varying P) asks for.
    fn default() -> Self {
        let d = std::f64::consts::PI / 180.0;
        Self { state_max: [2.0 * d, 1.0 * d, 10.0 * d, 5.0 * d, 5.0 * d], input_max: [30.0 * d, 30.0 * d, 15.0 * d], lyapunov_q: [1.0; 5], max_pole_rad_s: 12.0 }
    }
}

impl Weights {
    pub fn q(&self) -> Mat5 {
        Mat5::from_diagonal(&Vec5::from_iterator(self.state_max.iter().map(|m| 1.0 / (m * m))))
    }
    pub fn r(&self) -> SMatrix<f64, 3, 3> {
        SMatrix::<f64, 3, 3>::from_diagonal(&Vec3::from_iterator(self.input_max.iter().map(|m| 1.0 / (m * m))))
    }
    pub fn lyapunov(&self) -> Mat5 {
        Mat5::from_diagonal(&Vec5::from_column_slice(&self.lyapunov_q))
    }
}

/// The (V, h) grid, ascending.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Grid {
    pub velocities_fps: Vec<f64>,
    pub altitudes_ft: Vec<f64>,
}

impl Default for Grid {
    /// V 2,000–7,000 ft/s every 500, h 40,000–120,000 ft every 20,000: the paper's command
    /// (50,000 → 100,000 ft, V + 4,500 ft/s) and its three pole-plot points lie on or inside it.
    fn default() -> Self {
        Self { velocities_fps: (0..=10).map(|i| 2_000.0 + 500.0 * i as f64).collect(), altitudes_ft: (0..=4).map(|i| 40_000.0 + 20_000.0 * i as f64).collect() }
    }
}

/// One designed operating point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OperatingPoint {
    pub velocity_fps: f64,
    pub altitude_ft: f64,
    pub trim: TrimPoint,
    /// X_p* = [α β p q r] at trim.
    pub x_star: Vec5,
    /// U1* = [δa δe δr] at trim (δe is the whole trim elevator).
    pub u_star: Vec3,
    pub a: Mat5,
    pub b: Mat53,
    /// The paper's K (n×m): u = Kᵀ x.
    pub k: Mat53,
    pub a_m: Mat5,
    pub p: Mat5,
    pub eig_a: Vec<Complex<f64>>,
    pub eig_a_m: Vec<Complex<f64>>,
    pub care_residual: f64,
    pub lyapunov_residual: f64,
    /// Per-channel ρ of R = diag(ρ)·R_Bryson that met the pole cap (1 where Bryson's R did).
    pub input_scale: [f64; 3],
}

/// A grid point that did not make it into the schedule, and why.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Excluded {
    pub velocity_fps: f64,
    pub altitude_ft: f64,
    pub reason: String,
}

/// The designed schedule. It serialises exactly (serde_json's float round trip), so a schedule
/// designed once and loaded from its file gives the same numbers as a fresh design.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Schedule {
    pub grid: Grid,
    pub weights: Weights,
    /// Row-major over (altitude, velocity): index i_h · n_v + i_v.
    pub points: Vec<Option<OperatingPoint>>,
    pub excluded: Vec<Excluded>,
}

/// Everything the controller needs at the current X_g.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scheduled {
    pub x_star: Vec5,
    pub u_star: Vec3,
    pub k: Mat53,
    pub a_m: Mat5,
    pub p: Mat5,
    pub b: Mat53,
    /// X_g was outside the covered region and was moved to its nearest covered point.
    pub clamped: bool,
}

fn dyn_of<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> DMatrix<f64> {
    DMatrix::from_fn(R, C, |i, j| m[(i, j)])
}

/// Designs one point: trim, linearize, LQR, reference model, Lyapunov.
pub fn design_point(model: &dyn OperatingPoints, velocity_fps: f64, altitude_ft: f64, weights: &Weights) -> Result<OperatingPoint, String> {
    let t = model.trim_level(velocity_fps, altitude_ft).map_err(|e| e.to_string())?;
    let lin = model.linearize(&t);
    let (a, b) = (lin.a, lin.b);
    let (lqr, input_scale) = lqr_with_pole_cap(&a, &b, weights)?;
    let k = Mat53::from_fn(|i, j| lqr.k_paper[(i, j)]);
    let a_m = a + b * k.transpose();
    let lyap = lyapunov::solve(&dyn_of(&a_m), &dyn_of(&weights.lyapunov())).map_err(|e: ControlError| format!("Lyapunov: {e}"))?;
    let p = Mat5::from_fn(|i, j| lyap.x[(i, j)]);
    let w = t.state.rates_body_rad_s;
    Ok(OperatingPoint {
        velocity_fps,
        altitude_ft,
        x_star: Vec5::new(t.alpha_rad, 0.0, w.x, w.y, w.z),
        u_star: Vec3::new(0.0, t.elevator_rad, 0.0),
        trim: t,
        a,
        b,
        k,
        a_m,
        p,
        eig_a: lin.eigenvalues.clone(),
        eig_a_m: a_m.complex_eigenvalues().iter().copied().collect(),
        care_residual: lqr.care.residual,
        input_scale,
        lyapunov_residual: lyap.residual,
    })
}

/// Indices of the longitudinal (α, q) and lateral-directional (β, p, r) states.
const LONGITUDINAL: [usize; 2] = [0, 3];
const LATERAL: [usize; 3] = [1, 2, 4];

/// Fastest pole of the closed loop's longitudinal or lateral block. At a wings-level trim A_p
/// and B_p decouple (δe drives α, q; δa and δr drive β, p, r), so the block poles are the full
/// closed loop's poles.
fn fastest_in(l: &riccati::Lqr, a: &Mat5, b: &Mat53, block: &[usize]) -> f64 {
    let closed = dyn_of(a) - dyn_of(b) * &l.k_feedback;
    let sub = DMatrix::from_fn(block.len(), block.len(), |i, j| closed[(block[i], block[j])]);
    sub.complex_eigenvalues().iter().map(|e| e.norm()).fold(0.0, f64::max)
}

/// LQR with R = diag(ρ_a, ρ_e, ρ_r)·R_Bryson, each ρ as small (≥ 1, to 1 %) as keeps its block's
/// poles under the cap. A block's fastest pole falls monotonically as its ρ grows.
fn lqr_with_pole_cap(a: &Mat5, b: &Mat53, w: &Weights) -> Result<(riccati::Lqr, [f64; 3]), String> {
    let solve3 = |rho: [f64; 3]| {
        let scale = SMatrix::<f64, 3, 3>::from_diagonal(&Vec3::from_column_slice(&rho));
        riccati::lqr(&dyn_of(a), &dyn_of(b), &dyn_of(&w.q()), &dyn_of(&(w.r() * scale))).map_err(|e| format!("LQR (ρ {rho:.3?}): {e}"))
    };
    // Smallest ρ in [1, ρ_max] (bisection on log10 ρ, to 1 %) with fastest(ρ) ≤ cap.
    let cap = |f: &dyn Fn(f64) -> Result<f64, String>, rho_max: f64| -> Result<f64, String> {
        if f(1.0)? <= w.max_pole_rad_s {
            return Ok(1.0);
        }
        let top = rho_max.log10();
        let (mut lo, mut hi) = (0.0f64, 1.0f64.min(top));
        while f(10f64.powf(hi))? > w.max_pole_rad_s {
            if hi >= top {
                return Err(format!("no input weight up to {rho_max:.0e} brings the poles under {} rad/s", w.max_pole_rad_s));
            }
            (lo, hi) = (hi, (hi + 1.0).min(top));
        }
        while hi - lo > 0.004 {
            let mid = 0.5 * (lo + hi);
            if f(10f64.powf(mid))? <= w.max_pole_rad_s {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        Ok(10f64.powf(hi))
    };
    let rho_lon = cap(&|rho| Ok(fastest_in(&solve3([1.0, rho, 1.0])?, a, b, &LONGITUDINAL)), 1e12)?;
    // Aileron and rudder together first (the roll mode is what the cap binds), then the rudder
    // alone back down as far as the cap allows: its authority damps the Dutch roll.
    let rho_lat = cap(&|rho| Ok(fastest_in(&solve3([rho, rho_lon, rho])?, a, b, &LATERAL)), 1e12)?;
    let rho_rudder = cap(&|rho| Ok(fastest_in(&solve3([rho_lat, rho_lon, rho])?, a, b, &LATERAL)), rho_lat)?;
    let rho = [rho_lat, rho_lon, rho_rudder];
    Ok((solve3(rho)?, rho))
}

impl Schedule {
    /// Designs every grid point; the ones that fail are listed with the reason. The grid needs
    /// at least two strictly ascending values on each axis.
    pub fn design(model: &dyn OperatingPoints, grid: Grid, weights: Weights) -> Self {
        for axis in [&grid.velocities_fps, &grid.altitudes_ft] {
            assert!(axis.len() >= 2 && axis.windows(2).all(|w| w[1] > w[0]), "grid axis must ascend with ≥ 2 points: {axis:?}");
        }
        let mut points = Vec::new();
        let mut excluded = Vec::new();
        for &h in &grid.altitudes_ft {
            for &v in &grid.velocities_fps {
                match design_point(model, v, h, &weights) {
                    Ok(p) => points.push(Some(p)),
                    Err(reason) => {
                        excluded.push(Excluded { velocity_fps: v, altitude_ft: h, reason });
                        points.push(None);
                    }
                }
            }
        }
        Self { grid, weights, points, excluded }
    }

    pub fn kept(&self) -> impl Iterator<Item = &OperatingPoint> {
        self.points.iter().flatten()
    }

    fn at(&self, iv: usize, ih: usize) -> Option<&OperatingPoint> {
        self.points[ih * self.grid.velocities_fps.len() + iv].as_ref()
    }

    /// Grid coordinates (fractional indices) of (V, h).
    fn coordinates(&self, v: f64, h: f64) -> (f64, f64) {
        (fractional_index(&self.grid.velocities_fps, v), fractional_index(&self.grid.altitudes_ft, h))
    }

    /// Interpolation weights over the grid points at grid coordinates (x, y), or `None` where
    /// that point is not covered. Returns up to four (iv, ih, weight). A point on a cell edge
    /// belongs to every cell sharing that edge; the first that covers it is used (they agree).
    fn weights_at(&self, x: f64, y: f64) -> Option<Vec<(usize, usize, f64)>> {
        let (nv, nh) = (self.grid.velocities_fps.len(), self.grid.altitudes_ft.len());
        if !(0.0..=(nv - 1) as f64).contains(&x) || !(0.0..=(nh - 1) as f64).contains(&y) {
            return None;
        }
        let cells = |c: f64, n: usize| {
            let i = (c.floor() as usize).min(n - 2);
            if c == i as f64 && i > 0 {
                vec![i, i - 1]
            } else {
                vec![i]
            }
        };
        for &i in &cells(x, nv) {
            for &j in &cells(y, nh) {
                if let Some(w) = self.cell_weights(i, j, x - i as f64, y - j as f64) {
                    return Some(w);
                }
            }
        }
        None
    }

    /// Weights inside cell (i, j) at local coordinates (u, w) ∈ [0, 1]².
    fn cell_weights(&self, i: usize, j: usize, u: f64, w: f64) -> Option<Vec<(usize, usize, f64)>> {
        let corners = [(i, j, (1.0 - u) * (1.0 - w)), (i + 1, j, u * (1.0 - w)), (i, j + 1, (1.0 - u) * w), (i + 1, j + 1, u * w)];
        let present: Vec<bool> = corners.iter().map(|&(a, b, _)| self.at(a, b).is_some()).collect();
        match present.iter().filter(|p| **p).count() {
            4 => Some(corners.to_vec()),
            3 => {
                // Barycentric on the triangle of the three present corners (unit-square coords).
                let tri: Vec<(usize, usize, f64, f64)> = corners.iter().zip(&present).filter(|(_, p)| **p).map(|(&(a, b, _), _)| (a, b, (a - i) as f64, (b - j) as f64)).collect();
                let l = barycentric(&tri, u, w);
                (l.iter().all(|&c| c >= -1e-12)).then(|| tri.iter().zip(l).map(|(&(a, b, _, _), c)| (a, b, c.max(0.0))).collect())
            }
            _ => None,
        }
    }

    /// The nearest covered point to grid coordinates (x, y): searched over the boundaries of the
    /// covered cells and triangles.
    fn nearest_covered(&self, x: f64, y: f64) -> (f64, f64) {
        let (nv, nh) = (self.grid.velocities_fps.len(), self.grid.altitudes_ft.len());
        let mut best = (f64::INFINITY, 0.0, 0.0);
        let mut consider = |px: f64, py: f64| {
            let d = (px - x).powi(2) + (py - y).powi(2);
            if d < best.0 && self.weights_at(px, py).is_some() {
                best = (d, px, py);
            }
        };
        // Candidate points: the projection onto every grid line segment between two present
        // points, horizontal, vertical and the triangle diagonals; covered regions are unions of
        // such segments' hulls, so the nearest covered point lies on one of them.
        for ih in 0..nh {
            for iv in 0..nv {
                if self.at(iv, ih).is_none() {
                    continue;
                }
                consider(iv as f64, ih as f64);
                for (dv, dh) in [(1i64, 0i64), (0, 1), (1, 1), (1, -1)] {
                    let (jv, jh) = (iv as i64 + dv, ih as i64 + dh);
                    if jv < 0 || jh < 0 || jv >= nv as i64 || jh >= nh as i64 || self.at(jv as usize, jh as usize).is_none() {
                        continue;
                    }
                    let (ax, ay, bx, by) = (iv as f64, ih as f64, jv as f64, jh as f64);
                    let t = (((x - ax) * (bx - ax) + (y - ay) * (by - ay)) / ((bx - ax).powi(2) + (by - ay).powi(2))).clamp(0.0, 1.0);
                    consider(ax + t * (bx - ax), ay + t * (by - ay));
                }
            }
        }
        (best.1, best.2)
    }

    /// Whether anywhere is covered: a cell with at least three corners that trimmed (a point
    /// alone, or two, cover nothing to interpolate over).
    pub fn covers_anything(&self) -> bool {
        let (nv, nh) = (self.grid.velocities_fps.len(), self.grid.altitudes_ft.len());
        (0..nh).any(|ih| (0..nv).any(|iv| self.weights_at(iv as f64, ih as f64).is_some()))
    }

    /// Interpolated schedule data at X_g = (V, h).
    pub fn interpolate(&self, velocity_fps: f64, altitude_ft: f64) -> Scheduled {
        let (x, y) = self.coordinates(velocity_fps, altitude_ft);
        let (weights, clamped) = match self.weights_at(x, y) {
            Some(w) => (w, false),
            None => {
                let (cx, cy) = self.nearest_covered(x, y);
                (self.weights_at(cx, cy).expect("the nearest covered point is covered"), true)
            }
        };
        let mut s = Scheduled { x_star: Vec5::zeros(), u_star: Vec3::zeros(), k: Mat53::zeros(), a_m: Mat5::zeros(), p: Mat5::zeros(), b: Mat53::zeros(), clamped };
        for (iv, ih, w) in weights {
            let pt = self.at(iv, ih).expect("weights only name kept points");
            s.x_star += pt.x_star * w;
            s.u_star += pt.u_star * w;
            s.k += pt.k * w;
            s.a_m += pt.a_m * w;
            s.p += pt.p * w;
            s.b += pt.b * w;
        }
        s
    }

    /// The trim throttle interpolated at X_g, with the same weights as [`Schedule::interpolate`].
    pub fn interpolate_throttle(&self, velocity_fps: f64, altitude_ft: f64) -> f64 {
        let (x, y) = self.coordinates(velocity_fps, altitude_ft);
        let weights = self.weights_at(x, y).unwrap_or_else(|| {
            let (cx, cy) = self.nearest_covered(x, y);
            self.weights_at(cx, cy).expect("the nearest covered point is covered")
        });
        weights.iter().map(|&(iv, ih, w)| w * self.at(iv, ih).expect("kept").trim.throttle).sum()
    }

    /// The effective LQR weights at a point: Q, and R = diag(ρ)·R_Bryson.
    pub fn lqr_weights(&self, p: &OperatingPoint) -> (Mat5, SMatrix<f64, 3, 3>) {
        let scale = SMatrix::<f64, 3, 3>::from_diagonal(&Vec3::from_column_slice(&p.input_scale));
        (self.weights.q(), self.weights.r() * scale)
    }

    /// Whether (V, h) lies in the covered region (interpolated without clamping).
    pub fn covers(&self, velocity_fps: f64, altitude_ft: f64) -> bool {
        let (x, y) = self.coordinates(velocity_fps, altitude_ft);
        self.weights_at(x, y).is_some()
    }
}

/// Fractional index of `v` in ascending breakpoints (may be < 0 or > n − 1 outside).
fn fractional_index(points: &[f64], v: f64) -> f64 {
    let n = points.len();
    let k = points[1..n - 1].iter().position(|&p| v < p).unwrap_or(n - 2);
    k as f64 + (v - points[k]) / (points[k + 1] - points[k])
}

/// Barycentric coordinates of (u, w) in a triangle given as (_, _, x, y) vertices.
fn barycentric(tri: &[(usize, usize, f64, f64)], u: f64, w: f64) -> [f64; 3] {
    let (x1, y1) = (tri[0].2, tri[0].3);
    let (x2, y2) = (tri[1].2, tri[1].3);
    let (x3, y3) = (tri[2].2, tri[2].3);
    let det = (y2 - y3) * (x1 - x3) + (x3 - x2) * (y1 - y3);
    let l1 = ((y2 - y3) * (u - x3) + (x3 - x2) * (w - y3)) / det;
    let l2 = ((y3 - y1) * (u - x3) + (x1 - x3) * (w - y3)) / det;
    [l1, l2, 1.0 - l1 - l2]
}
