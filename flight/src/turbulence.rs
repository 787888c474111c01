//! Atmospheric turbulence and discrete gusts: the air's own motion, which the aerodynamics see.
//!
//! The aircraft flies through a field of air moving with velocity w_g (body axes, ft/s) and
//! rotating, in effect, at p_g q_g r_g (rad/s). The forces depend on the motion *relative to the
//! air*: the aerodynamics take α, β and airspeed from v − w_g and the rotary derivatives from
//! (p − p_g, q − q_g, r − r_g) ([`crate::X15::step_in`]). The equations of motion keep the
//! inertial velocity and rates.
//!
//! ## Continuous turbulence: the Dryden form of MIL-F-8785C
//!
//! MIL-F-8785C §3.7.2 (repeated in MIL-HDBK-1797 and NASA CR-1998-206937, Yeager) gives the
//! spectra of a frozen, Gaussian, isotropic field flown through at airspeed V, in spatial
//! frequency Ω (rad/ft), one-sided (∫₀^∞ Φ dΩ = σ²):
//!
//! ```text
//! Φ_u(Ω) = σ_u² (2L_u/π) / (1 + (L_u Ω)²)
//! Φ_v(Ω) = σ_v² (L_v/π) (1 + 3(L_v Ω)²) / (1 + (L_v Ω)²)²          Φ_w: the same in w
//! Φ_p(Ω) = (σ_w²/L_w) · 0.8 (π L_w / 4b)^⅓ / (1 + (4bΩ/π)²)
//! Φ_q(Ω) = Ω² / (1 + (4bΩ/π)²) · Φ_w(Ω)
//! Φ_r(Ω) = Ω² / (1 + (3bΩ/π)²) · Φ_v(Ω)
//! ```
//!
//! with b the span; in time, ω = VΩ and Φ(ω) = Φ(Ω)/V. Scale lengths and intensities by
//! altitude h (ft), MIL-F-8785C §3.7.2.1–3:
//! - h ≤ 1,000 ft: L_w = h, L_u = L_v = h/(0.177 + 0.000823h)^1.2; σ_w = 0.1·W₂₀ (wind at 20 ft),
//!   σ_u = σ_v = σ_w/(0.177 + 0.000823h)^0.4 (h held at 10 ft or more);
//! - 1,000–2,000 ft: L and σ linear in h between the two models;
//! - above 2,000 ft (isotropic): L_u = L_v = L_w = 1,750 ft, σ_u = σ_v = σ_w from the
//!   probability-of-exceedance chart ([`HIGH_ALTITUDE_SIGMA_FPS`]), or given directly.
//!
//! The rotary gusts follow Etkin's definitions, p_g = ∂w_g/∂y, q_g = −∂w_g/∂x, r_g = ∂v_g/∂x
//! (the rates at which the air's velocity varies across the airframe, seen as rates of the
//! aircraft relative to the air); in a frozen field ∂/∂x = (1/V) d/dt, so q_g is the filtered
//! −ẇ_g/V and r_g the filtered v̇_g/V, and the spectra above are those of these signals.
//!
//! ## How it is generated: exact discretization of the shaping filters
//!
//! Each component is white noise through a shaping filter whose output has the spectrum above.
//! Written in distance flown over the scale length, ξ = x/L (so dξ = V dt/L), the filters have
//! unit output variance and constants that depend on altitude only:
//! - u: ż = −z + √2 n (a Gauss–Markov process, R(ξ) = e^{−|ξ|});
//! - v (and w): ż₁ = −z₁ + n, ż₂ = z₁ − z₂, y = √3 z₁ + (1 − √3) z₂, whose spectrum is
//!   (1/π)(1 + 3Ω²)/(1 + Ω²)² — Dryden's — with a third state ż₃ = (ẏ − z₃)/c for the rotary
//!   gust r_g = (σ_v/L_v) z₃ (q_g = −(σ_w/L_w) z₃), c = 3b/(πL_v) (4b/(πL_w) for q);
//! - p: a Gauss–Markov process of correlation 4b/(πL_w) and variance ∫Φ_p.
//!
//! Each tick the filters advance by h = V·dt/L with the exact discrete equivalent (Van Loan:
//! the transition e^{Ah} and the covariance of the noise it accumulates,
//! Q_d = ∫₀^h e^{As} B Bᵀ e^{Aᵀs} ds), so the samples have the Dryden variance and
//! autocorrelation exactly at any dt, also where q_g's and r_g's correlation (4b/πV ≈ 5 ms at
//! Mach 6) is shorter than a tick. The filters start in their stationary distribution. (JSBSim's
//! FGWinds offers forward-Euler and Tustin forms instead, which need dt ≪ L/V.) The field is
//! sampled once a tick and held over the integration step.
//!
//! Seeded: one ChaCha8 stream, eight normal draws a tick in a fixed order, whatever the
//! intensity or the window — the same seed gives the same field.
//!
//! ## Discrete gusts
//!
//! The "1 − cosine" shape of MIL-F-8785C §3.7.3 (and FAR 25.341), in distance x flown since the
//! gust began: v_m/2·(1 − cos(πx/d_m)) over the build-up length d_m, then v_m for `hold_ft`, then
//! back down the same way. A discrete gust is a velocity along one body axis (as the standards
//! and JSBSim's cosine gust give it).

