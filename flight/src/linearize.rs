//! Numerical linearization of the fast subsystem about a trim point, and its modes.
//!
//! x_p = [α β p q r], u = [δa δe δr] (surface deflections, actuators excluded, as the paper's
//! A_p, B_p). Perturbations are taken at fixed attitude and speed: α and β rotate the velocity
//! in body axes, the rates add to the trim rates, the inputs move the surfaces. Derivatives are
//! central differences with a step per variable, repeated with a step four times larger; the
//! largest disagreement between the two is reported as a check on the numerics.
//!
//! Modes: the short period from the (α, q) block; Dutch roll, roll and spiral from a lateral
//! model that also carries the bank angle φ ([β p r φ]), because the spiral mode does not exist
//! without it. At a wings-level trim the longitudinal and lateral blocks decouple exactly
//! (by the aircraft's symmetry), so reading modes from the blocks loses nothing.

use crate::actuators::SurfaceFaults;
use crate::aircraft::X15;
use crate::airdata::{wind_rates, FlightData};
use crate::state::{FlightCondition, State};
use crate::trim::TrimPoint;
use nalgebra::{Complex, SMatrix, Vector3};

pub const STATES: [&str; 5] = ["alpha", "beta", "p", "q", "r"];
pub const INPUTS: [&str; 3] = ["da", "de", "dr"];

/// A linear model of the fast subsystem at one operating point.
#[derive(Debug, Clone, PartialEq)]
pub struct Linearization {
    /// ∂ẋ_p/∂x_p, 5×5, rad and s.
    pub a: SMatrix<f64, 5, 5>,
    /// ∂ẋ_p/∂u, 5×3.
    pub b: SMatrix<f64, 5, 3>,
    /// Lateral model [β p r φ], 4×4, for the Dutch-roll, roll and spiral modes.
    pub lateral: SMatrix<f64, 4, 4>,
    /// Largest |difference| between the two step sizes, relative to the largest entry.
    pub step_check: f64,
    pub eigenvalues: Vec<Complex<f64>>,
    pub modes: Modes,
}

/// A second-order mode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Oscillation {
    pub omega_rad_s: f64,
    pub zeta: f64,
}

/// A first-order mode: eigenvalue λ and time constant τ = −1/λ (negative when divergent).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FirstOrder {
    pub eigenvalue: f64,
    pub tau_s: f64,
}

/// The classical modes read off the linear model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Modes {
    pub short_period: Oscillation,
    pub dutch_roll: Option<Oscillation>,
    pub roll: Option<FirstOrder>,
    pub spiral: Option<FirstOrder>,
}

/// Variables a perturbation may move: the fast states, the bank angle (for the spiral mode)
/// and the three channels.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Var {
    Alpha,
    Beta,
    P,
    Q,
    R,
    Phi,
    Aileron,
    Elevator,
    Rudder,
}

/// The trim condition in user terms, from which perturbed states are rebuilt.
fn condition_of(t: &TrimPoint) -> FlightCondition {
    FlightCondition {
        latitude_rad: 0.0,
        longitude_rad: 0.0,
        altitude_ft: t.request.altitude_ft,
        velocity_fps: t.request.velocity_fps,
        alpha_rad: t.alpha_rad,
        beta_rad: 0.0,
        roll_rad: 0.0,
        pitch_rad: t.pitch_rad,
        heading_rad: 0.0,
        rates_body_rad_s: t.state.rates_body_rad_s,
        surfaces_rad: t.state.surfaces_rad,
        weight_lb: t.state.weight_lb,
    }
}

fn perturbed(t: &TrimPoint, var: Var, d: f64) -> State {
    let mut fc = condition_of(t);
    match var {
        Var::Alpha => fc.alpha_rad += d,
        Var::Beta => fc.beta_rad += d,
        Var::P => fc.rates_body_rad_s.x += d,
        Var::Q => fc.rates_body_rad_s.y += d,
        Var::R => fc.rates_body_rad_s.z += d,
        Var::Phi => fc.roll_rad += d,
        Var::Aileron => {
            fc.surfaces_rad[0] += d;
            fc.surfaces_rad[1] -= d;
        }
        Var::Elevator => {
            fc.surfaces_rad[0] += d;
            fc.surfaces_rad[1] += d;
        }
        Var::Rudder => fc.surfaces_rad[2] += d,
    }
    State::from(&fc)
}

