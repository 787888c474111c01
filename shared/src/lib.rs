//! # simbus-shared — the contract between the simbus processes
//!
//! What more than one program reads or writes, as types: the scenario schema ([`scenario`]), the
//! trajectory row and its CSV form ([`trajectory`]), `summary.json` ([`summary`]), a campaign's files ([`campaign`]), how those JSON files are read and written ([`files`]), who a run folder belongs to
//! ([`run_folder`]), the processes'
//! status and the runs' exit codes ([`status`]), and (feature `bus`) the bus messages, their wire
//! codes, services, run isolation and run-resource cleanup ([`bus`]), with the protocol version and the
//! unknown-code error that do not need the bus ([`wire`]).

pub mod args;
#[cfg(feature = "bus")]
pub mod bus;
pub mod campaign;
pub mod files;
pub mod interface;
pub mod run_folder;
pub mod scenario;
pub mod status;
#[cfg(feature = "bus")]
pub mod succession;
pub mod summary;
pub mod trace;
pub mod trajectory;
pub mod trajectory_tail;
pub mod viewer;
pub mod wire;

/// `eprintln!` that cannot panic: a process's log goes to a file in its run folder, and a log
/// line that cannot be written there (a full disk) is lost rather than taking the process — and
/// what it has yet to write, its summary above all — down with it.
#[macro_export]
macro_rules! say {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), $($arg)*);
    }};
}

/// `println!` (and, with `raw`, `print!`) that cannot panic: a standard output closed early
/// (`simbus run … | head -1`) loses what is printed, never the run or the files it wrote.
#[macro_export]
macro_rules! tell {
    (raw $($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = write!(std::io::stdout(), $($arg)*);
    }};
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($arg)*);
    }};
}