use nalgebra::{SMatrix, SVector, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

/// The air's motion at the aircraft, body axes: what the aerodynamics subtract.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wind {
    /// Velocity of the air, ft/s (u_g, v_g, w_g; positive w_g moves the air down the body z axis,
    /// so an up-gust is a negative w_g and raises α).
    pub velocity_body_fps: Vector3<f64>,
    /// Rotary gusts p_g, q_g, r_g, rad/s.
    pub rates_body_rad_s: Vector3<f64>,
}

impl Wind {
    /// Still air: subtracting it changes nothing, to the bit.
    pub const CALM: Wind = Wind { velocity_body_fps: Vector3::new(0.0, 0.0, 0.0), rates_body_rad_s: Vector3::new(0.0, 0.0, 0.0) };
}

/// Probability-of-exceedance curves of MIL-F-8785C's high-altitude intensity chart (fig. 7,
/// p. 49), in the order of [`HIGH_ALTITUDE_SIGMA_FPS`]'s rows. The specification calls 10⁻² light,
/// 10⁻³ moderate and 10⁻⁵ severe.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Exceedance {
    P2e1,
    P1e1,
    P1e2,
    P1e3,
    P1e4,
    P1e5,
    P1e6,
}

impl Exceedance {
    pub const ALL: [Exceedance; 7] = [Exceedance::P2e1, Exceedance::P1e1, Exceedance::P1e2, Exceedance::P1e3, Exceedance::P1e4, Exceedance::P1e5, Exceedance::P1e6];
    pub const LIGHT: Exceedance = Exceedance::P1e2;
    pub const MODERATE: Exceedance = Exceedance::P1e3;
    pub const SEVERE: Exceedance = Exceedance::P1e5;

    /// The probability the curve stands for.
    pub fn probability(self) -> f64 {
        [2e-1, 1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6][self as usize]
    }

    /// The curve of a probability, if the chart has one.
    pub fn of(probability: f64) -> Option<Self> {
        Self::ALL.into_iter().find(|e| e.probability() == probability)
    }

    /// The wind at 20 ft that MIL-F-8785C pairs with the light, moderate and severe levels for
    /// the low-altitude model (15, 30 and 45 kt), ft/s.
    pub fn wind_20ft_fps(self) -> Option<f64> {
        use crate::units::FPS_PER_KT;
        match self {
            Exceedance::P1e2 => Some(15.0 * FPS_PER_KT),
            Exceedance::P1e3 => Some(30.0 * FPS_PER_KT),
            Exceedance::P1e5 => Some(45.0 * FPS_PER_KT),
            _ => None,
        }
    }
}

/// Altitudes of the high-altitude chart, ft.
pub const HIGH_ALTITUDE_FT: [f64; 12] = [500.0, 1750.0, 3750.0, 7500.0, 15000.0, 25000.0, 35000.0, 45000.0, 55000.0, 65000.0, 75000.0, 80000.0];

