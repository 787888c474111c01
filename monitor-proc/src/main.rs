//! `monitor-proc`: subscribes to the bus and streams to Rerun. Not built yet (issues 4 and 5);
//! this binary says so instead of pretending.

fn main() -> std::process::ExitCode {
    eprintln!("monitor-proc: not implemented yet (the bus and the Rerun monitor are issues 4 and 5)");
    std::process::ExitCode::from(2)
}
