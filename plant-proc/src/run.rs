//! The closed loop in one process: the X-15 and the paper's controller stepped in lock-step at
//! the scenario's dt, exactly as the bus will step them (the same `flight` and `control` code),
//! writing `trajectory.csv` (one row a tick) and `summary.json`.

use anyhow::{bail, Context, Result};
use control::controller::{Command, Controller, ControllerConfig, Measurement, Output, Variant};
use control::schedule::{Grid, Schedule, Vec5, Weights};
use flight::actuators::{ActuatorConfig, Controls, Limits, SurfaceFaults, LEFT, RIGHT, RUDDER};
use flight::airdata::FlightData;
use flight::interp::Pchip;
use flight::mass::{MassModel, MassProperties};
use flight::state::State;
use flight::trim::{trim, EngineTrim, TrimRequest};
use flight::{X15Config, X15};
use serde_json::json;
use simbus_shared::scenario::{Fault, LimitSet, Scenario, Surface};
use std::io::Write;
use std::path::Path;
use std::time::Instant;

/// The command X_gc(t): PCHIP through the waypoints (C¹, monotone between them), held after.
pub struct CommandProfile {
    velocity: Pchip,
    altitude: Pchip,
}

impl CommandProfile {
    pub fn new(s: &Scenario) -> Self {
        let t: Vec<f64> = s.command.waypoints.iter().map(|w| w.t_s).collect();
        let v: Vec<f64> = s.command.waypoints.iter().map(|w| w.velocity_fps).collect();
        let h: Vec<f64> = s.command.waypoints.iter().map(|w| w.altitude_ft).collect();
        Self { velocity: Pchip::new(&t, &v), altitude: Pchip::new(&t, &h) }
    }

    pub fn at(&self, t_s: f64) -> Command {
        Command { velocity_fps: self.velocity.eval(t_s).0, altitude_ft: self.altitude.eval(t_s).0 }
    }
}

/// The plant as the scenario configures it.
pub fn plant_model(s: &Scenario) -> Result<X15> {
    let mass = MassProperties::x15_checked(s.aircraft.weight_lb)?;
    let limits = match s.aircraft.limits {
        LimitSet::Paper => Limits::paper(),
        LimitSet::Aircraft => Limits::aircraft(),
    };
    Ok(X15::new(X15Config { mass: MassModel::Constant(mass), actuators: ActuatorConfig { limits, ..ActuatorConfig::default() }, ..X15Config::default() }))
}

/// The controller configuration: the code's defaults, the scenario's overrides, then the CLI's
/// variant if given.
pub fn controller_config(s: &Scenario, variant: Option<Variant>, limits: &Limits) -> ControllerConfig {
    let c = &s.controller;
    let v = variant.or(c.variant.map(|v| match v {
        simbus_shared::scenario::Variant::Nominal => Variant::Nominal,
        simbus_shared::scenario::Variant::Adaptive => Variant::Adaptive,
        simbus_shared::scenario::Variant::AdaptiveOnly => Variant::AdaptiveOnly,
    }));
    let mut cfg = ControllerConfig::defaults(v.unwrap_or(Variant::Adaptive));
    if let Some(g) = c.gamma_x {
        cfg.adaptive.gamma_x = g;
    }
    if let Some(g) = c.gamma_d {
        cfg.adaptive.gamma_d = g;
    }
    if let Some(t) = c.theta_max {
        cfg.adaptive.theta_max = t;
    }
    if let Some(r) = c.channel_rates {
        cfg.adaptive.channel_rates = r;
    }
    if let Some(r) = c.reference_input {
        cfg.reference_input = match r {
            simbus_shared::scenario::ReferenceInput::None => control::controller::ReferenceInput::None,
            simbus_shared::scenario::ReferenceInput::OuterLoop => control::controller::ReferenceInput::OuterLoop,
        };
    }
    for (pid, over) in [(&mut cfg.speed_pid, c.speed_pid), (&mut cfg.altitude_pid, c.altitude_pid)] {
        if let Some(o) = over {
            (pid.kp, pid.ki, pid.kd, pid.derivative_filter_s) = (o.kp, o.ki, o.kd, o.derivative_filter_s);
        }
    }
    cfg.surface_limits_rad = [limits.aileron_rad, limits.elevator_rad.1.min(-limits.elevator_rad.0), limits.rudder_rad];
    cfg
}

