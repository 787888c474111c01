//! `simbus check`: a model file checked against the check cases it publishes (`checkData`).

use simbus_shared::files::{read_input_text, InputError};
use std::path::Path;

/// The largest model file read, as a scenario's model is read.
pub use sim::airframe::MAX_MODEL_BYTES;

/// Why a model could not be checked.
#[derive(Debug, thiserror::Error)]
pub enum CheckError {
    #[error(transparent)]
    Input(#[from] InputError),
    #[error(transparent)]
    Model(#[from] daveml::Error),
}

/// What checking a model found: the account for a person, and whether every shot passed.
pub struct ModelCheck {
    pub text: String,
    pub passed: bool,
}

/// Loads a DAVE-ML model (a file that is not one is refused with its element and line) and
/// flies every static shot of its `checkData`: a line a shot, and each output outside its
/// tolerance named with its line, what the model computes and what the file expects.
pub fn model(path: &Path) -> Result<ModelCheck, CheckError> {
    let text = read_input_text(path, "model", MAX_MODEL_BYTES)?;
    let model = daveml::parse(&text, path)?;
    let results = model.run_checks();
    let mut lines = vec![format!(
        "{}: {:?}: {} variables ({} inputs, {} outputs), {} check cases",
        path.display(),
        model.name,
        model.variables().len(),
        model.inputs().count(),
        model.outputs().count(),
        results.len()
    )];
    if results.is_empty() {
        lines.push("  no checkData: nothing to check against".into());
    }
    for r in &results {
        let failing: Vec<_> = r.outputs.iter().filter(|c| !c.passes()).collect();
        let name = format!("{:?}", r.name);
        if failing.is_empty() {
            let worst = r.outputs.iter().map(|c| (c.got - c.expected).abs()).fold(0.0, f64::max);
            lines.push(format!("  pass  {name:<44} {:>3} outputs, largest difference {worst:.1e}", r.outputs.len()));
        } else {
            lines.push(format!("  FAIL  {name:<44} {} of {} outputs outside their tolerance:", failing.len(), r.outputs.len()));
            for c in failing {
                lines.push(format!("        line {}: {} = {} where the file expects {} ± {}", c.line, c.id, c.got, c.expected, c.tolerance));
            }
            for c in r.internals.iter().filter(|c| !c.passes()) {
                lines.push(format!("        (on the way, line {}: {} = {} where the file has {})", c.line, c.id, c.got, c.expected));
            }
        }
    }
    let failed = results.iter().filter(|r| !r.passes()).count();
    if !results.is_empty() {
        lines.push(format!("  {} of {} check cases pass", results.len() - failed, results.len()));
    }
    Ok(ModelCheck { text: lines.join("\n") + "\n", passed: failed == 0 })
}
