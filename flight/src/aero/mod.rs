//! Aerodynamic forces and moments of the X-15: the coefficient build-up of the project's data
//! sheet (section 5), from the NASA tables in [`data`].
//!
//! ```text
//! CN = ∫₀^α CNα(M, a) da + CNδh(M, α)·δe
//! CD = CD(M, CL)                                          trimmed polar, [S66]
//! Cm = Cm0(M) + ∫₀^α Cmα(M, a) da + Cmδh(M, α)·δe + (Cmq + Cmα̇)(M)·q̂
//! CY = CYβ(M, α)·β + CYδa·δa + CYδv(M)·δr + CYr(M)·r̂
//! Cl = Clβ(M, α)·β + Clp(M)·p̂ + Clr(M)·r̂ + Clδa(M)·δa + Clδv(M)·δr
//! Cn = Cnβ(M, α)·β + Cnp(M)·p̂ + (Cnr − Cnβ̇)(M)·r̂ + Cnδa(M)·δa + Cnδv(M)·δr
//! ```
//!
//! Choices, and why:
//! - Derivatives given in α bands are interpolated piecewise-linearly across the band centres and
//!   held outside them; the force and moment *coefficients* are the exact integrals of those
//!   derivatives over α, so CN(α) and Cm(α) are C¹ and their slopes are the published derivatives.
//! - Every Mach dependence is a monotone cubic (PCHIP) through the published points: no slope
//!   kinks at breakpoints for the numerical linearization, no overshoot between them.
//! - α̇ and β̇ terms: the flights identified the sums Cmq + Cmα̇ and Cnr − Cnβ̇ only (TN D-2532
//!   figs. 17, 22), so the sums are applied to q and r. In the short-period and Dutch-roll
//!   motions α̇ ≈ q and β̇ ≈ −r, which is the approximation under which they were identified;
//!   splitting them would need data that does not exist, and it keeps the equations explicit.
//! - Cm0(M) is not a measured quantity: it is fitted when the model is built, one value per
//!   Mach number, so that trim at fixed stabilizer reproduces TM X-714 fig. 8 (least squares in α).
//! - Moments are about the CG, taken at the data's reference, 20 % MAC.
//! - Outside the data (M ∉ [0.8, 6.0] or α ∉ [−5°, 25°]) the derivatives are held at the
//!   table's edge and [`AeroFlags`] says so.

mod bands;
mod curves;
pub mod data;
mod drag;

use crate::interp::{CurveSet, MAX_CURVES};
use bands::Bands;
use curves::SetBuilder;
use drag::Drag;

/// Angle-of-attack range of the flight data (TN D-2532: to α = 25°), degrees.
pub const ALPHA_DATA_DEG: (f64, f64) = (-5.0, 25.0);
/// Highest α at which the pitching-moment data are well determined: TN D-2532 fig. 15 has dense
/// flight data in its −2.7–6° and 6–12° bands, while the 12–15° band rests on two flight points
/// and above 15° there is none (Cmα is held there, so Cm(α) is an extrapolation).
pub const CM_DATA_ALPHA_MAX_DEG: f64 = 12.0;
/// Mach range covered by every flight-measured table, TN D-2532.
pub const MACH_DATA: (f64, f64) = (0.8, 6.0);

/// Wing reference area, ft² (TN D-2532 table I).
pub const S_REF_FT2: f64 = 200.0;
/// Wing span, ft.
pub const SPAN_FT: f64 = 22.36;
/// Mean aerodynamic chord, ft.
pub const CHORD_FT: f64 = 10.27;

/// Aerodynamic state the coefficients depend on. Surface deflections are the *effective* ones,
/// after actuator faults; the aileron is the paper's half-differential δa = (δL − δR)/2.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct AeroInput {
    pub mach: f64,
    pub alpha_rad: f64,
    pub beta_rad: f64,
    /// Non-dimensional roll rate p b / 2V.
    pub p_hat: f64,
    /// Non-dimensional pitch rate q c̄ / 2V.
    pub q_hat: f64,
    /// Non-dimensional yaw rate r b / 2V.
    pub r_hat: f64,
    /// Symmetric stabilizer δe = (δL + δR)/2, positive leading edge up (nose down).
    pub elevator_rad: f64,
    /// Differential stabilizer δa = (δL − δR)/2, positive left trailing edge down (roll right).
    pub aileron_rad: f64,
    /// Rudder (upper + lower vertical tail), positive trailing edge left (nose left).
    pub rudder_rad: f64,
    /// Speed-brake opening, fraction of the full 35° (0 closed).
    pub speed_brake: f64,
}

