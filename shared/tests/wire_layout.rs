//! The bus messages' layout — each type's size, alignment and field offsets — as the Python SDK
//! must mirror it: checked against `fixtures/wire_layout.json`, which `python/tests/test_wire.py`
//! checks the ctypes structures against. A change of a message changes the file
//! (`SIMBUS_WRITE_FIXTURES=1 cargo test -p simbus-shared --test wire_layout` rewrites it), and
//! then the Python side must follow.

use simbus_shared::bus::{CheckpointHeader, ControlCommand, ControlSample, ControllerInfo, Header, Observation, PlantSample, PlantState, Telemetry, WireCommand};
use std::collections::BTreeMap;
use std::mem::{align_of, offset_of, size_of};

macro_rules! layout {
    ($map:ident, $name:literal, $t:ty, [$($f:ident),* $(,)?]) => {{
        let fields: BTreeMap<&str, usize> = [$((stringify!($f), offset_of!($t, $f))),*].into_iter().collect();
        $map.insert($name, serde_json::json!({ "size": size_of::<$t>(), "align": align_of::<$t>(), "fields": fields }));
    }};
}

/// The codes of the messages' enumerated fields, as the Python SDK must write and read them.
fn codes() -> serde_json::Value {
    use simbus_shared::bus::{CommandFlags, ProcessFault, TickKind};
    use simbus_shared::scenario::Restart;
    let fault = |f: ProcessFault| {
        let mut st = PlantState::default();
        f.put(&mut st);
        (st.controller_fault, st.controller_fault_restart)
    };
    let crash = |restart| fault(ProcessFault::Crash { index: 0, restart, after_s: 0.0 });
    let restarts: BTreeMap<u32, &str> = [Restart::Warm, Restart::Cold, Restart::None].into_iter().map(|r| (crash(r).1, r.name())).collect();
    serde_json::json!({
        "PlantState.kind": { "normal": TickKind::Normal.code(), "last": TickKind::Last.code(), "end": TickKind::End.code() },
        "PlantState.controller_fault": { "none": fault(ProcessFault::None).0, "crash": crash(Restart::Warm).0, "hang": fault(ProcessFault::Hang { index: 0, duration_s: 0.0 }).0 },
        "PlantState.controller_fault_restart": restarts,
        "ControlCommand.flags": { "cold_join": CommandFlags::COLD_JOIN, "leaving": CommandFlags::LEAVING },
    })
}

#[test]
fn the_wire_layout_is_the_one_the_python_sdk_mirrors() {
    let mut m = BTreeMap::new();
    layout!(m, "simbus::Header", Header, [protocol, epoch, run_id, tick]);
    layout!(
        m,
        "simbus::Observation",
        Observation,
        [
            tick,
            t_s,
            dt_s,
            alpha_rad,
            beta_rad,
            p_rad_s,
            q_rad_s,
            r_rad_s,
            phi_rad,
            theta_rad,
            psi_rad,
            velocity_fps,
            altitude_ft,
            flight_path_rad,
            mach,
            qbar_psf,
            velocity_cmd_fps,
            altitude_cmd_ft,
            velocity_cmd_rate_fps2,
            altitude_cmd_rate_fps,
            latitude_rad,
            longitude_rad,
            velocity_north_fps,
            velocity_east_fps,
            velocity_down_fps
        ]
    );
    layout!(m, "simbus::WireCommand", WireCommand, [surfaces, surface_rad, throttle, speed_brake]);
    layout!(m, "simbus::Telemetry", Telemetry, [layout, len, values]);
    layout!(m, "simbus::ControlSample", ControlSample, [aileron_cmd_deg, elevator_cmd_deg, rudder_cmd_deg, throttle, speed_brake, telemetry]);
    layout!(
        m,
        "simbus::PlantSample",
        PlantSample,
        [
            tick,
            t_s,
            velocity_fps,
            altitude_ft,
            velocity_cmd_fps,
            altitude_cmd_ft,
            mach,
            qbar_psf,
            alpha_deg,
            beta_deg,
            p_dps,
            q_dps,
            r_dps,
            theta_deg,
            phi_deg,
            left_deg,
            right_deg,
            rudder_deg,
            fault_active,
            command_status,
            measured,
            gust,
            earth
        ]
    );
    layout!(
        m,
        "simbus::PlantState",
        PlantState,
        [header, kind, outcome, previous_applied, controller_fault, controller_fault_index, controller_fault_restart, controller_fault_s, observation, applied, sample]
    );
    layout!(m, "simbus::ControlCommand", ControlCommand, [header, flags, command, telemetry]);
    layout!(m, "simbus::ControllerInfo", ControllerInfo, [header, layout, len, tag, name, names, units]);
    layout!(m, "simbus::CheckpointHeader", CheckpointHeader, [header]);
    // The trajectory's fixed columns too: the Python SDK refuses a telemetry name that is one.
    // And every service's sizing: a peer that opens a service asking for more than its maker
    // gave it is refused by iceoryx2.
    let doc = serde_json::json!({
        "protocol": simbus_shared::wire::PROTOCOL_VERSION,
        "types": m,
        "trajectory_columns": simbus_shared::trajectory::FIXED_COLUMNS.to_vec(),
        "controllers_at_once": simbus_shared::bus::CONTROLLERS_AT_ONCE,
        "max_schedule_bytes": simbus_shared::files::MAX_SCHEDULE_BYTES,
        "services": simbus_shared::bus::SIZINGS,
        "codes": codes(),
    });
    let text = serde_json::to_string_pretty(&doc).unwrap() + "\n";
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/wire_layout.json");
    if std::env::var_os("SIMBUS_WRITE_FIXTURES").is_some() {
        std::fs::write(&path, &text).unwrap();
    }
    let committed = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(committed == text, "{} is not the wire's layout; rewrite it with SIMBUS_WRITE_FIXTURES=1 and bring python/simbus/wire.py into line:\n{text}", path.display());
}
