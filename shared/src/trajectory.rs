//! One tick of a run as the engineer reads it: the plant's part and the controller's part of a
//! `trajectory.csv` row, and the statistics `summary.json` reports. Both the in-process loop and
//! the bus processes fill these same structs with the same arithmetic, so their files agree to
//! the bit; the structs are `#[repr(C)]` plain data so they also travel on the bus unchanged.

#[cfg(feature = "bus")]
use iceoryx2::prelude::ZeroCopySend;

/// The plant's side of a tick (US customary units, angles in degrees as the file shows them).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq)]
#[cfg_attr(feature = "bus", derive(ZeroCopySend), type_name("simbus::PlantSample"))]
pub struct PlantSample {
    pub tick: u64,
    pub t_s: f64,
    pub velocity_fps: f64,
    pub altitude_ft: f64,
    pub velocity_cmd_fps: f64,
    pub altitude_cmd_ft: f64,
    pub mach: f64,
    pub qbar_psf: f64,
    pub alpha_deg: f64,
    pub beta_deg: f64,
    pub p_dps: f64,
    pub q_dps: f64,
    pub r_dps: f64,
    pub theta_deg: f64,
    pub phi_deg: f64,
    /// Surface positions.
    pub left_deg: f64,
    pub right_deg: f64,
    pub rudder_deg: f64,
    /// Bit i set while the scenario's `fault[i]` acts (0: no fault).
    pub fault_active: u32,
    /// How the command flown from the previous tick to this one was obtained: [`command::FRESH`]
    /// (the controller's answer), [`command::DROPPED`] (the answer lost, the last applied command
    /// held) or [`command::DELAYED`] (an older answer). It is known only once that answer has
    /// come, hence one tick late; 0 on the first tick.
    pub command_status: u32,
    /// What the controller was given (after sensor faults), in the same units as the truth:
    /// α, β (deg), p, q, r (deg/s), V (ft/s), h (ft).
    pub measured: [f64; 7],
    /// The air's motion at the aircraft this tick (turbulence and gusts, body axes): u_g, v_g,
    /// w_g (ft/s), p_g, q_g, r_g (deg/s). α, β and V above are relative to this moving air.
    pub gust: [f64; 6],
}

/// Values of [`PlantSample::command_status`].
pub mod command {
    pub const FRESH: u32 = 0;
    pub const DROPPED: u32 = 1;
    pub const DELAYED: u32 = 2;
}

/// The controller's side of a tick.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq)]
#[cfg_attr(feature = "bus", derive(ZeroCopySend), type_name("simbus::ControlSample"))]
pub struct ControlSample {
    /// The reference model in absolute terms, X_p* + x_m = X_p − e.
    pub alpha_m_deg: f64,
    pub beta_m_deg: f64,
    pub p_m_dps: f64,
    pub q_m_dps: f64,
    pub r_m_dps: f64,
    pub aileron_cmd_deg: f64,
    pub elevator_cmd_deg: f64,
    pub rudder_cmd_deg: f64,
    pub elevator_outer_deg: f64,
    pub throttle: f64,
    pub speed_brake: f64,
    pub u_nom_deg: [f64; 3],
    pub u_ad_deg: [f64; 3],
    pub theta_norm: f64,
    pub theta_x_norm: f64,
    pub theta_d_norm: f64,
    pub e_norm: f64,
    /// α − α_m, degrees (the inner loop's tracking error).
    pub e_alpha_deg: f64,
    /// ‖P(t)‖ (Frobenius) of the scheduled Lyapunov matrix (the adaptive law's weighting; Assumption 3
    /// bounds its rate). Telemetry only: not a `trajectory.csv` column.
    pub p_norm: f64,
    /// 1 when a surface command hit its limit.
    pub saturated: u32,
    pub _pad: u32,
}

/// What a row of `trajectory.csv` takes, about, bytes (0.9–1.4 kB measured on the paper's
/// runs: the numbers are written in their shortest round-trip form), for the size a run's
/// trajectory will have before it flies.
pub const ROW_BYTES_ESTIMATE: u64 = 1_200;