/// σ (ft/s) against altitude on each probability-of-exceedance curve of MIL-F-8785C fig. 7
/// (p. 49), rows as [`Exceedance::ALL`], columns as [`HIGH_ALTITUDE_FT`]; the digitization
/// JSBSim's FGWinds uses. The chart stops at 80,000 ft; above it the 80,000 ft value is held.
pub const HIGH_ALTITUDE_SIGMA_FPS: [[f64; 12]; 7] = [
    [3.2, 2.2, 1.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [4.2, 3.6, 3.3, 1.6, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [6.6, 6.9, 7.4, 6.7, 4.6, 2.7, 0.4, 0.0, 0.0, 0.0, 0.0, 0.0],
    [8.6, 9.6, 10.6, 10.1, 8.0, 6.6, 5.0, 4.2, 2.7, 0.0, 0.0, 0.0],
    [11.8, 13.0, 16.0, 15.1, 11.6, 9.7, 8.1, 8.2, 7.9, 4.9, 3.2, 2.1],
    [15.6, 17.6, 23.0, 23.6, 22.1, 20.0, 16.0, 15.1, 12.1, 7.9, 6.2, 5.1],
    [18.7, 21.5, 28.4, 30.2, 30.7, 31.0, 25.2, 23.1, 17.5, 10.7, 8.4, 7.2],
];

/// σ of a chart curve at an altitude: linear between the chart's altitudes, held outside.
pub fn high_altitude_sigma_fps(level: Exceedance, altitude_ft: f64) -> f64 {
    let row = &HIGH_ALTITUDE_SIGMA_FPS[level as usize];
    let a = &HIGH_ALTITUDE_FT;
    if altitude_ft <= a[0] {
        return row[0];
    }
    for k in 1..a.len() {
        if altitude_ft <= a[k] {
            let f = (altitude_ft - a[k - 1]) / (a[k] - a[k - 1]);
            return row[k - 1] + f * (row[k] - row[k - 1]);
        }
    }
    row[a.len() - 1]
}

/// How strong the continuous turbulence is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Intensity {
    /// σ_u, σ_v, σ_w in ft/s at every altitude (scale lengths still by altitude).
    Sigma([f64; 3]),
    /// A curve of the high-altitude chart; below 2,000 ft the low-altitude model with the wind
    /// at 20 ft `wind_20ft_fps` (MIL-F-8785C's pairing for light, moderate and severe when None).
    Exceedance { level: Exceedance, wind_20ft_fps: Option<f64> },
}

/// The high-altitude (isotropic) scale length, ft (MIL-F-8785C §3.7.2.1).
pub const HIGH_ALTITUDE_SCALE_FT: f64 = 1750.0;

/// Scale lengths and intensities at an altitude: (L_u, L_v, L_w) ft and (σ_u, σ_v, σ_w) ft/s.
/// The low-altitude model needs a wind at 20 ft; without one (a chart level with no pairing)
/// the 2,000 ft intensities are held below 2,000 ft.
pub fn scales_and_intensities(intensity: &Intensity, altitude_ft: f64) -> ([f64; 3], [f64; 3]) {
    let h = altitude_ft.max(10.0);
    let low = |h: f64| {
        let s = 0.177 + 0.000823 * h;
        let l_uv = h / s.powf(1.2);
        ([l_uv, l_uv, h], 1.0 / s.powf(0.4))
    };
    let lengths = if h <= 1000.0 {
        low(h).0
    } else if h <= 2000.0 {
        let l = 1000.0 + (h - 1000.0) / 1000.0 * (HIGH_ALTITUDE_SCALE_FT - 1000.0);
        [l, l, l]
    } else {
        [HIGH_ALTITUDE_SCALE_FT; 3]
    };
    let sigmas = match *intensity {
        Intensity::Sigma(s) => s,
        Intensity::Exceedance { level, wind_20ft_fps } => {
            let high = |h: f64| high_altitude_sigma_fps(level, h);
            match wind_20ft_fps.or(level.wind_20ft_fps()) {
                Some(w20) if h <= 1000.0 => {
                    let sigma_w = 0.1 * w20;
                    let ratio = low(h).1;
                    [sigma_w * ratio, sigma_w * ratio, sigma_w]
                }
                Some(w20) if h <= 2000.0 => {
                    let f = (h - 1000.0) / 1000.0;
                    let s = 0.1 * w20 + f * (high(2000.0) - 0.1 * w20);
                    [s, s, s]
                }
                _ => [high(h.max(2000.0)); 3],
            }
        }
    };
    (lengths, sigmas)
}

/// Variance of p_g for σ_w = 1 ft/s: ∫₀^∞ Φ_p dΩ = 0.8 π² (πL_w/4b)^⅓ / (8 b L_w), (rad/s)² per (ft/s)².
fn roll_gust_variance(l_w: f64, span_ft: f64) -> f64 {
    use std::f64::consts::PI;
    0.8 * PI * PI * (PI * l_w / (4.0 * span_ft)).cbrt() / (8.0 * span_ft * l_w)
}

type M3 = SMatrix<f64, 3, 3>;
type V3 = SVector<f64, 3>;

/// A three-state shaping filter in ξ = x/L: a Dryden lateral or vertical velocity (unit
/// variance, y = √3 z₁ + (1 − √3) z₂) and its rotary gust z₃ (the filtered dy/dξ, time
/// constant `c` in ξ).
fn dryden_pair(c: f64) -> (M3, V3) {
    let s3 = 3f64.sqrt();
    #[rustfmt::skip]
    let a = M3::new(
        -1.0, 0.0, 0.0,
        1.0, -1.0, 0.0,
        (1.0 - 2.0 * s3) / c, -(1.0 - s3) / c, -1.0 / c,
    );
    (a, V3::new(1.0, 0.0, s3 / c))
}

/// The velocity output of a [`dryden_pair`] state.
fn dryden_velocity(z: &V3) -> f64 {
    let s3 = 3f64.sqrt();
    s3 * z[0] + (1.0 - s3) * z[1]
}

/// The exact discrete equivalent over a step h of ż = A z + B n (n unit white noise): the
/// transition e^{Ah} and a square root S of the accumulated noise's covariance (S Sᵀ = Q_d),
/// by Van Loan's block exponential.
fn discretize(a: &M3, b: &V3, h: f64) -> (M3, M3) {
    let mut m = SMatrix::<f64, 6, 6>::zeros();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&(-a * h));
    m.fixed_view_mut::<3, 3>(0, 3).copy_from(&(b * b.transpose() * h));
    m.fixed_view_mut::<3, 3>(3, 3).copy_from(&(a.transpose() * h));
    let e = m.exp();
    let phi: M3 = e.fixed_view::<3, 3>(3, 3).transpose();
    let q = phi * e.fixed_view::<3, 3>(0, 3);
    (phi, covariance_root(&(0.5 * (q + q.transpose()))))
}

