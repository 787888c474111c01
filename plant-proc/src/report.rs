//! What the tools print: JSON for scripts (radians and seconds in matrices, degrees in named
//! angle fields) and tables with units for people.

use anyhow::Result;
use flight::linearize::{FirstOrder, Linearization, Oscillation, INPUTS, STATES};
use flight::trim::TrimPoint;
use flight::FlightError;
use serde_json::{json, Value};

fn trim_json(t: &TrimPoint) -> Value {
    json!({
        "velocity_fps": t.request.velocity_fps,
        "altitude_ft": t.request.altitude_ft,
        "gamma_deg": t.request.flight_path_rad.to_degrees(),
        "alpha_deg": t.alpha_rad.to_degrees(),
        "theta_deg": t.pitch_rad.to_degrees(),
        "elevator_deg": t.elevator_rad.to_degrees(),
        "throttle": t.throttle,
        "thrust_lbf": t.thrust_lbf,
        "mach": t.mach,
        "qbar_psf": t.qbar_psf,
        "q_trim_rad_s": t.state.rates_body_rad_s.y,
        "vdot_fps2": t.vdot_fps2,
        "steady": t.speed_hold.is_steady(),
        "speed_hold": t.speed_hold.describe(),
        "weight_lb": t.state.weight_lb,
        "residual": t.residual,
        "iterations": t.iterations,
        "mach_outside_data": t.mach_outside_data,
    })
}

fn print_json(v: &Value) -> Result<()> {
    simbus_shared::tell!("{}", serde_json::to_string_pretty(v)?);
    Ok(())
}

pub fn trim(t: &TrimPoint, json: bool) -> Result<()> {
    if json {
        return print_json(&trim_json(t));
    }
    simbus_shared::tell!("Trim at V = {:.1} ft/s, h = {:.0} ft, γ = {:.2}°  (W = {:.0} lb)", t.request.velocity_fps, t.request.altitude_ft, t.request.flight_path_rad.to_degrees(), t.state.weight_lb);
    simbus_shared::tell!("  Mach              {:>10.3}", t.mach);
    simbus_shared::tell!("  q̄                 {:>10.1} lbf/ft²", t.qbar_psf);
    simbus_shared::tell!("  α                 {:>10.3} deg", t.alpha_rad.to_degrees());
    simbus_shared::tell!("  θ                 {:>10.3} deg", t.pitch_rad.to_degrees());
    simbus_shared::tell!("  elevator δe       {:>10.3} deg", t.elevator_rad.to_degrees());
    simbus_shared::tell!("  throttle          {:>10.3}", t.throttle);
    simbus_shared::tell!("  thrust            {:>10.0} lbf", t.thrust_lbf);
    simbus_shared::tell!("  V̇                 {:>10.3} ft/s²", t.vdot_fps2);
    simbus_shared::tell!("  speed             {}", t.speed_hold.describe());
    simbus_shared::tell!("  residual          {:>10.2e} (scaled, {} iterations)", t.residual, t.iterations);
    if t.mach_outside_data {
        simbus_shared::tell!("  note: Mach beyond the flight data (M 0.8–6.0); derivatives held at the table edge");
    }
    Ok(())
}

fn matrix_json<const R: usize, const C: usize>(m: &nalgebra::SMatrix<f64, R, C>) -> Value {
    Value::Array((0..R).map(|i| json!((0..C).map(|j| m[(i, j)]).collect::<Vec<_>>())).collect())
}

fn oscillation_json(o: &Oscillation) -> Value {
    json!({"omega_rad_s": o.omega_rad_s, "zeta": o.zeta})
}

fn first_order_json(f: &FirstOrder) -> Value {
    json!({"eigenvalue": f.eigenvalue, "tau_s": f.tau_s})
}