pub const CSV_HEADER: &str = "tick,t_s,velocity_fps,altitude_ft,velocity_cmd_fps,altitude_cmd_ft,mach,qbar_psf,alpha_deg,beta_deg,p_dps,q_dps,r_dps,alpha_m_deg,beta_m_deg,p_m_dps,q_m_dps,r_m_dps,theta_deg,phi_deg,aileron_cmd_deg,elevator_cmd_deg,rudder_cmd_deg,elevator_outer_deg,throttle,speed_brake,left_deg,right_deg,rudder_deg,u_nom_a_deg,u_nom_e_deg,u_nom_r_deg,u_ad_a_deg,u_ad_e_deg,u_ad_r_deg,theta_norm,theta_x_norm,theta_d_norm,e_norm,saturated,fault_active,command_status,alpha_measured_deg,beta_measured_deg,p_measured_dps,q_measured_dps,r_measured_dps,velocity_measured_fps,altitude_measured_ft,gust_u_fps,gust_v_fps,gust_w_fps,gust_p_dps,gust_q_dps,gust_r_dps";

/// One `trajectory.csv` line (no newline). Numbers in their shortest round-trip form (zmij, as Ryū), so
/// the file holds the exact f64 values.
pub fn csv_line(p: &PlantSample, c: &ControlSample) -> String {
    let mut line = String::with_capacity(1024);
    write_csv_line(&mut line, p, c);
    line
}

/// [`csv_line`] appended to `out`, with no allocation of its own: the in-process writer and the
/// monitor format a row a tick.
pub fn write_csv_line(out: &mut String, p: &PlantSample, c: &ControlSample) {
    let cols = [
        p.t_s,
        p.velocity_fps,
        p.altitude_ft,
        p.velocity_cmd_fps,
        p.altitude_cmd_ft,
        p.mach,
        p.qbar_psf,
        p.alpha_deg,
        p.beta_deg,
        p.p_dps,
        p.q_dps,
        p.r_dps,
        c.alpha_m_deg,
        c.beta_m_deg,
        c.p_m_dps,
        c.q_m_dps,
        c.r_m_dps,
        p.theta_deg,
        p.phi_deg,
        c.aileron_cmd_deg,
        c.elevator_cmd_deg,
        c.rudder_cmd_deg,
        c.elevator_outer_deg,
        c.throttle,
        c.speed_brake,
        p.left_deg,
        p.right_deg,
        p.rudder_deg,
        c.u_nom_deg[0],
        c.u_nom_deg[1],
        c.u_nom_deg[2],
        c.u_ad_deg[0],
        c.u_ad_deg[1],
        c.u_ad_deg[2],
        c.theta_norm,
        c.theta_x_norm,
        c.theta_d_norm,
        c.e_norm,
    ];
    let mut ints = itoa::Buffer::new();
    let mut floats = zmij::Buffer::new();
    out.push_str(ints.format(p.tick));
    for v in &cols {
        out.push(',');
        out.push_str(floats.format(*v));
    }
    out.push_str(if c.saturated != 0 { ",1" } else { ",0" });
    out.push(',');
    out.push_str(ints.format(p.fault_active));
    out.push(',');
    out.push_str(ints.format(p.command_status));
    for v in p.measured.iter().chain(&p.gust) {
        out.push(',');
        out.push_str(floats.format(*v));
    }
}

/// How a run ended, as the plant's end marker tells its peers.
pub mod outcome {
    use crate::wire::UnknownCode;
    use serde::{Deserialize, Serialize};

    #[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
    #[serde(rename_all = "kebab-case")]
    #[repr(u32)]
    pub enum Outcome {
        Completed = 0,
        Diverged = 1,
        Aborted = 2,
    }

    impl Outcome {
        pub fn code(self) -> u32 {
            self as u32
        }

        pub fn from_code(code: u32) -> Result<Self, UnknownCode> {
            [Outcome::Completed, Outcome::Diverged, Outcome::Aborted].into_iter().find(|o| o.code() == code).ok_or(UnknownCode { field: "PlantState.outcome", code })
        }

        pub fn name(self) -> &'static str {
            match self {
                Outcome::Completed => "completed",
                Outcome::Diverged => "diverged",
                Outcome::Aborted => "aborted",
            }
        }
    }
}