/// Where the inputs left the data.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct AeroFlags {
    pub mach_outside: bool,
    pub alpha_outside: bool,
    pub lift_outside: bool,
}

impl AeroFlags {
    pub fn any(&self) -> bool {
        self.mach_outside || self.alpha_outside || self.lift_outside
    }
}

/// Non-dimensional coefficients. Forces in wind (lift, drag) and body (normal, axial, side)
/// axes; moments in body axes about the CG.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct AeroCoefficients {
    pub lift: f64,
    pub drag: f64,
    pub normal: f64,
    pub axial: f64,
    pub side: f64,
    pub roll: f64,
    pub pitch: f64,
    pub yaw: f64,
    pub flags: AeroFlags,
}

/// Indices of the single-Mach tables in the set.
struct Index {
    cm_q: usize,
    cm0: usize,
    speed_brake: usize,
    cn_r: usize,
    cn_delta_v: usize,
    cl_delta_v: usize,
    cn_delta_a: usize,
    cl_delta_a: usize,
    cl_p: usize,
    cn_p: usize,
    cl_r: usize,
    cy_r: usize,
}

/// The X-15 aerodynamic model, built once from the tables. Every Mach table of every source is
/// held in one [`CurveSet`] on the union of the sources' Mach grids (exactly: see
/// [`CurveSet::union`]), so an evaluation locates the Mach segment once and interpolates all
/// 58 curves (the drag polar's Mach part among them) in a single pass.
pub struct Aerodynamics {
    tables: CurveSet,
    cn_alpha: Bands,
    cm_alpha: Bands,
    cm_delta_h: Bands,
    cn_beta: Bands,
    cl_beta: Bands,
    cy_beta: Bands,
    index: Index,
    drag: Drag,
}

impl Default for Aerodynamics {
    fn default() -> Self {
        Self::new()
    }
}

impl Aerodynamics {
    pub fn new() -> Self {
        let mut set = SetBuilder::default();
        let (cn_alpha, cm_alpha, cm_delta_h) = (set.integrated_bands(&data::CN_ALPHA), set.integrated_bands(&data::CM_ALPHA), set.bands(&data::CM_DELTA_H));
        let cm_q = set.table(&data::CM_Q);
        let (cn_beta, cl_beta, cy_beta) = (set.bands(&data::CN_BETA), set.bands(&data::CL_BETA), set.bands(&data::CY_BETA));
        let (cn_r, cn_delta_v, cl_delta_v) = (set.table(&data::CN_R), set.table(&data::CN_DELTA_V), set.table(&data::CL_DELTA_V));
        let (cn_delta_a, cl_delta_a) = (set.table(&data::CN_DELTA_A), set.table(&data::CL_DELTA_A));
        let (cl_p, cn_p, cl_r, cy_r) = (set.table(&data::CL_P), set.table(&data::CN_P), set.table(&data::CL_R), set.table(&data::CY_R));
        let speed_brake = set.table(&data::SPEED_BRAKE_CD);
        // Cm0 is fitted from the other tables, then joins them.
        let cm0 = fit_cm0(&set.build(), &cm_alpha, &cm_delta_h);
        let cm0 = set.curve(data::TRIM_ALPHA_W62.mach, cm0);
        let drag = Drag::add_to(&mut set, &data::DRAG);
        Self {
            tables: set.build(),
            cn_alpha,
            cm_alpha,
            cm_delta_h,
            cn_beta,
            cl_beta,
            cy_beta,
            index: Index { cm_q, cm0, speed_brake, cn_r, cn_delta_v, cl_delta_v, cn_delta_a, cl_delta_a, cl_p, cn_p, cl_r, cy_r },
            drag,
        }
    }

