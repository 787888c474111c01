//! The controller of Jang, Annaswamy & Lavretsky: outer-loop PIDs on (V, h), the gain-scheduled
//! LQR inner loop, the reference model, and the direct adaptive augmentation.
//!
//! ```text
//! X_g = [V h]      U2 = [δe1 δT]          outer loop: δT = δT*(t) + PID_V,  δe1 = −PID_h
//! X_p = [α β p q r]  U1 = [δa δe2 δr]     inner loop, scheduled at X_g:
//!   x_p = X_p − X_p*(t),  u_nom = K(t)ᵀ x_p
//!   ẋ_m = A_m(t) x_m,  e = x_p − x_m,  ω = [x_pᵀ 1 1 1]ᵀ,  u_ad = θᵀ ω
//!   θ̇ = −Γ ω eᵀ P(t) B_p(t) Γ_u sign(Λ) − θ (1 − ‖θ‖/θ_max)² f(θ),  f = 1 if ‖θ‖ > θ_max
//!   U1 = U1*(t) + u,  u = u_nom (nominal) | u_nom + u_ad (adaptive) | u_ad (adaptive-only)
//! surfaces: δa = U1_a, δe = δe1 + U1_e, δr = U1_r
//! ```
//!
//! Γ_u (per-channel rates, right of the law) is this project's addition; Γ_u = I is the paper's
//! law. It exists because ‖P B_p‖ is an order of magnitude larger in the roll and yaw channels
//! than in pitch (the differential tail's roll power), so one Γ fast enough to learn the pitch
//! trim disturbance d(t) makes the lateral adaptation unstable against the unmodelled actuator
//! lag and the sampling (a 0.57° aileron pulse sets it rolling at 150°/s with Γ_u = I).
//!
//! The controller is a plain state machine: [`Controller::step`] takes what it measures and
//! what it is commanded and returns the surface and throttle commands; its whole internal state
//! is [`ControllerState`], serialisable, so a restarted controller resumes bit-for-bit.
//! Discretisation at the tick dt: the reference model by RK4 (A_m held over the tick), θ by
//! forward Euler of the continuous law, both standard for a sampled implementation.

use crate::pid::{self, PidGains, PidState};
use crate::schedule::{Mat5, Schedule, Vec3, Vec5};
use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};

/// Which control law drives U1, and what drives the reference model: the scenario's own types
/// (`simbus_shared::scenario`), so a scenario names them exactly as the controller knows them.
pub use simbus_shared::scenario::{ReferenceInput, Variant};

/// The adaptive law's design constants.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AdaptiveGains {
    /// Γ diagonal for the five state rows of θ (θ_x).
    pub gamma_x: f64,
    /// Γ diagonal for the three constant rows of θ (θ_d).
    pub gamma_d: f64,
    /// θ_max of the projection-like leakage.
    pub theta_max: f64,
    /// Per-channel rates Γ_u = diag(γ_a, γ_e, γ_r) on the right of the law,
    /// θ̇ = −Γ ω eᵀ P B Γ_u sign(Λ) − …; all ones is the paper's law exactly.
    pub channel_rates: [f64; 3],
}

/// Everything that shapes the controller apart from the schedule.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerConfig {
    pub variant: Variant,
    pub adaptive: AdaptiveGains,
    pub reference_input: ReferenceInput,
    /// Speed loop: output is the throttle correction around trim.
    pub speed_pid: PidGains,
    /// Altitude loop: output is δe1, rad (positive = nose down), around zero.
    pub altitude_pid: PidGains,
    /// Channel limits applied to the commands [δa, δe, δr], rad (the plant saturates too).
    pub surface_limits_rad: [f64; 3],
    /// Lit throttle range.
    pub throttle_min: f64,
    pub throttle_max: f64,
}

impl ControllerConfig {
    /// The defaults the paper scenario uses; each is argued in the README's controller section.
    pub fn defaults(variant: Variant) -> Self {
        let d = std::f64::consts::PI / 180.0;
        Self {
            variant,
            adaptive: AdaptiveGains { gamma_x: 1.0, gamma_d: 0.3, theta_max: 10.0, channel_rates: [0.1, 1.0, 0.1] },
            reference_input: ReferenceInput::OuterLoop,
            speed_pid: PidGains { kp: 0.01, ki: 0.002, kd: 0.0, derivative_filter_s: 0.5, output_min: 0.0, output_max: 1.0 },
            altitude_pid: PidGains { kp: 1.6e-3, ki: 1.6e-5, kd: 4e-3, derivative_filter_s: 0.5, output_min: -10.0 * d, output_max: 10.0 * d },
            surface_limits_rad: [30.0 * d, 30.0 * d, 15.0 * d],
            throttle_min: 0.5,
            throttle_max: 1.0,
        }
    }
}

/// What the controller measures each tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement {
    /// X_p = [α β p q r], rad and rad/s.
    pub x_p: Vec5,
    pub velocity_fps: f64,
    pub altitude_ft: f64,
}