/// The run statistics of `summary.json`, accumulated tick by tick.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RunStats {
    pub max_abs_alpha_deg: f64,
    pub max_abs_beta_deg: f64,
    pub max_abs_p_dps: f64,
    pub max_abs_q_dps: f64,
    pub max_abs_r_dps: f64,
    pub theta_norm_max: f64,
    pub saturated_ticks: u64,
    sum_h2: f64,
    sum_v2: f64,
    sum_a2: f64,
    n_after: u64,
}

impl RunStats {
    /// Adds a tick; the RMS errors count ticks at or after `rms_from_s`.
    pub fn observe(&mut self, p: &PlantSample, c: &ControlSample, rms_from_s: f64) {
        self.max_abs_alpha_deg = self.max_abs_alpha_deg.max(p.alpha_deg.abs());
        self.max_abs_beta_deg = self.max_abs_beta_deg.max(p.beta_deg.abs());
        self.max_abs_p_dps = self.max_abs_p_dps.max(p.p_dps.abs());
        self.max_abs_q_dps = self.max_abs_q_dps.max(p.q_dps.abs());
        self.max_abs_r_dps = self.max_abs_r_dps.max(p.r_dps.abs());
        self.theta_norm_max = self.theta_norm_max.max(c.theta_norm);
        self.saturated_ticks += u64::from(c.saturated != 0);
        if p.t_s >= rms_from_s {
            self.sum_h2 += (p.altitude_cmd_ft - p.altitude_ft).powi(2);
            self.sum_v2 += (p.velocity_cmd_fps - p.velocity_fps).powi(2);
            self.sum_a2 += c.e_alpha_deg.powi(2);
            self.n_after += 1;
        }
    }

    /// RMS (h error ft, V error ft/s, α − α_m deg) over the counted ticks.
    pub fn rms(&self) -> (f64, f64, f64) {
        let n = self.n_after.max(1) as f64;
        ((self.sum_h2 / n).sqrt(), (self.sum_v2 / n).sqrt(), (self.sum_a2 / n).sqrt())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_number_of_a_csv_line_reads_back_to_the_same_bits() {
        let awkward = [0.1, -0.0, 1e21, -3e-7, 5e-324, f64::MAX, 1.0 / 3.0, 123456.789e10, 2.5e-308];
        let mut p = PlantSample { tick: 16_000, t_s: 160.0, fault_active: 5, command_status: command::DELAYED, ..Default::default() };
        let mut c = ControlSample { saturated: 1, ..Default::default() };
        let mut k = 0;
        let mut next = || {
            k += 1;
            awkward[k % awkward.len()] * (k as f64).sqrt()
        };
        for v in [&mut p.velocity_fps, &mut p.altitude_ft, &mut p.alpha_deg, &mut p.q_dps, &mut p.left_deg].into_iter().chain(&mut p.measured).chain(&mut p.gust) {
            *v = next();
        }
        for v in [&mut c.alpha_m_deg, &mut c.throttle, &mut c.theta_norm, &mut c.e_norm].into_iter().chain(&mut c.u_nom_deg).chain(&mut c.u_ad_deg) {
            *v = next();
        }
        let line = csv_line(&p, &c);
        let fields: Vec<&str> = line.split(',').collect();
        let names: Vec<&str> = CSV_HEADER.split(',').collect();
        assert_eq!(fields.len(), names.len(), "one field per header column");
        let col = |name: &str| fields[names.iter().position(|n| *n == name).unwrap()];
        let bits = |name: &str| col(name).parse::<f64>().unwrap().to_bits();
        assert_eq!(col("tick"), "16000");
        assert_eq!((col("saturated"), col("fault_active"), col("command_status")), ("1", "5", "2"));
        assert_eq!(bits("velocity_fps"), p.velocity_fps.to_bits());
        assert_eq!(bits("left_deg"), p.left_deg.to_bits());
        assert_eq!(bits("theta_norm"), c.theta_norm.to_bits());
        assert_eq!(bits("u_ad_r_deg"), c.u_ad_deg[2].to_bits());
        assert_eq!(bits("altitude_measured_ft"), p.measured[6].to_bits());
        assert_eq!(bits("gust_r_dps"), p.gust[5].to_bits());
        for (field, name) in fields.iter().zip(&names) {
            assert!(field.parse::<f64>().is_ok(), "{name} = {field:?} is a number");
        }
    }
}