/// A square root of a symmetric positive semi-definite matrix: Cholesky, or, where rounding
/// leaves it not quite positive definite (a short step makes Q_d nearly singular), the
/// symmetric eigendecomposition with negative rounding clamped to zero.
fn covariance_root(q: &M3) -> M3 {
    if let Some(c) = q.cholesky() {
        return c.l();
    }
    let e = q.symmetric_eigen();
    let root = e.eigenvalues.map(|l| l.max(0.0).sqrt());
    e.eigenvectors * M3::from_diagonal(&root)
}

/// The stationary covariance P of ż = A z + B n: A P + P Aᵀ + B Bᵀ = 0 (a Kronecker solve).
fn stationary_covariance(a: &M3, b: &V3) -> M3 {
    let i = M3::identity();
    let mut k = SMatrix::<f64, 9, 9>::zeros();
    for r in 0..3 {
        for s in 0..3 {
            // vec(A P) = (I ⊗ A) vec P, vec(P Aᵀ) = (A ⊗ I) vec P (column-major vec).
            k.fixed_view_mut::<3, 3>(3 * s, 3 * r).copy_from(&(a * i[(s, r)] + i * a[(s, r)]));
        }
    }
    let rhs = -(b * b.transpose());
    let x = k.lu().solve(&SVector::<f64, 9>::from_column_slice(rhs.as_slice())).expect("a stable filter has a unique stationary covariance");
    let p = M3::from_column_slice(x.as_slice());
    0.5 * (p + p.transpose())
}

