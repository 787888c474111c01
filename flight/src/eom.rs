//! Rigid-body equations of motion and the fixed-step RK4 integrator.
//!
//! In body axes, with velocity and rates relative to the inertial frame:
//!
//! ```text
//! ṙ   = C_ib v                        (position, inertial)
//! v̇   = F/m + C_bi g − ω × v          (F: aerodynamic + thrust, body axes)
//! q̇   = ½ q ⊗ (0, ω)                  (attitude quaternion, body → inertial)
//! ω̇   = J⁻¹ (M − ω × J ω)             J = [Ix 0 −Ixz; 0 Iy 0; −Ixz 0 Iz]
//! ```
//!
//! J⁻¹ is written in closed form for the X-15's plane of symmetry (Γ = Ix Iz − Ixz²).

use crate::mass::MassProperties;
use crate::state::State;
use nalgebra::{Quaternion, Vector3};

/// External loads on the body, body axes, about the CG.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct BodyLoads {
    pub force_lbf: Vector3<f64>,
    pub moment_ft_lbf: Vector3<f64>,
}

/// Angular acceleration of a body with a plane of symmetry: J⁻¹ (M − ω × Jω).
#[inline(always)]
pub fn angular_acceleration(m: &MassProperties, omega: &Vector3<f64>, moment: &Vector3<f64>) -> Vector3<f64> {
    let (ix, iy, iz, ixz) = (m.ix_slug_ft2, m.iy_slug_ft2, m.iz_slug_ft2, m.ixz_slug_ft2);
    let h = Vector3::new(ix * omega.x - ixz * omega.z, iy * omega.y, iz * omega.z - ixz * omega.x);
    let rhs = moment - omega.cross(&h);
    let inv_gamma = 1.0 / (ix * iz - ixz * ixz);
    Vector3::new((iz * rhs.x + ixz * rhs.z) * inv_gamma, rhs.y / iy, (ixz * rhs.x + ix * rhs.z) * inv_gamma)
}

/// Angular momentum in body axes, J ω.
pub fn angular_momentum(m: &MassProperties, omega: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(m.ix_slug_ft2 * omega.x - m.ixz_slug_ft2 * omega.z, m.iy_slug_ft2 * omega.y, m.iz_slug_ft2 * omega.z - m.ixz_slug_ft2 * omega.x)
}

/// Time derivative of the rigid-body part of the state (position, velocity, attitude, rates).
/// The surface and weight components of the result are zero; the caller fills them.
#[inline(always)]
pub fn rigid_body_derivative(s: &State, m: &MassProperties, loads: &BodyLoads, gravity_inertial: &Vector3<f64>) -> State {
    let q = s.unit_attitude();
    let v = &s.velocity_body_fps;
    let w = &s.rates_body_rad_s;
    let gravity_body = q.inverse_transform_vector(gravity_inertial);
    State {
        position_ft: q.transform_vector(v),
        velocity_body_fps: loads.force_lbf * m.inverse_mass_per_slug() + gravity_body - w.cross(v),
        attitude: s.attitude * Quaternion::from_imag(*w) * 0.5,
        rates_body_rad_s: angular_acceleration(m, w, &loads.moment_ft_lbf),
        surfaces_rad: [0.0; 3],
        weight_lb: 0.0,
    }
}

/// One classical fourth-order Runge–Kutta step of `f` over `dt`, inputs held (zero-order hold),
/// with the attitude quaternion renormalised afterwards (RK4 does not preserve its norm).
#[inline(always)]
pub fn rk4_step(s: &State, dt: f64, f: impl Fn(&State) -> State) -> State {
    let k1 = f(s);
    let k2 = f(&s.axpy(0.5 * dt, &k1));
    let k3 = f(&s.axpy(0.5 * dt, &k2));
    let k4 = f(&s.axpy(dt, &k3));
    let mut next = State::rk4_combine(s, dt, [&k1, &k2, &k3, &k4]);
    next.attitude = next.attitude.normalize();
    next
}