/// Surface faults active at `t_s`.
pub fn faults_at(s: &Scenario, t_s: f64) -> SurfaceFaults {
    let mut f = SurfaceFaults::default();
    for fault in s.faults.iter().filter(|f| f.is_active(t_s)) {
        let index = |surface: &Surface| match surface {
            Surface::LeftStabilizer => LEFT,
            Surface::RightStabilizer => RIGHT,
            Surface::Rudder => RUDDER,
        };
        match fault {
            Fault::ChannelEffectiveness { lambda, .. } => {
                for i in 0..3 {
                    f.channel_effectiveness[i] *= lambda[i];
                }
            }
            Fault::SurfaceEffectiveness { surface, effectiveness, .. } => f.surface_effectiveness[index(surface)] *= effectiveness,
            Fault::StuckSurface { surface, .. } => f.stuck[index(surface)] = true,
        }
    }
    f
}

/// The measured fast and slow states.
pub fn measure(s: &State) -> (Measurement, FlightData) {
    let f = FlightData::of(s);
    let w = s.rates_body_rad_s;
    (Measurement { x_p: Vec5::new(f.alpha_rad, f.beta_rad, w.x, w.y, w.z), velocity_fps: f.velocity_fps, altitude_ft: f.altitude_ft }, f)
}

/// Checks that the command stays inside the schedule's covered region, every 0.1 s.
pub fn check_command(s: &Scenario, schedule: &Schedule, path: &Path) -> Result<()> {
    let profile = CommandProfile::new(s);
    let n = (s.duration_s / 0.1).ceil() as usize;
    for k in 0..=n {
        let t = (k as f64 * 0.1).min(s.duration_s);
        let c = profile.at(t);
        if !schedule.covers(c.velocity_fps, c.altitude_ft) {
            bail!(
                "{}: command.waypoints: at t = {t:.1} s the command (V {:.0} ft/s, h {:.0} ft) leaves the gain schedule's covered region (V {}–{} ft/s, h {}–{} ft, less the points that do not trim)",
                path.display(),
                c.velocity_fps,
                c.altitude_ft,
                schedule.grid.velocities_fps[0],
                schedule.grid.velocities_fps.last().unwrap(),
                schedule.grid.altitudes_ft[0],
                schedule.grid.altitudes_ft.last().unwrap()
            );
        }
    }
    Ok(())
}

const CSV_HEADER: &str = "tick,t_s,velocity_fps,altitude_ft,velocity_cmd_fps,altitude_cmd_ft,mach,qbar_psf,alpha_deg,beta_deg,p_dps,q_dps,r_dps,alpha_m_deg,beta_m_deg,p_m_dps,q_m_dps,r_m_dps,theta_deg,phi_deg,aileron_cmd_deg,elevator_cmd_deg,rudder_cmd_deg,elevator_outer_deg,throttle,speed_brake,left_deg,right_deg,rudder_deg,u_nom_a_deg,u_nom_e_deg,u_nom_r_deg,u_ad_a_deg,u_ad_e_deg,u_ad_r_deg,theta_norm,theta_x_norm,theta_d_norm,e_norm,saturated,fault_active";

/// Statistics accumulated over the run for the summary.
#[derive(Default)]
struct Stats {
    max_alpha: f64,
    max_beta: f64,
    max_p: f64,
    max_q: f64,
    max_r: f64,
    theta_max: f64,
    saturated_ticks: u64,
    sum_h2: f64,
    sum_v2: f64,
    sum_a2: f64,
    n_after: u64,
}