    /// Cm0 at a Mach number (the calibrated zero-α, zero-stabilizer pitching moment).
    pub fn cm0(&self, mach: f64) -> f64 {
        self.tables.eval(mach).0[self.index.cm0]
    }

    /// All coefficients at one aerodynamic state.
    pub fn coefficients(&self, x: &AeroInput) -> AeroCoefficients {
        let (sin_alpha, cos_alpha) = x.alpha_rad.sin_cos();
        self.coefficients_with_trig(x, sin_alpha, cos_alpha)
    }

    /// [`Aerodynamics::coefficients`] for a caller that already has sin α and cos α (the plant
    /// has them from the body velocity: w/√(u²+w²), u/√(u²+w²)), sparing a `sin_cos` per call.
    #[inline(always)]
    pub fn coefficients_with_trig(&self, x: &AeroInput, sin_alpha: f64, cos_alpha: f64) -> AeroCoefficients {
        let m = x.mach;
        // Needed deep in the lift solve's serial chain; divided here, where it costs no waiting.
        let inverse_cos_alpha = 1.0 / cos_alpha;
        let a = x.alpha_rad.to_degrees();
        let b = x.beta_rad.to_degrees();
        let de = x.elevator_rad.to_degrees();
        // The tables' aileron is the total differential deflection (TN D-2532 symbols).
        let da_total_rad = data::AILERON_TOTAL_PER_HALF * x.aileron_rad;
        let da = da_total_rad.to_degrees();
        let dr = x.rudder_rad.to_degrees();
        let mach_basis = self.tables.basis(m);
        let mut t = [0.0; MAX_CURVES];
        self.tables.eval_first(&mach_basis, &mut t[..self.tables.len()]);
        let ix = &self.index;
        let mut flags = AeroFlags { mach_outside: !(MACH_DATA.0..=MACH_DATA.1).contains(&m), alpha_outside: !(ALPHA_DATA_DEG.0..=ALPHA_DATA_DEG.1).contains(&a), lift_outside: false };

        // Longitudinal.
        let cm_dh = self.cm_delta_h.eval(&t, a);
        let cn_dh = -cm_dh * (1.0 / data::STABILIZER_ARM_CBAR);
        let normal = self.cn_alpha.integral(&t, a) + cn_dh * de;
        let pitch = t[ix.cm0] + self.cm_alpha.integral(&t, a) + cm_dh * de + t[ix.cm_q] * x.q_hat;

        // Lift and drag from the normal force and the trimmed polar: solve
        // g(CL) = CL cos α + CD(CL) sin α − CN = 0 by Newton from a start that already accounts
        // for the drag: CL₀ = (CN − CD_est sin α)/cos α with the parabola
        // CD_est = CD(M, 0) + K(M)·(CN cos α)². The start is off by ≲ |CD − CD_est|·tan α
        // (≤ 5e-3 even at α = 25°) and convergence is quadratic inside a CL segment, so two steps
        // leave CD within 1e-5 (relative) of the polar at the final CL over the whole envelope —
        // worst at high α, where an iterate crosses a CL node and the C¹ polar's curvature jumps —
        // and within ~1e-10 at cruise α. The drag is carried to the final CL along its slope. A
        // fixed step count keeps the map smooth; CN is honoured exactly. (A third step reaches
        // 4e-12 everywhere but costs 12 % of the whole model's step rate.)
        let polar = self.drag.at(&t);
        let (sa, ca) = (sin_alpha, cos_alpha);
        // Grouped so that as little as possible waits on CN and on each iterate: the factors
        // of the tables and of α are formed aside (K·cos²α, tan α, CL·cos α − CN).
        let drag_estimate = polar.zero_lift() + (polar.k() * ca * ca) * (normal * normal);
        let mut lift = normal * inverse_cos_alpha - drag_estimate * (sa * inverse_cos_alpha);
        let (mut drag, mut inside) = (0.0, true);
        for _ in 0..2 {
            let (cd, dcd, ins) = polar.cd(lift);
            let next = lift - ((lift * ca - normal) + cd * sa) / (ca + dcd * sa);
            (drag, inside) = (cd + dcd * (next - lift), ins);
            lift = next;
        }
        flags.lift_outside = !inside;
        // Speed brakes: a drag increment at the same lift (their lift and moments are not
        // published), so the normal force takes its sin α share.
        let drag = drag + t[ix.speed_brake] * x.speed_brake.clamp(0.0, 1.0);
        let normal = lift * ca + drag * sa;
        let axial = drag * ca - lift * sa;

        // Lateral-directional.
        let cn_dv = t[ix.cn_delta_v];
        let cy_dv = -cn_dv * (1.0 / data::RUDDER_ARM_SPAN);
        let side = self.cy_beta.eval(&t, a) * b + data::CY_DELTA_A_PER_RAD * da_total_rad + cy_dv * dr + t[ix.cy_r] * x.r_hat;
        let roll = self.cl_beta.eval(&t, a) * b + t[ix.cl_p] * x.p_hat + t[ix.cl_r] * x.r_hat + t[ix.cl_delta_a] * da + t[ix.cl_delta_v] * dr;
        let yaw = self.cn_beta.eval(&t, a) * b + t[ix.cn_p] * x.p_hat + t[ix.cn_r] * x.r_hat + t[ix.cn_delta_a] * da + cn_dv * dr;

        AeroCoefficients { lift, drag, normal, axial, side, roll, pitch, yaw, flags }
    }