/// One standard normal draw.
fn normal(rng: &mut ChaCha8Rng) -> f64 {
    StandardNormal.sample(rng)
}

/// One draw of a three-vector of standard normals.
fn normals3(rng: &mut ChaCha8Rng) -> V3 {
    V3::new(normal(rng), normal(rng), normal(rng))
}

/// The continuous-turbulence settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DrydenConfig {
    pub intensity: Intensity,
    pub seed: u64,
    /// Wing span, ft (the rotary gusts' scale).
    pub span_ft: f64,
    /// Simulation time from which and until which the turbulence acts, s (the field is generated
    /// from the start either way, so the window does not change the draws).
    pub start_s: f64,
    pub end_s: Option<f64>,
}

/// The Dryden field as the aircraft meets it: the filters' states and the random stream.
pub struct Dryden {
    config: DrydenConfig,
    rng: ChaCha8Rng,
    /// u, p: unit-variance Gauss–Markov states.
    u: f64,
    p: f64,
    /// (v, r) and (w, q): three-state filters.
    v: V3,
    w: V3,
}

impl Dryden {
    /// The field at the start, drawn from the filters' stationary distribution at the altitude
    /// `altitude_ft` (its scale lengths fix the rotary filters' constants).
    pub fn new(config: DrydenConfig, altitude_ft: f64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
        let (l, _) = scales_and_intensities(&config.intensity, altitude_ft);
        let (ar, br) = dryden_pair(3.0 * config.span_ft / (std::f64::consts::PI * l[1]));
        let (aq, bq) = dryden_pair(4.0 * config.span_ft / (std::f64::consts::PI * l[2]));
        let u = normal(&mut rng);
        let p = normal(&mut rng);
        let v = covariance_root(&stationary_covariance(&ar, &br)) * normals3(&mut rng);
        let w = covariance_root(&stationary_covariance(&aq, &bq)) * normals3(&mut rng);
        Self { config, rng, u, p, v, w }
    }

    /// The gusts at this tick (time `t_s`, airspeed `velocity_fps`, altitude `altitude_ft`),
    /// then the filters advanced over `dt_s` at that speed.
    pub fn step(&mut self, t_s: f64, velocity_fps: f64, altitude_ft: f64, dt_s: f64) -> Wind {
        let (l, sigma) = scales_and_intensities(&self.config.intensity, altitude_ft);
        let b = self.config.span_ft;
        let pi = std::f64::consts::PI;
        let sigma_p = sigma[2] * roll_gust_variance(l[2], b).sqrt();
        let active = t_s >= self.config.start_s && self.config.end_s.is_none_or(|e| t_s < e);
        // `+ 0.0` turns a −0 (zero intensity times a negative state) into +0, so that a zero
        // field subtracts to nothing, bit for bit.
        let on = if active { 1.0 } else { 0.0 };
        let g = |x: f64| on * x + 0.0;
        let wind = Wind {
            velocity_body_fps: Vector3::new(g(sigma[0] * self.u), g(sigma[1] * dryden_velocity(&self.v)), g(sigma[2] * dryden_velocity(&self.w))),
            rates_body_rad_s: Vector3::new(g(sigma_p * self.p), g(-sigma[2] / l[2] * self.w[2]), g(sigma[1] / l[1] * self.v[2])),
        };

        let distance = velocity_fps.max(0.0) * dt_s;
        let a_u = (-distance / l[0]).exp();
        self.u = a_u * self.u + (1.0 - a_u * a_u).sqrt() * normal(&mut self.rng);
        let c_q = 4.0 * b / (pi * l[2]);
        let a_p = (-distance / (l[2] * c_q)).exp();
        self.p = a_p * self.p + (1.0 - a_p * a_p).sqrt() * normal(&mut self.rng);
        let (ar, br) = dryden_pair(3.0 * b / (pi * l[1]));
        let (phi, root) = discretize(&ar, &br, distance / l[1]);
        self.v = phi * self.v + root * normals3(&mut self.rng);
        let (aq, bq) = dryden_pair(c_q);
        let (phi, root) = discretize(&aq, &bq, distance / l[2]);
        self.w = phi * self.w + root * normals3(&mut self.rng);
        wind
    }
}