#[allow(clippy::too_many_arguments)]
fn csv_row(k: u64, t: f64, f: &FlightData, s: &State, cmd: &Command, o: &Output, saturated: bool, fault: bool) -> String {
    let d = f64::to_degrees;
    let w = s.rates_body_rad_s;
    // The reference model in absolute terms: X_p* + x_m = X_p − e.
    let (am, bm, pm, qm, rm) = (
        d(f.alpha_rad - o.error[0]),
        d(f.beta_rad - o.error[1]),
        d(w.x - o.error[2]),
        d(w.y - o.error[3]),
        d(w.z - o.error[4]),
    );
    let cols: [f64; 38] = [
        t,
        f.velocity_fps,
        f.altitude_ft,
        cmd.velocity_fps,
        cmd.altitude_ft,
        f.mach,
        f.qbar_psf,
        d(f.alpha_rad),
        d(f.beta_rad),
        d(w.x),
        d(w.y),
        d(w.z),
        am,
        bm,
        pm,
        qm,
        rm,
        d(f.pitch_rad),
        d(f.roll_rad),
        d(o.aileron_rad),
        d(o.elevator_rad),
        d(o.rudder_rad),
        d(o.elevator_outer_rad),
        o.throttle,
        o.speed_brake,
        d(s.surfaces_rad[LEFT]),
        d(s.surfaces_rad[RIGHT]),
        d(s.surfaces_rad[RUDDER]),
        d(o.u_nom[0]),
        d(o.u_nom[1]),
        d(o.u_nom[2]),
        d(o.u_ad[0]),
        d(o.u_ad[1]),
        d(o.u_ad[2]),
        o.theta_norm,
        o.theta_x_norm,
        o.theta_d_norm,
        o.error.norm(),
    ];
    let mut line = k.to_string();
    for v in &cols {
        line.push(',');
        line.push_str(&v.to_string());
    }
    line.push_str(if saturated { ",1" } else { ",0" });
    line.push_str(if fault { ",1" } else { ",0" });
    line
}