/// What it is asked to track: X_gc.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Command {
    pub velocity_fps: f64,
    pub altitude_ft: f64,
}

/// The controller's output and what it computed on the way (telemetry).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Output {
    pub aileron_rad: f64,
    pub elevator_rad: f64,
    pub rudder_rad: f64,
    pub throttle: f64,
    /// Speed-brake opening, fraction of 35°.
    pub speed_brake: f64,
    /// δe1 from the altitude loop.
    pub elevator_outer_rad: f64,
    pub u_nom: Vec3,
    pub u_ad: Vec3,
    /// e = x_p − x_m.
    pub error: Vec5,
    pub x_m: Vec5,
    pub theta_norm: f64,
    pub theta_x_norm: f64,
    pub theta_d_norm: f64,
    pub p_norm: f64,
    /// The schedule clamped X_g (outside its covered region).
    pub schedule_clamped: bool,
}

/// The paper controller's telemetry, in the order [`Output::telemetry`] fills it: (name, unit).
/// The names were the trajectory's columns before the open interface; they still are.
pub const TELEMETRY: [(&str, &str); 19] = [
    ("alpha_m_deg", "deg"),
    ("beta_m_deg", "deg"),
    ("p_m_dps", "deg/s"),
    ("q_m_dps", "deg/s"),
    ("r_m_dps", "deg/s"),
    ("elevator_outer_deg", "deg"),
    ("u_nom_a_deg", "deg"),
    ("u_nom_e_deg", "deg"),
    ("u_nom_r_deg", "deg"),
    ("u_ad_a_deg", "deg"),
    ("u_ad_e_deg", "deg"),
    ("u_ad_r_deg", "deg"),
    ("theta_norm", ""),
    ("theta_x_norm", ""),
    ("theta_d_norm", ""),
    ("e_norm", "rad, rad/s"),
    ("e_alpha_deg", "deg"),
    ("p_norm", ""),
    ("saturated", "0/1"),
];

impl Output {
    /// What the controller computed on the way, in [`TELEMETRY`]'s order and units: the
    /// reference model in absolute terms (X_p* + x_m = X_p − e), δe1, u_nom, u_ad, θ's norms,
    /// ‖e‖, α − α_m, ‖P‖ (Frobenius) and 1 when a surface command hit `limits` [δa δe δr].
    pub fn telemetry(&self, m: &Measurement, limits: [f64; 3]) -> [f64; 19] {
        let d = f64::to_degrees;
        let saturated = self.aileron_rad.abs() >= limits[0] - 1e-12 || self.elevator_rad.abs() >= limits[1] - 1e-12 || self.rudder_rad.abs() >= limits[2] - 1e-12;
        [
            d(m.x_p[0] - self.error[0]),
            d(m.x_p[1] - self.error[1]),
            d(m.x_p[2] - self.error[2]),
            d(m.x_p[3] - self.error[3]),
            d(m.x_p[4] - self.error[4]),
            d(self.elevator_outer_rad),
            d(self.u_nom[0]),
            d(self.u_nom[1]),
            d(self.u_nom[2]),
            d(self.u_ad[0]),
            d(self.u_ad[1]),
            d(self.u_ad[2]),
            self.theta_norm,
            self.theta_x_norm,
            self.theta_d_norm,
            self.error.norm(),
            d(self.error[0]),
            self.p_norm,
            f64::from(u8::from(saturated)),
        ]
    }
}

pub type Theta = SMatrix<f64, 8, 3>;

/// The whole internal state: enough to resume exactly where it stopped.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ControllerState {
    pub ticks: u64,
    pub x_m: [f64; 5],
    /// θ, row-major 8×3.
    pub theta: [[f64; 3]; 8],
    pub speed: PidState,
    pub altitude: PidState,
    pub initialised: bool,
}

impl Default for ControllerState {
    fn default() -> Self {
        Self { ticks: 0, x_m: [0.0; 5], theta: [[0.0; 3]; 8], speed: PidState::default(), altitude: PidState::default(), initialised: false }
    }
}

/// The controller: configuration, the schedule it interpolates, and its state.
pub struct Controller<'s> {
    pub config: ControllerConfig,
    pub schedule: &'s Schedule,
    pub state: ControllerState,
}

impl ControllerState {
    fn theta(&self) -> Theta {
        Theta::from_fn(|i, j| self.theta[i][j])
    }

    fn set_theta(&mut self, t: &Theta) {
        for i in 0..8 {
            for j in 0..3 {
                self.theta[i][j] = t[(i, j)];
            }
        }
    }
}

impl<'s> Controller<'s> {
    pub fn new(config: ControllerConfig, schedule: &'s Schedule) -> Self {
        Self { config, schedule, state: ControllerState::default() }
    }

