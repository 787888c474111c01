//! # daveml — aircraft models as data (DAVE-ML 2.0, ANSI/AIAA S-119)
//!
//! A DAVE-ML file (`DAVEfunc`) declares variables with units and limits, breakpoint sets,
//! gridded tables, functions that look variables up in them, calculations in MathML, and the
//! file's own check cases. [`parse`] reads one, resolves every reference, compares units, sizes
//! every table against its breakpoints and orders the definitions (refusing cycles), and compiles
//! it once into a [`Model`]: evaluating the model is then a walk over its steps, each a table
//! lookup or a small expression tree over a value array.
//!
//! | module | job |
//! |---|---|
//! | [`parse`](mod@parse) | the XML to a checked model |
//! | [`aiaa`] | what the standard's surface names and `sign` words mean to a reader |
//! | [`math`] | the MathML subset, as expression trees |
//! | [`table`] | n-dimensional gridded interpolation |
//! | [`model`] | the compiled model and its evaluation |
//! | [`check`] | the file's `checkData` static shots |
//! | [`error`] | what a refused file says: file, line, element, why |
//!
//! Reference: AIAA, *Flight Dynamics Model Exchange Standard*, ANSI/AIAA S-119-2011, and the
//! DAVE-ML 2.0 reference manual (daveml.org). The crate does no I/O: the caller reads the file.

pub mod aiaa;
pub mod check;
pub mod error;
pub mod math;
pub mod model;
pub mod parse;
pub mod table;

pub use check::{Compared, ShotResult, StaticShot};
pub use error::{Error, ErrorKind, Place};
pub use model::{Model, Role, Variable};
pub use parse::parse;
