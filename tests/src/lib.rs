//! Process-level tests of the simbus binaries live in `tests/tests/`; the trio tests arrive with
//! the bus (issue 4). The plant's command-line contract is tested in `plant-proc/tests/cli.rs`.