    /// One control tick of `dt` seconds.
    pub fn step(&mut self, m: &Measurement, cmd: &Command, dt: f64) -> Output {
        let c = &self.config;
        let s = self.schedule.interpolate(m.velocity_fps, m.altitude_ft);
        let x_p = m.x_p - s.x_star;
        if !self.state.initialised {
            // The reference model starts where the plant is.
            self.state.x_m = [x_p[0], x_p[1], x_p[2], x_p[3], x_p[4]];
            self.state.initialised = true;
        }
        let x_m = Vec5::from_column_slice(&self.state.x_m);
        let e = x_p - x_m;
        let mut omega = SVector::<f64, 8>::zeros();
        omega.fixed_rows_mut::<5>(0).copy_from(&x_p);
        omega.fixed_rows_mut::<3>(5).fill(1.0);
        let theta = self.state.theta();

        let u_nom = s.k.transpose() * x_p;
        let u_ad = theta.transpose() * omega;
        let u = match c.variant {
            Variant::Nominal => u_nom,
            Variant::Adaptive => u_nom + u_ad,
            Variant::AdaptiveOnly => u_ad,
        };

        // Outer loop. The speed PID demands a "thrust lever" δ around the trim throttle; the
        // XLR-99 cannot run below 50 %, so demand below the minimum opens the speed brakes
        // instead, in proportion: δ = 0.5 → brakes shut, δ = 0 → fully open (as X-15 pilots
        // used them to hold speed while the engine ran at its minimum).
        let throttle_trim = self.schedule_throttle(m.velocity_fps, m.altitude_ft);
        let lever = pid::step(&c.speed_pid, &mut self.state.speed, cmd.velocity_fps, m.velocity_fps, throttle_trim, dt);
        let throttle = lever.clamp(c.throttle_min, c.throttle_max);
        let speed_brake = if c.throttle_min > 0.0 { ((c.throttle_min - lever) / c.throttle_min).clamp(0.0, 1.0) } else { 0.0 };
        // Altitude error positive (below the command) must pitch up: δe1 negative.
        let elevator_outer = -pid::step(&c.altitude_pid, &mut self.state.altitude, cmd.altitude_ft, m.altitude_ft, 0.0, dt);

        let u1 = s.u_star + u;
        let lim = c.surface_limits_rad;
        let aileron = u1[0].clamp(-lim[0], lim[0]);
        let elevator = (elevator_outer + u1[1]).clamp(-lim[1], lim[1]);
        let rudder = u1[2].clamp(-lim[2], lim[2]);

        // Adaptive law (runs in both adaptive variants; frozen for nominal so θ stays 0).
        let theta_norm = theta.norm();
        if c.variant != Variant::Nominal {
            let gamma = SVector::<f64, 8>::from_fn(|i, _| if i < 5 { c.adaptive.gamma_x } else { c.adaptive.gamma_d });
            // 1×3; sign(Λ) = I (effectiveness known positive); Γ_u per channel.
            let epb = (e.transpose() * s.p * s.b).component_mul(&nalgebra::RowVector3::from_column_slice(&c.adaptive.channel_rates));
            let mut theta_dot = -(gamma.component_mul(&omega)) * epb;
            if theta_norm > c.adaptive.theta_max {
                theta_dot -= theta * (1.0 - theta_norm / c.adaptive.theta_max).powi(2);
            }
            self.state.set_theta(&(theta + theta_dot * dt));
        }

        // Reference model, RK4 with A_m held over the tick.
        let a_m: Mat5 = s.a_m;
        let forcing = match c.reference_input {
            ReferenceInput::None => Vec5::zeros(),
            ReferenceInput::OuterLoop => s.b.column(1) * elevator_outer,
        };
        let f = |x: &Vec5| a_m * x + forcing;
        let k1 = f(&x_m);
        let k2 = f(&(x_m + k1 * (0.5 * dt)));
        let k3 = f(&(x_m + k2 * (0.5 * dt)));
        let k4 = f(&(x_m + k3 * dt));
        let next = x_m + (k1 + (k2 + k3) * 2.0 + k4) * (dt / 6.0);
        self.state.x_m = [next[0], next[1], next[2], next[3], next[4]];
        self.state.ticks += 1;

        let theta_now = self.state.theta();
        Output {
            aileron_rad: aileron,
            elevator_rad: elevator,
            rudder_rad: rudder,
            throttle,
            speed_brake,
            elevator_outer_rad: elevator_outer,
            u_nom,
            u_ad: if c.variant == Variant::Nominal { Vec3::zeros() } else { u_ad },
            error: e,
            x_m,
            theta_norm: theta_now.norm(),
            theta_x_norm: theta_now.fixed_rows::<5>(0).norm(),
            theta_d_norm: theta_now.fixed_rows::<3>(5).norm(),
            p_norm: s.p.norm(),
            schedule_clamped: s.clamped,
        }
    }

    /// Trim throttle of the schedule at X_g (the speed PID works around it).
    fn schedule_throttle(&self, velocity_fps: f64, altitude_ft: f64) -> f64 {
        self.schedule.interpolate_throttle(velocity_fps, altitude_ft)
    }
}