pub fn linearization(t: &TrimPoint, l: &Linearization, json: bool) -> Result<()> {
    let m = &l.modes;
    if json {
        return print_json(&json!({
            "trim": trim_json(t),
            "states": STATES,
            "inputs": INPUTS,
            "a": matrix_json(&l.a),
            "b": matrix_json(&l.b),
            "lateral_states": ["beta", "p", "r", "phi"],
            "lateral_a": matrix_json(&l.lateral),
            "eigenvalues": l.eigenvalues.iter().map(|e| json!({"re": e.re, "im": e.im})).collect::<Vec<_>>(),
            "modes": {
                "short_period": oscillation_json(&m.short_period),
                "dutch_roll": m.dutch_roll.as_ref().map(oscillation_json),
                "roll": m.roll.as_ref().map(first_order_json),
                "spiral": m.spiral.as_ref().map(first_order_json),
            },
            "step_check": l.step_check,
        }));
    }
    trim(t, false)?;
    simbus_shared::tell!("\nA_p (x = [α β p q r], rad, rad/s; per s):");
    for (i, name) in STATES.iter().enumerate() {
        let row: Vec<String> = (0..5).map(|j| format!("{:>11.4e}", l.a[(i, j)])).collect();
        simbus_shared::tell!("  {name:>5}  {}", row.join(" "));
    }
    simbus_shared::tell!("B_p (u = [δa δe δr], rad):");
    for (i, name) in STATES.iter().enumerate() {
        let row: Vec<String> = (0..3).map(|j| format!("{:>11.4e}", l.b[(i, j)])).collect();
        simbus_shared::tell!("  {name:>5}  {}", row.join(" "));
    }
    simbus_shared::tell!("Eigenvalues of A_p (1/s):");
    for e in &l.eigenvalues {
        simbus_shared::tell!("  {:>10.4} {:+.4}i", e.re, e.im);
    }
    simbus_shared::tell!("Modes:");
    simbus_shared::tell!("  short period   ω = {:.3} rad/s, ζ = {:.3}", m.short_period.omega_rad_s, m.short_period.zeta);
    match &m.dutch_roll {
        Some(d) => simbus_shared::tell!("  Dutch roll     ω = {:.3} rad/s, ζ = {:.3}", d.omega_rad_s, d.zeta),
        None => simbus_shared::tell!("  Dutch roll     not oscillatory"),
    }
    for (name, mode) in [("roll", &m.roll), ("spiral", &m.spiral)] {
        match mode {
            Some(f) => simbus_shared::tell!("  {name:<14} λ = {:.4} 1/s, τ = {:.3} s", f.eigenvalue, f.tau_s),
            None => simbus_shared::tell!("  {name:<14} coupled (no real root)"),
        }
    }
    simbus_shared::tell!("  (central-difference step check: {:.1e} relative)", l.step_check);
    Ok(())
}

pub fn envelope(rows: &[(flight::trim::TrimRequest, Result<TrimPoint, FlightError>)], json: bool) -> Result<()> {
    if json {
        let points: Vec<Value> = rows
            .iter()
            .map(|(req, r)| match r {
                Ok(t) => json!({"velocity_fps": req.velocity_fps, "altitude_ft": req.altitude_ft, "trims": true, "trim": trim_json(t)}),
                Err(e) => json!({"velocity_fps": req.velocity_fps, "altitude_ft": req.altitude_ft, "trims": false, "reason": e.to_string()}),
            })
            .collect();
        let trimmed = rows.iter().filter(|(_, r)| r.is_ok()).count();
        return print_json(&json!({"trimmed": trimmed, "total": rows.len(), "points": points}));
    }
    simbus_shared::tell!("{:>9} {:>9} {:>6} {:>8} {:>8} {:>7}  result", "V ft/s", "h ft", "Mach", "α deg", "δe deg", "thr");
    for (req, r) in rows {
        match r {
            Ok(t) => simbus_shared::tell!(
                "{:>9.0} {:>9.0} {:>6.2} {:>8.2} {:>8.2} {:>7.2}  trims ({}){}",
                req.velocity_fps,
                req.altitude_ft,
                t.mach,
                t.alpha_rad.to_degrees(),
                t.elevator_rad.to_degrees(),
                t.throttle,
                if t.speed_hold.is_steady() { "steady" } else { "quasi-steady" },
                if t.mach_outside_data { ", Mach beyond data" } else { "" }
            ),
            Err(e) => simbus_shared::tell!("{:>9.0} {:>9.0} {:>6} {:>8} {:>8} {:>7}  {e}", req.velocity_fps, req.altitude_ft, "", "", "", ""),
        }
    }
    let trimmed = rows.iter().filter(|(_, r)| r.is_ok()).count();
    simbus_shared::tell!("{trimmed} of {} points trim", rows.len());
    Ok(())
}
