//! `controller-proc`: the paper's controller behind the bus. Not built yet: the controller
//! (issue 3) and the bus (issue 4) come next. This binary says so instead of pretending.

fn main() -> std::process::ExitCode {
    eprintln!("controller-proc: not implemented yet (the controller and the bus are issues 3 and 4)");
    std::process::ExitCode::from(2)
}