/// Runs a scenario in one process; writes the run folder; returns the summary.
pub fn run_in_process(path: &Path, variant: Option<Variant>, out: &Path) -> Result<serde_json::Value> {
    let scenario = Scenario::load(path)?;
    let model = plant_model(&scenario)?;
    let limits = model.config.actuators.limits;
    let schedule = Schedule::design(&model, Grid::default(), Weights::default());
    check_command(&scenario, &schedule, path)?;
    let config = controller_config(&scenario, variant, &limits);
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;

    let profile = CommandProfile::new(&scenario);
    let first = profile.at(0.0);
    let req = TrimRequest { velocity_fps: first.velocity_fps, altitude_ft: first.altitude_ft, flight_path_rad: 0.0, engine: EngineTrim::Lit };
    let t0 = trim(&model, &req).with_context(|| format!("{}: trimming at the first waypoint", path.display()))?;
    let mut state = t0.state;
    let mut controller = Controller::new(config, &schedule);

    let csv_path = out.join("trajectory.csv");
    let mut csv = std::io::BufWriter::new(std::fs::File::create(&csv_path).with_context(|| format!("creating {}", csv_path.display()))?);
    writeln!(csv, "{CSV_HEADER}")?;

    let dt = scenario.dt_s;
    let ticks = (scenario.duration_s / dt).round() as u64;
    let fault_start = scenario.faults.iter().map(|f| f.window().0).fold(f64::INFINITY, f64::min);
    let rms_from = if fault_start.is_finite() { fault_start } else { 0.0 };
    let div = scenario.divergence;
    let started = Instant::now();
    let mut stats = Stats::default();
    let (mut diverged_at, mut reason) = (None::<f64>, String::new());
    let mut done = 0u64;
    for k in 0..=ticks {
        let t = k as f64 * dt;
        let (m, f) = measure(&state);
        let cmd = profile.at(t);
        let o = controller.step(&m, &cmd, dt);
        let faults = faults_at(&scenario, t);
        let lim = config.surface_limits_rad;
        let saturated = o.aileron_rad.abs() >= lim[0] - 1e-12 || o.elevator_rad.abs() >= lim[1] - 1e-12 || o.rudder_rad.abs() >= lim[2] - 1e-12;
        writeln!(csv, "{}", csv_row(k, t, &f, &state, &cmd, &o, saturated, faults != SurfaceFaults::default()))?;
        done = k;

        let dg = f64::to_degrees;
        let w = state.rates_body_rad_s;
        stats.max_alpha = stats.max_alpha.max(dg(f.alpha_rad).abs());
        stats.max_beta = stats.max_beta.max(dg(f.beta_rad).abs());
        stats.max_p = stats.max_p.max(dg(w.x).abs());
        stats.max_q = stats.max_q.max(dg(w.y).abs());
        stats.max_r = stats.max_r.max(dg(w.z).abs());
        stats.theta_max = stats.theta_max.max(o.theta_norm);
        stats.saturated_ticks += saturated as u64;
        if t >= rms_from {
            stats.sum_h2 += (cmd.altitude_ft - f.altitude_ft).powi(2);
            stats.sum_v2 += (cmd.velocity_fps - f.velocity_fps).powi(2);
            stats.sum_a2 += dg(o.error[0]).powi(2);
            stats.n_after += 1;
        }
        if dg(f.alpha_rad).abs() > div.max_abs_alpha_deg {
            (diverged_at, reason) = (Some(t), format!("|α| = {:.1}° > {}°", dg(f.alpha_rad).abs(), div.max_abs_alpha_deg));
        } else if dg(f.beta_rad).abs() > div.max_abs_beta_deg {
            (diverged_at, reason) = (Some(t), format!("|β| = {:.1}° > {}°", dg(f.beta_rad).abs(), div.max_abs_beta_deg));
        } else if f.altitude_ft < div.min_altitude_ft {
            (diverged_at, reason) = (Some(t), format!("altitude {:.0} ft < {} ft", f.altitude_ft, div.min_altitude_ft));
        }
        if diverged_at.is_some() || k == ticks {
            break;
        }
        let controls = Controls { elevator_rad: o.elevator_rad, aileron_rad: o.aileron_rad, rudder_rad: o.rudder_rad, throttle: o.throttle, speed_brake: o.speed_brake };
        match model.try_step(&state, &controls, &faults, dt) {
            Ok(next) => state = next,
            Err(e) => {
                (diverged_at, reason) = (Some(t + dt), format!("plant: {e}"));
                break;
            }
        }
    }
    csv.flush()?;
    let wall = started.elapsed().as_secs_f64();
    let n = stats.n_after.max(1) as f64;
    let summary = json!({
        "scenario": scenario.name,
        "scenario_file": path.display().to_string(),
        "controller": config.variant.name(),
        "mode": "in-process",
        "dt_s": dt,
        "ticks": done + 1,
        "sim_time_s": done as f64 * dt,
        "wall_time_s": wall,
        "completed": diverged_at.is_none(),
        "diverged": diverged_at.is_some(),
        "diverged_at_s": diverged_at,
        "divergence_reason": if reason.is_empty() { serde_json::Value::Null } else { json!(reason) },
        "controller_restarts": 0,
        "monitor_dropped": 0,
        "max_abs_deg": {"alpha": stats.max_alpha, "beta": stats.max_beta},
        "max_abs_dps": {"p": stats.max_p, "q": stats.max_q, "r": stats.max_r},
        "rms_error_after_fault": {"h_ft": (stats.sum_h2 / n).sqrt(), "V_fps": (stats.sum_v2 / n).sqrt(), "alpha_deg": (stats.sum_a2 / n).sqrt(), "from_s": rms_from},
        "theta_norm_max": stats.theta_max,
        "saturated_ticks": stats.saturated_ticks,
        "faults": scenario.faults.iter().map(|f| { let (s, e) = f.window(); json!({"kind": f.name(), "start_s": s, "end_s": e}) }).collect::<Vec<_>>(),
        "schedule_points": schedule.kept().count(),
    });
    let summary_path = out.join("summary.json");
    std::fs::write(&summary_path, serde_json::to_string_pretty(&summary)? + "\n").with_context(|| format!("writing {}", summary_path.display()))?;
    Ok(summary)
}