    /// Angle of attack (rad) at which the pitching moment vanishes for a fixed stabilizer,
    /// with q = 0: the "trim α for fixed stabilizer" of TM X-714 fig. 8. `None` when Cm does
    /// not change sign within α ∈ [−10°, 40°].
    pub fn alpha_for_zero_pitch(&self, mach: f64, elevator_rad: f64) -> Option<f64> {
        let cm = |alpha_deg: f64| self.coefficients(&AeroInput { mach, alpha_rad: alpha_deg.to_radians(), elevator_rad, ..Default::default() }).pitch;
        let (mut lo, mut hi) = (-10.0, 40.0);
        let (flo, fhi) = (cm(lo), cm(hi));
        if flo * fhi > 0.0 {
            return None;
        }
        let rising = fhi > flo;
        for _ in 0..80 {
            let mid = 0.5 * (lo + hi);
            if (cm(mid) > 0.0) == rising {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        Some((0.5 * (lo + hi)).to_radians())
    }
}

/// Cm0 per Mach number of TM X-714 fig. 8: the value that makes Cm = 0 at the figure's
/// (α, δh) pairs in the least-squares sense in α (each pair weighted by Cmα², the
/// sensitivity of α to Cm), using only pairs inside the pitching-moment data
/// (α ≤ [`CM_DATA_ALPHA_MAX_DEG`]): above it the figure's curves bend (the stabilizer loses
/// power at high α) in a way the held Cmα cannot follow, and fitting them would bias the
/// low-α trim where the aircraft flies.
fn fit_cm0(tables: &CurveSet, cm_alpha: &Bands, cm_delta_h: &Bands) -> Vec<f64> {
    let t = &data::TRIM_ALPHA_W62;
    t.mach
        .iter()
        .enumerate()
        .map(|(j, &m)| {
            let (lon, _) = tables.eval(m);
            let b = &lon[..];
            let (mut num, mut den) = (0.0, 0.0);
            for (row, &dh) in t.alpha_deg.iter().zip(t.delta_h_deg) {
                let a = row[j];
                if a > CM_DATA_ALPHA_MAX_DEG {
                    continue;
                }
                let w = cm_alpha.eval(b, a).powi(2);
                let needed = -(cm_alpha.integral(b, a) + cm_delta_h.eval(b, a) * dh);
                num += w * needed;
                den += w;
            }
            num / den
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn band_integral_is_exact() {
        let bands = Bands { alpha_deg: &[4.0, 12.0], inverse_width: [1.0 / 8.0, 0.0, 0.0], first: 0, at_zero: None };
        let v = [1.0, 3.0];
        // ∫₀^12 : 4·1 + 8·2 = 20 ; ∫₀^14 adds 2·3 ; ∫₀^−2 = −2.
        assert!((bands.integral(&v, 12.0) - 20.0).abs() < 1e-12);
        assert!((bands.integral(&v, 14.0) - 26.0).abs() < 1e-12);
        assert!((bands.integral(&v, -2.0) + 2.0).abs() < 1e-12);
        assert!((bands.eval(&v, 8.0) - 2.0).abs() < 1e-12);
    }

    #[test]
    fn slopes_are_the_published_derivatives() {
        let aero = Aerodynamics::new();
        // dCN/dα and dCm/dα at the band centres equal the tabulated values (M 2: 0.0600, −0.027).
        let at = |alpha_deg: f64| aero.coefficients(&AeroInput { mach: 2.0, alpha_rad: alpha_deg.to_radians(), ..Default::default() });
        let h = 1e-4;
        let dcn = (at(4.0 + h).normal - at(4.0 - h).normal) / (2.0 * h);
        let dcm = (at(4.0 + h).pitch - at(4.0 - h).pitch) / (2.0 * h);
        assert!((dcn - 0.0600).abs() < 1e-6, "{dcn}");
        assert!((dcm + 0.027).abs() < 1e-6, "{dcm}");
    }

    #[test]
    fn lift_and_drag_resolve_the_normal_force_across_the_envelope() {
        let aero = Aerodynamics::new();
        let mut worst: f64 = 0.0;
        for mach in [0.8, 1.2, 2.0, 3.0, 4.5, 6.0] {
            for alpha_deg in [-4.0, 0.0, 4.0, 8.0, 12.0, 16.0, 20.0, 25.0] {
                for elevator_deg in [-20.0, 0.0] {
                    let x = AeroInput { mach, alpha_rad: f64::to_radians(alpha_deg), elevator_rad: f64::to_radians(elevator_deg), ..Default::default() };
                    let c = aero.coefficients(&x);
                    let (s, k) = x.alpha_rad.sin_cos();
                    assert!((c.lift * k + c.drag * s - c.normal).abs() < 1e-12, "CN not honoured");
                    let on_polar = aero.drag.at(&aero.tables.eval(mach).0).cd(c.lift).0;
                    let e = ((c.drag - on_polar) / on_polar).abs();
                    worst = worst.max(e);
                }
            }
        }
        eprintln!("worst relative CD error off the polar: {worst:.2e}");
        assert!(worst < 2e-5, "CD off the polar by {worst} (relative)");
    }

    #[test]
    fn drag_reproduces_tn_d3343_at_every_measured_point() {
        let aero = Aerodynamics::new();
        for (row, &m) in data::DRAG.cd.iter().zip(data::DRAG.mach) {
            for (&cd, &cl) in row.iter().zip(data::DRAG.cl) {
                if cd.is_finite() {
                    let got = aero.drag.at(&aero.tables.eval(m).0).cd(cl).0;
                    assert!((got - cd).abs() < 1e-12, "M {m} CL {cl}: {got} vs {cd}");
                }
            }
        }
    }

    #[test]
    fn speed_brakes_add_the_tn_d3343_increment_to_drag_only() {
        let aero = Aerodynamics::new();
        let x = AeroInput { mach: 3.0, alpha_rad: 4f64.to_radians(), ..Default::default() };
        let (shut, open) = (aero.coefficients(&x), aero.coefficients(&AeroInput { speed_brake: 1.0, ..x }));
        assert!((open.drag - shut.drag - 0.065).abs() < 1e-12);
        assert_eq!(open.lift, shut.lift);
        assert_eq!(open.pitch, shut.pitch);
    }

    #[test]
    fn flags_outside_data() {
        let aero = Aerodynamics::new();
        let c = aero.coefficients(&AeroInput { mach: 7.0, alpha_rad: 30f64.to_radians(), ..Default::default() });
        assert!(c.flags.mach_outside && c.flags.alpha_outside);
        assert!(c.pitch.is_finite());
    }
}