/// [α̇ β̇ ṗ q̇ ṙ φ̇] at a state, with the trim controls held.
fn fast_rates(model: &X15, t: &TrimPoint, s: &State) -> [f64; 6] {
    let ev = model.evaluate(s, &t.controls, &SurfaceFaults::default());
    let d = &ev.derivative;
    let (_, alpha_dot, beta_dot) = wind_rates(&s.velocity_body_fps, &d.velocity_body_fps);
    let flight = FlightData::of(s);
    let w = body_rates_relative_to_ned(s, &flight);
    let (sf, cf) = flight.roll_rad.sin_cos();
    let phi_dot = w.x + flight.pitch_rad.tan() * (w.y * sf + w.z * cf);
    let r = &d.rates_body_rad_s;
    [alpha_dot, beta_dot, r.x, r.y, r.z, phi_dot]
}

/// Body rates relative to the local NED frame: inertial rates less the transport rate of the
/// NED frame over the sphere, (v_E/r, −v_N/r, −v_E tan φ_lat / r).
fn body_rates_relative_to_ned(s: &State, f: &FlightData) -> Vector3<f64> {
    let c = s.body_from_ned();
    let v_ned = c.transpose() * s.velocity_body_fps;
    let r = s.position_ft.norm();
    let transport = Vector3::new(v_ned.y / r, -v_ned.x / r, -v_ned.y * f.latitude_rad.tan() / r);
    s.rates_body_rad_s - c * transport
}

/// The central difference of `rates` in `var` with step `h`.
fn column(rates: &dyn Fn(Var, f64) -> [f64; 6], var: Var, h: f64) -> [f64; 6] {
    let plus = rates(var, h);
    let minus = rates(var, -h);
    let mut c = [0.0; 6];
    for i in 0..6 {
        c[i] = (plus[i] - minus[i]) / (2.0 * h);
    }
    c
}

struct Jacobians {
    a: SMatrix<f64, 5, 5>,
    b: SMatrix<f64, 5, 3>,
    lateral: SMatrix<f64, 4, 4>,
}

fn jacobians(rates: &dyn Fn(Var, f64) -> [f64; 6], scale: f64) -> Jacobians {
    use Var::*;
    let h = 1e-5 * scale;
    let x_cols: Vec<[f64; 6]> = [Alpha, Beta, P, Q, R].iter().map(|&v| column(rates, v, h)).collect();
    let u_cols: Vec<[f64; 6]> = [Aileron, Elevator, Rudder].iter().map(|&v| column(rates, v, h)).collect();
    let phi_col = column(rates, Phi, h);
    let a = SMatrix::<f64, 5, 5>::from_fn(|i, j| x_cols[j][i]);
    let b = SMatrix::<f64, 5, 3>::from_fn(|i, j| u_cols[j][i]);
    // Lateral [β p r φ] ← rows/cols (1, 2, 4, φ) of the fast set.
    let lat_rows = [1usize, 2, 4, 5];
    let lat_cols: [&[f64; 6]; 4] = [&x_cols[1], &x_cols[2], &x_cols[4], &phi_col];
    let lateral = SMatrix::<f64, 4, 4>::from_fn(|i, j| lat_cols[j][lat_rows[i]]);
    Jacobians { a, b, lateral }
}

/// A vehicle a gain schedule is designed on: its operating points, trimmed wings level (γ = 0)
/// at an airspeed and a height, and its fast subsystem's linear model at each.
pub trait OperatingPoints {
    fn trim_level(&self, velocity_fps: f64, altitude_ft: f64) -> Result<TrimPoint, crate::FlightError>;
    fn linearize(&self, t: &TrimPoint) -> Linearization;
}

