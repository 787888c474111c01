//! A loaded model: its variables, and the program that computes them, in dependency order.

use crate::check::StaticShot;
use crate::math::Expr;
use crate::table::{Gridded, Lookup};
use std::collections::HashMap;
use std::path::PathBuf;

/// Where a variable's value comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// Given by the caller (`isInput`, or nothing computes it and it has no `initialValue`).
    Input,
    /// Its `initialValue`, fixed.
    Constant,
    /// A `calculation` or a `function`'s output.
    Computed,
}

/// A `variableDef`.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    /// `varID`: what calculations and functions refer to.
    pub id: String,
    /// `name`: what check data and other tools refer to (the AIAA standard names, often).
    pub name: String,
    pub units: String,
    /// `sign`: the file's words for the positive sense ("trailing edge down", "left roll"), or
    /// empty. A reader that maps a variable onto its own sign convention reads it here.
    pub sign: String,
    pub role: Role,
    pub initial: Option<f64>,
    /// `minValue`, `maxValue`: the value is limited to them whenever it is set or computed.
    pub min: Option<f64>,
    pub max: Option<f64>,
    pub is_output: bool,
    pub is_state: bool,
    pub is_state_derivative: bool,
    /// The line of its `variableDef`.
    pub line: u32,
}

/// One step of the program: a variable computed, then limited.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Step {
    pub out: usize,
    pub low: f64,
    pub high: f64,
    pub how: How,
}

#[derive(Debug, Clone, PartialEq)]
pub(crate) enum How {
    Calculate(Expr),
    Lookup { table: usize, arguments: Vec<usize>, lookups: Vec<Lookup> },
}

/// A DAVE-ML model, checked and compiled: evaluating it runs its steps over a value array.
#[derive(Debug, Clone)]
pub struct Model {
    pub file: PathBuf,
    /// The `fileHeader`'s name.
    pub name: String,
    pub(crate) variables: Vec<Variable>,
    pub(crate) by_id: HashMap<String, usize>,
    pub(crate) tables: Vec<Gridded>,
    pub(crate) steps: Vec<Step>,
    /// The inputs with declared limits, limited at every evaluation.
    pub(crate) limited_inputs: Vec<usize>,
    pub(crate) checks: Vec<StaticShot>,
}

impl Model {
    pub fn variables(&self) -> &[Variable] {
        &self.variables
    }

    pub fn variable(&self, slot: usize) -> &Variable {
        &self.variables[slot]
    }

    /// The slot of a variable by `varID`.
    pub fn slot(&self, id: &str) -> Option<usize> {
        self.by_id.get(id).copied()
    }

    /// The slot of a variable by `varID`, else by its `name` when exactly one variable has it.
    pub fn find(&self, id_or_name: &str) -> Option<usize> {
        find_in(&self.variables, &self.by_id, id_or_name)
    }

    pub fn inputs(&self) -> impl Iterator<Item = &Variable> {
        self.variables.iter().filter(|v| v.role == Role::Input)
    }

    pub fn outputs(&self) -> impl Iterator<Item = &Variable> {
        self.variables.iter().filter(|v| v.is_output)
    }

    /// The file's `checkData` static shots.
    pub fn checks(&self) -> &[StaticShot] {
        &self.checks
    }

    /// A value array for [`Model::evaluate`]: constants and inputs at their `initialValue`
    /// (limited), inputs without one at NaN (so that an input left unset shows in the outputs).
    pub fn values(&self) -> Vec<f64> {
        self.variables.iter().map(|v| limit(v.initial.unwrap_or(f64::NAN), v)).collect()
    }

    /// Computes every computed variable from the inputs and constants in `values` (a
    /// [`Model::values`] array with the inputs set), limiting inputs and results to their
    /// declared limits.
    #[inline]
    pub fn evaluate(&self, values: &mut [f64]) {
        for &i in &self.limited_inputs {
            values[i] = limit(values[i], &self.variables[i]);
        }
        let mut x = [0.0; crate::table::MAX_DIMENSIONS];
        for step in &self.steps {
            let value = match &step.how {
                How::Calculate(e) => e.eval(values),
                How::Lookup { table, arguments, lookups } => {
                    for (d, a) in arguments.iter().enumerate() {
                        x[d] = values[*a];
                    }
                    self.tables[*table].eval(&x[..arguments.len()], lookups)
                }
            };
            values[step.out] = value.clamp(step.low, step.high);
        }
    }
}

/// [`Model::find`] over a model's variables and their index by `varID` (also what the loader
/// resolves check signals with, before the model is whole).
pub(crate) fn find_in(variables: &[Variable], by_id: &HashMap<String, usize>, id_or_name: &str) -> Option<usize> {
    by_id.get(id_or_name).copied().or_else(|| {
        let mut named = variables.iter().enumerate().filter(|(_, v)| v.name == id_or_name).map(|(i, _)| i);
        match (named.next(), named.next()) {
            (Some(i), None) => Some(i),
            _ => None,
        }
    })
}

/// A value limited to a variable's declared limits.
pub(crate) fn limit(x: f64, v: &Variable) -> f64 {
    x.clamp(v.min.unwrap_or(f64::NEG_INFINITY), v.max.unwrap_or(f64::INFINITY))
}