/// A body axis, for a discrete gust.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Axis {
    U,
    V,
    W,
}

/// One "1 − cosine" gust.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DiscreteGust {
    pub start_s: f64,
    pub axis: Axis,
    /// v_m, ft/s (sign: along the body axis).
    pub amplitude_fps: f64,
    /// d_m, the build-up (and decay) length, ft.
    pub length_ft: f64,
    /// Distance at full amplitude between build-up and decay, ft.
    pub hold_ft: f64,
}

impl DiscreteGust {
    /// The gust velocity after flying `x_ft` into it (zero before and after).
    pub fn velocity_at(&self, x_ft: f64) -> f64 {
        let (d, hold) = (self.length_ft, self.hold_ft);
        let shape = if x_ft < 0.0 || x_ft > 2.0 * d + hold {
            0.0
        } else if x_ft <= d {
            0.5 * (1.0 - (std::f64::consts::PI * x_ft / d).cos())
        } else if x_ft <= d + hold {
            1.0
        } else {
            0.5 * (1.0 + (std::f64::consts::PI * (x_ft - d - hold) / d).cos())
        };
        self.amplitude_fps * shape
    }

    /// Whether the gust is over after `x_ft`.
    fn passed(&self, x_ft: f64) -> bool {
        x_ft > 2.0 * self.length_ft + self.hold_ft
    }
}

/// Everything the air does in a run: continuous turbulence (if any) and discrete gusts, summed.
pub struct Disturbance {
    dryden: Option<Dryden>,
    gusts: Vec<DiscreteGust>,
    /// Distance flown into each gust so far, ft (None before it starts).
    flown_ft: Vec<Option<f64>>,
}

impl Disturbance {
    pub fn new(dryden: Option<Dryden>, gusts: Vec<DiscreteGust>) -> Self {
        let flown_ft = vec![None; gusts.len()];
        Self { dryden, gusts, flown_ft }
    }

    /// No turbulence and no gust: every step is [`Wind::CALM`], whatever the speed and height.
    pub fn is_still(&self) -> bool {
        self.dryden.is_none() && self.gusts.is_empty()
    }

