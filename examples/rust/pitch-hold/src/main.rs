//! `pitch-hold` on the bus: what a launcher's `--controller-cmd` runs.

fn main() -> std::process::ExitCode {
    simbus_controller::bus::main(&mut pitch_hold::PitchHold::default(), simbus_controller::bus::Options::from_env())
}