impl<T: OperatingPoints + ?Sized> OperatingPoints for &T {
    fn trim_level(&self, velocity_fps: f64, altitude_ft: f64) -> Result<TrimPoint, crate::FlightError> {
        (**self).trim_level(velocity_fps, altitude_ft)
    }

    fn linearize(&self, t: &TrimPoint) -> Linearization {
        (**self).linearize(t)
    }
}

/// The X-15 over its design sphere, its engine lit ([`crate::trim`]: quasi-steady at the
/// throttle's bound where V̇ = 0 is out of reach).
impl OperatingPoints for X15 {
    fn trim_level(&self, velocity_fps: f64, altitude_ft: f64) -> Result<TrimPoint, crate::FlightError> {
        crate::trim::trim(self, &crate::trim::TrimRequest { velocity_fps, altitude_ft, flight_path_rad: 0.0, engine: crate::trim::EngineTrim::Lit })
    }

    fn linearize(&self, t: &TrimPoint) -> Linearization {
        linearize(self, t)
    }
}

/// Linearizes the X-15's fast subsystem at a trim point.
pub fn linearize(model: &X15, t: &TrimPoint) -> Linearization {
    linearize_by(&|var, d| fast_rates(model, t, &perturbed(t, var, d)))
}

/// The fast subsystem's linear model of any vehicle, from `rates(var, d)`: [α̇ β̇ ṗ q̇ ṙ φ̇] at
/// the operating point with `var` moved by `d` (rad, rad/s), everything else held. Central
/// differences at two step sizes, the modes read off the blocks.
pub fn linearize_by(rates: &dyn Fn(Var, f64) -> [f64; 6]) -> Linearization {
    let fine = jacobians(rates, 1.0);
    let coarse = jacobians(rates, 4.0);
    let scale_a = fine.a.amax().max(1e-300);
    let scale_b = fine.b.amax().max(1e-300);
    let step_check = ((fine.a - coarse.a).amax() / scale_a).max((fine.b - coarse.b).amax() / scale_b);
    let eigenvalues: Vec<Complex<f64>> = fine.a.complex_eigenvalues().iter().copied().collect();
    let modes = modes(&fine.a, &fine.lateral);
    Linearization { a: fine.a, b: fine.b, lateral: fine.lateral, step_check, eigenvalues, modes }
}

/// Second-order characteristics of an eigenvalue pair (complex or two real roots).
fn oscillation(l1: Complex<f64>, l2: Complex<f64>) -> Oscillation {
    let product = (l1 * l2).re;
    let sum = (l1 + l2).re;
    let omega = product.abs().sqrt();
    Oscillation { omega_rad_s: omega, zeta: if omega > 0.0 { -sum / (2.0 * omega) } else { f64::NAN } }
}

fn modes(a: &SMatrix<f64, 5, 5>, lateral: &SMatrix<f64, 4, 4>) -> Modes {
    let sp = SMatrix::<f64, 2, 2>::new(a[(0, 0)], a[(0, 3)], a[(3, 0)], a[(3, 3)]).complex_eigenvalues();
    let short_period = oscillation(sp[0], sp[1]);

    let lat: Vec<Complex<f64>> = lateral.complex_eigenvalues().iter().copied().collect();
    let complex: Vec<Complex<f64>> = lat.iter().copied().filter(|l| l.im.abs() > 1e-9).collect();
    let mut real: Vec<f64> = lat.iter().filter(|l| l.im.abs() <= 1e-9).map(|l| l.re).collect();
    real.sort_by(|x, y| x.abs().total_cmp(&y.abs()));
    let first = |l: f64| FirstOrder { eigenvalue: l, tau_s: -1.0 / l };
    let dutch_roll = (complex.len() == 2).then(|| oscillation(complex[0], complex[1]));
    let (roll, spiral) = match real.len() {
        2 => (Some(first(real[1])), Some(first(real[0]))),
        // Four real roots: the Dutch roll is overdamped; roll is the fastest, spiral the slowest.
        4 => (Some(first(real[3])), Some(first(real[0]))),
        _ => (None, None),
    };
    Modes { short_period, dutch_roll, roll, spiral }
}