    /// The wind at this tick; then the field advanced over `dt_s` (see [`Dryden::step`]).
    pub fn step(&mut self, t_s: f64, velocity_fps: f64, altitude_ft: f64, dt_s: f64) -> Wind {
        let mut wind = match self.dryden.as_mut() {
            Some(d) => d.step(t_s, velocity_fps, altitude_ft, dt_s),
            None => Wind::CALM,
        };
        for (g, flown) in self.gusts.iter().zip(self.flown_ft.iter_mut()) {
            if flown.is_none() && t_s >= g.start_s {
                *flown = Some(0.0);
            }
            let Some(x) = flown.as_mut() else { continue };
            if g.passed(*x) {
                continue;
            }
            let v = g.velocity_at(*x);
            match g.axis {
                Axis::U => wind.velocity_body_fps.x += v,
                Axis::V => wind.velocity_body_fps.y += v,
                Axis::W => wind.velocity_body_fps.z += v,
            }
            *x += velocity_fps.max(0.0) * dt_s;
        }
        wind
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shaping_filters_have_unit_velocity_variance_at_stationarity() {
        for c in [0.01, 0.05, 0.3] {
            let (a, b) = dryden_pair(c);
            let p = stationary_covariance(&a, &b);
            let s3 = 3f64.sqrt();
            let cv = V3::new(s3, 1.0 - s3, 0.0);
            let var = (cv.transpose() * p * cv)[0];
            assert!((var - 1.0).abs() < 1e-12, "c {c}: var {var}");
            // The Lyapunov residual, relative to the noise input's size (1/c² in the rotary state).
            let q = b * b.transpose();
            let residual = (a * p + p * a.transpose() + q).norm() / q.norm();
            assert!(residual < 1e-13, "c {c}: residual {residual:e}");
        }
    }

    #[test]
    fn the_discrete_step_keeps_the_stationary_covariance() {
        // P = Φ P Φᵀ + Q_d: an exact discretization preserves the stationary distribution.
        for (c, h) in [(0.05, 0.01), (0.05, 3.0), (0.01, 0.002), (0.3, 0.5)] {
            let (a, b) = dryden_pair(c);
            let p = stationary_covariance(&a, &b);
            let (phi, root) = discretize(&a, &b, h);
            let next = phi * p * phi.transpose() + root * root.transpose();
            assert!((next - p).norm() < 1e-9 * p.norm(), "c {c} h {h}: {}", (next - p).norm());
            assert!((phi - (a * h).exp()).norm() < 1e-12);
        }
    }

    #[test]
    fn the_chart_is_read_between_its_altitudes_and_held_above() {
        assert_eq!(high_altitude_sigma_fps(Exceedance::MODERATE, 45_000.0), 4.2);
        assert!((high_altitude_sigma_fps(Exceedance::MODERATE, 50_000.0) - 3.45).abs() < 1e-12);
        assert_eq!(high_altitude_sigma_fps(Exceedance::SEVERE, 100_000.0), 5.1);
        assert_eq!(high_altitude_sigma_fps(Exceedance::LIGHT, 60_000.0), 0.0);
        assert_eq!(Exceedance::of(1e-3), Some(Exceedance::MODERATE));
    }

    #[test]
    fn low_altitude_scales_follow_the_specification_and_meet_the_high_altitude_ones() {
        let i = Intensity::Exceedance { level: Exceedance::MODERATE, wind_20ft_fps: None };
        let (l, s) = scales_and_intensities(&i, 1000.0);
        // At 1,000 ft the low-altitude forms give L = 1,000 ft and σ_u = σ_w = 0.1·W20.
        assert!((l[0] - 1000.0).abs() < 1e-9 && l[2] == 1000.0, "{l:?}");
        assert!((s[0] - s[2]).abs() < 1e-12 && (s[2] - 0.1 * 30.0 * 1.687_809_857_101_196).abs() < 1e-9, "{s:?}");
        let (l, s) = scales_and_intensities(&i, 2000.0);
        assert_eq!(l, [1750.0; 3]);
        assert!((s[0] - high_altitude_sigma_fps(Exceedance::MODERATE, 2000.0)).abs() < 1e-12);
        let (l, _) = scales_and_intensities(&i, 100.0);
        assert!((l[0] - 100.0 / (0.177 + 0.0823f64).powf(1.2)).abs() < 1e-9 && l[2] == 100.0);
    }

    #[test]
    fn a_one_minus_cosine_gust_builds_up_holds_and_decays() {
        let g = DiscreteGust { start_s: 1.0, axis: Axis::W, amplitude_fps: -20.0, length_ft: 500.0, hold_ft: 100.0 };
        assert_eq!(g.velocity_at(-1.0), 0.0);
        assert!((g.velocity_at(250.0) + 10.0).abs() < 1e-12);
        assert_eq!(g.velocity_at(550.0), -20.0);
        assert!((g.velocity_at(850.0) + 10.0).abs() < 1e-12);
        assert_eq!(g.velocity_at(1101.0), 0.0);
        let mut d = Disturbance::new(None, vec![g]);
        // At 1,000 ft/s and dt 0.1 s: 100 ft a tick; before 1 s nothing.
        let seen: Vec<f64> = (0..25).map(|k| d.step(k as f64 * 0.1, 1000.0, 50_000.0, 0.1).velocity_body_fps.z).collect();
        assert_eq!(&seen[..10], &[0.0; 10]);
        assert!((seen[10 + 5] - g.velocity_at(500.0)).abs() < 1e-12 && (seen[12] - g.velocity_at(200.0)).abs() < 1e-12);
        assert_eq!(seen[22], 0.0);
    }

    #[test]
    fn zero_intensity_is_calm_to_the_bit() {
        let config = DrydenConfig { intensity: Intensity::Sigma([0.0; 3]), seed: 3, span_ft: 22.36, start_s: 0.0, end_s: None };
        let mut d = Dryden::new(config, 60_000.0);
        for k in 0..100 {
            let w = d.step(k as f64 * 0.01, 3000.0, 60_000.0, 0.01);
            for x in w.velocity_body_fps.iter().chain(w.rates_body_rad_s.iter()) {
                assert_eq!(x.to_bits(), 0u64, "tick {k}: {w:?}");
            }
        }
    }
}
