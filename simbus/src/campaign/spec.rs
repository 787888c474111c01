//! The campaign file and its expansion into cases.
//!
//! ```toml
//! name = "paper-elevator-sweep"
//! base = "../scenarios/paper-elevator-channel-loss.toml"  # relative to this file
//! controllers = ["nominal", "adaptive", "adaptive-only"]
//!
//! [[parameter]]
//! name = "lambda_e"                                  # its campaign.csv column
//! set = "fault[0].lambda[1]"                         # the base scenario's key(s) it sets
//! values = [1.0, 0.9, 0.8]                           # a grid axis
//!
//! [sample]                                           # instead of the grid: a seeded sample
//! cases = 40                                         # draws, each flown by every controller
//! seed = 7                                           # parameters then give min/max (uniform)
//! ```
//!
//! A grid is every combination of the parameters' values, flown by every controller. A sample
//! draws `cases` parameter sets (uniform in [min, max], or one of `values`) from a ChaCha8
//! stream seeded with `seed`, the same draws for every controller, so variants are compared on
//! the same faults. Every case's scenario is the base scenario with the keys set, validated as
//! any scenario is, before anything runs.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Deserialize;
use simbus_shared::args::shortest;
use simbus_shared::files;
use simbus_shared::scenario::{Scenario, Variant, MAX_FILE_BYTES};
use std::path::{Path, PathBuf};
use thiserror::Error;

#[derive(Debug, Error)]
pub enum SpecError {
    #[error(transparent)]
    Read(#[from] files::InputError),
    #[error("{path}: {message}")]
    Invalid { path: PathBuf, message: String },
}

/// A parameter value: a number or a word (a surface, a signal).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(untagged)]
pub enum Value {
    Number(f64),
    Text(String),
}

impl Value {
    pub fn to_toml(&self) -> toml::Value {
        match self {
            // Whole numbers that are used as integers (ticks, seeds) stay integers: every one a
            // float holds exactly, to 2⁵³.
            Value::Number(v) if v.fract() == 0.0 && v.abs() <= MAX_WHOLE => toml::Value::Integer(*v as i64),
            Value::Number(v) => toml::Value::Float(*v),
            Value::Text(t) => toml::Value::String(t.clone()),
        }
    }

    /// As a CSV cell and in case names: numbers in their shortest exact form, with an exponent
    /// when that is shorter (1e308 is not 309 digits, which no case name could hold); −0 is 0
    /// (the scenario it sets is 0's, so it names 0's case).
    pub fn cell(&self) -> String {
        match self {
            Value::Number(v) => simbus_shared::args::shortest(*v + 0.0),
            Value::Text(t) => t.clone(),
        }
    }

    #[cfg(test)]
    pub fn number(&self) -> Option<f64> {
        match self {
            Value::Number(v) => Some(*v),
            Value::Text(_) => None,
        }
    }
}

/// One or several scenario keys.
#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
pub enum Keys {
    One(String),
    Many(Vec<String>),
}

impl Keys {
    pub fn list(&self) -> Vec<&str> {
        match self {
            Keys::One(k) => vec![k.as_str()],
            Keys::Many(v) => v.iter().map(String::as_str).collect(),
        }
    }
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Parameter {
    pub name: String,
    pub set: Keys,
    pub values: Option<Vec<Value>>,
    pub min: Option<f64>,
    pub max: Option<f64>,
    /// Draw whole numbers (ticks, seeds) in a sample.
    #[serde(default)]
    pub integer: bool,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sample {
    pub cases: usize,
    pub seed: u64,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CampaignFile {
    pub name: String,
    #[serde(default)]
    pub description: String,
    pub base: PathBuf,
    pub controllers: Vec<Variant>,
    /// Keys set the same in every case (e.g. `"divergence.max_altitude_error_ft" = 5000.0`);
    /// missing tables and keys are created.
    #[serde(default)]
    pub fixed: toml::Table,
    #[serde(rename = "parameter")]
    pub parameters: Vec<Parameter>,
    pub sample: Option<Sample>,
}

/// One case: a controller and the parameters' values, with the scenario they make.
#[derive(Debug, Clone)]
pub struct Case {
    pub id: String,
    pub controller: Variant,
    pub values: Vec<Value>,
    pub scenario_text: String,
}

impl Case {
    /// The case's scenario, read and its aircraft built (named by the case id in errors).
    pub fn prepared(&self) -> anyhow::Result<sim::Prepared> {
        let path = Path::new(&self.id);
        sim::Prepared::parse(&self.scenario_text, path)
    }
}

/// A campaign ready to run.
#[derive(Debug)]
pub struct Campaign {
    pub path: PathBuf,
    pub file: CampaignFile,
    pub base_path: PathBuf,
    pub cases: Vec<Case>,
}

/// Most cases one campaign may expand to.
pub const MAX_CASES: usize = 100_000;

impl Campaign {
    pub fn load(path: &Path) -> Result<Self, SpecError> {
        let text = files::read_input_text(path, "campaign", MAX_FILE_BYTES)?;
        let invalid = |message: String| SpecError::Invalid { path: path.into(), message };
        let file: CampaignFile = toml::from_str(&text).map_err(|e| invalid(e.to_string()))?;
        // The name makes the default folder (runs/campaign-<name>) and every case's scenario name.
        files::check_name("`name`", &file.name).map_err(invalid)?;
        let base_path = path.parent().unwrap_or(Path::new(".")).join(&file.base);
        let base_text = Scenario::read(&base_path).map_err(|e| invalid(format!("`base`: {e}")))?;
        Scenario::parse(&base_text, &base_path).map_err(|e| invalid(format!("`base`: {e}")))?;
        let mut base: toml::Table = toml::from_str(&base_text).map_err(|e| invalid(format!("`base`: {e}")))?;
        // A DAVE-ML aircraft's files are relative to the base scenario; each case's scenario is
        // read from elsewhere (the plan, a case folder), so they are made absolute here.
        let base_dir = std::path::absolute(base_path.parent().unwrap_or(Path::new("."))).unwrap_or_else(|_| base_path.parent().unwrap_or(Path::new(".")).to_path_buf());
        // A control law given as data too (`controller.daveml.law`).
        for (section, keys) in [("aircraft", &["aero", "inertia", "propulsion"][..]), ("controller", &["law"][..])] {
            let Some(files) = base.get_mut(section).and_then(|a| a.get_mut("daveml")).and_then(toml::Value::as_table_mut) else { continue };
            for key in keys {
                if let Some(toml::Value::String(p)) = files.get_mut(*key) {
                    if Path::new(p.as_str()).is_relative() {
                        *p = base_dir.join(p.as_str()).display().to_string();
                    }
                }
            }
        }
        let mut fixed = Vec::new();
        flatten("", &file.fixed, &mut fixed);
        // One place, one value: two fixed keys of one place (`lambda[1]`, `lambda[01]`) or one
        // inside another (`fault[0].lambda`, `fault[0].lambda[1]`) would keep only the last.
        let fixed_places: Vec<(String, Vec<String>)> =
            fixed.iter().map(|(k, _)| (k.clone(), place(k).ok_or_else(|| invalid(format!("`fixed.{k}`: not a key (name.name[index]…)"))))).map(|(k, p)| p.map(|p| (k, p))).collect::<Result<_, _>>()?;
        for (i, (key, at)) in fixed_places.iter().enumerate() {
            if let Some((place, why)) = campaign_place(at) {
                return Err(invalid(format!("`fixed.{key}`: {place} is the campaign's to set ({why}); the fixed value would never fly")));
            }
            if let Some((other, _)) = fixed_places[..i].iter().find(|(_, q)| overlap(q, at)) {
                if other == key {
                    return Err(invalid(format!("`fixed.{key}` is given twice (as a key and inside a table): fix it once")));
                }
                return Err(invalid(format!("`fixed.{key}` and `fixed.{other}` set one place: fix it once")));
            }
        }
        // The fixed places the base already has: a parameter may sweep a place a fixed key made
        // (the base lacks it), never one the base has (the fixed value would never fly).
        let mut in_base = vec![];
        for (key, value) in fixed {
            if lookup(&mut base, &key).is_some() {
                in_base.push(key.clone());
            }
            *create(&mut base, &key).ok_or_else(|| invalid(format!("`fixed.{key}`: no such place in the base scenario")))? = value;
        }

        if file.controllers.is_empty() {
            return Err(invalid("`controllers` is empty: name at least one of nominal, adaptive, adaptive-only".into()));
        }
        if let Some((i, c)) = file.controllers.iter().enumerate().find(|(i, c)| file.controllers[..*i].contains(c)) {
            return Err(invalid(format!("`controllers[{i}]` = {:?} is named twice: each controller flies every case once", c.name())));
        }
        if file.parameters.is_empty() {
            return Err(invalid("no [[parameter]]: a campaign sweeps at least one".into()));
        }
        for (i, p) in file.parameters.iter().enumerate() {
            let field = |f: &str| format!("parameter[{i}].{f}");
            if p.name.is_empty() || !p.name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
                return Err(invalid(format!("`{}` = {:?}: letters, digits and _ only (it names a campaign.csv column)", field("name"), p.name)));
            }
            if file.parameters[..i].iter().any(|q| q.name == p.name) {
                return Err(invalid(format!("`{}` = {:?} is used twice", field("name"), p.name)));
            }
            let keys = p.set.list();
            if keys.is_empty() {
                return Err(invalid(format!("`{}` is empty: a parameter sets at least one key of the base scenario", field("set"))));
            }
            for (n, key) in keys.iter().enumerate() {
                let at = place(key).ok_or_else(|| invalid(format!("`{}` = {key:?}: not a key (name.name[index]…, e.g. \"fault[0].lambda[1]\")", field("set"))))?;
                if let Some((place, why)) = campaign_place(&at) {
                    return Err(invalid(format!("`{}` = {key:?}: {place} is the campaign's to set ({why}): its cases would fly alike under other names", field("set"))));
                }
                if let Some(place) = adaptive_place(&at, &file.controllers) {
                    return Err(invalid(format!(
                        "`{}` = {key:?}: {place} is the adaptive law's, and the campaign flies only the nominal controller (no adaptive law): its cases would fly alike",
                        field("set")
                    )));
                }
                // Two parameters on one place, or one inside another's (`fault[0]` and
                // `fault[0].lambda[1]`), would fly the last one's value under both names.
                let earlier = file.parameters[..i].iter().enumerate().flat_map(|(j, q)| q.set.list().into_iter().map(move |k| (j, q, k)));
                for (j, q, k) in earlier {
                    if place(k).is_some_and(|other| overlap(&other, &at)) {
                        return Err(invalid(format!("`{}` = {key:?} and parameter[{j}] ({:?}) = {k:?} set one place: one place, one parameter", field("set"), q.name)));
                    }
                }
                if let Some(k) = keys[..n].iter().find(|k| place(k).is_some_and(|other| overlap(&other, &at))) {
                    return Err(invalid(format!("`{}` holds {key:?} and {k:?}, which set one place: name it once", field("set"))));
                }
                // A fixed key may make the place a parameter sweeps (the base lacks it); a fixed
                // key above it sets it whole, and nothing is left to sweep.
                if let Some((k, _)) = fixed_places.iter().find(|(_, f)| f.len() < at.len() && at.starts_with(f)) {
                    return Err(invalid(format!("`{}` = {key:?} lies inside `fixed.{k}`, which sets it whole: fix the leaves, or sweep {k:?} itself", field("set"))));
                }
                if let Some((k, _)) = fixed_places.iter().find(|(k, f)| in_base.contains(k) && overlap(f, &at)) {
                    return Err(invalid(format!("`{}` = {key:?} is also fixed (`fixed.{k}`), a place the base scenario has: the fixed value would never fly; sweep it or fix it", field("set"))));
                }
                if lookup(&mut base, key).is_none() {
                    return Err(invalid(format!("`{}` = {key:?}: the base scenario has no such key (e.g. \"fault[0].start_s\", \"fault[0].lambda[1]\")", field("set"))));
                }
            }
            match (&file.sample, &p.values, p.min, p.max) {
                (None, Some(v), None, None) if !v.is_empty() => {}
                (None, Some(_), _, _) if p.min.is_some() || p.max.is_some() => {
                    return Err(invalid(format!("`{}`: a grid parameter sweeps its `values` alone; min/max are for a [sample]", field("min"))))
                }
                (None, _, _, _) => return Err(invalid(format!("`{}`: a grid parameter gives a non-empty `values` list (min/max are for a [sample])", field("values")))),
                (Some(_), Some(v), None, None) if !v.is_empty() => {}
                (Some(_), None, Some(lo), Some(hi)) if p.integer && lo.is_finite() && hi.is_finite() && lo.ceil() > hi.floor() => {
                    return Err(invalid(format!("`{}`: min = {}, max = {} holds no whole number (integer = true)", field("min"), shortest(lo), shortest(hi))));
                }
                // A whole number past 2⁵³ is not exact in a float, nor past 2⁶³ in the draw.
                (Some(_), None, Some(lo), Some(hi)) if p.integer && (lo.abs() > MAX_WHOLE || hi.abs() > MAX_WHOLE) => {
                    return Err(invalid(format!(
                        "`{}`: min = {}, max = {}: integer = true draws whole numbers within ±2⁵³ ({}), where a float holds each exactly",
                        field("min"),
                        shortest(lo),
                        shortest(hi),
                        MAX_WHOLE
                    )));
                }
                // Drawn as lo + u (hi − lo): a width past the largest float (−1e308 to 1e308)
                // draws nothing.
                (Some(_), None, Some(lo), Some(hi)) if lo.is_finite() && hi.is_finite() && lo <= hi && !(hi - lo).is_finite() => {
                    return Err(invalid(format!("`{}`: min = {}, max = {} is wider than a float holds (max − min overflows): sample a narrower range", field("min"), shortest(lo), shortest(hi))));
                }
                (Some(_), None, Some(lo), Some(hi)) if lo.is_finite() && hi.is_finite() && lo <= hi => {}
                (Some(_), values, _, _) => {
                    let key = if values.is_some() { "values" } else { "min" };
                    return Err(invalid(format!("`{}`: a sampled parameter gives either `values` to choose from or finite `min` ≤ `max`", field(key))));
                }
            }
        }
        let combos = match &file.sample {
            None => {
                // The grid's size before it is built: a product of value lists can be far past
                // what memory holds (eight parameters of ten values are 10⁸ cases).
                let sizes: Vec<usize> = file.parameters.iter().map(|p| p.values.as_deref().map_or(0, <[Value]>::len)).collect();
                let cases = sizes.iter().chain([&file.controllers.len()]).try_fold(1usize, |n, &k| n.checked_mul(k).filter(|&n| n <= MAX_CASES));
                if cases.is_none() {
                    let shown = file.parameters.iter().zip(&sizes).map(|(p, k)| format!("{} ({k})", p.name)).collect::<Vec<_>>().join(" × ");
                    return Err(invalid(format!("the grid {shown} × {} controllers is more than {MAX_CASES} cases: sweep fewer values, or draw cases with [sample]", file.controllers.len())));
                }
                grid(&file.parameters)
            }
            Some(s) => {
                if s.cases == 0 || s.cases > MAX_CASES {
                    return Err(invalid(format!("`sample.cases` = {}: 1 to {MAX_CASES}", s.cases)));
                }
                sample(&file.parameters, s)
            }
        };
        if combos.len() * file.controllers.len() > MAX_CASES {
            let what = if file.sample.is_some() { "`sample.cases`" } else { "the grid" };
            return Err(invalid(format!("{what} ({}) × {} controllers is {} cases: at most {MAX_CASES}", combos.len(), file.controllers.len(), combos.len() * file.controllers.len())));
        }
        let mut cases: Vec<Case> = Vec::with_capacity(combos.len() * file.controllers.len());
        // Each id's case, for the check that no two parameter sets name one case (a search of
        // the list made a 100,000-case plan take minutes).
        let mut named: std::collections::HashMap<String, usize> = std::collections::HashMap::with_capacity(cases.capacity());
        for (n, values) in combos.iter().enumerate() {
            let mut table = base.clone();
            for (p, v) in file.parameters.iter().zip(values) {
                for key in p.set.list() {
                    // Every place was found in the base, and no parameter's lies inside another's.
                    let slot = lookup(&mut table, key).ok_or_else(|| invalid(format!("`{}`: {key:?} is gone from the case's scenario", p.name)))?;
                    *slot = v.to_toml();
                }
            }
            let id_values = match &file.sample {
                None => file.parameters.iter().zip(values).map(|(p, v)| format!("{}={}", p.name, v.cell())).collect::<Vec<_>>().join("__"),
                Some(_) => format!("s{n:05}"),
            };
            let scenario_name = format!("{}-{}", file.name, sanitize(&id_values));
            table.insert("name".into(), toml::Value::String(scenario_name.clone()));
            let scenario_text = toml::to_string(&table).map_err(|e| invalid(format!("case {id_values}: {e}")))?;
            Scenario::parse(&scenario_text, Path::new(&scenario_name)).map_err(|e| {
                let what = file.parameters.iter().zip(values).map(|(p, v)| format!("{} = {}", p.name, v.cell())).collect::<Vec<_>>().join(", ");
                invalid(format!("the case with {what} is not a valid scenario: {e}"))
            })?;
            for &controller in &file.controllers {
                let id = sanitize(&format!("{}__{id_values}", controller.name()));
                files::check_name("a case's id", &id).map_err(|e| invalid(format!("{e}: name the parameters more briefly")))?;
                if let Some(&other) = named.get(&id) {
                    let show = |v: &[Value]| v.iter().map(Value::cell).collect::<Vec<_>>().join(", ");
                    let (a, b) = (show(&cases[other].values), show(values));
                    if a != b {
                        return Err(invalid(format!("the parameter sets ({a}) and ({b}) name the same case id {id} (a case id keeps letters, digits, `.`, `=`, `_` and `-`, the rest become `_`): give values that differ in those")));
                    }
                    return Err(invalid(format!("the parameter sets ({a}) and ({b}) name the same case {id}: give each value once")));
                }
                named.insert(id.clone(), cases.len());
                cases.push(Case { id, controller, values: values.clone(), scenario_text: scenario_text.clone() });
            }
        }
        Ok(Self { path: path.into(), file, base_path, cases })
    }

    pub fn parameter_names(&self) -> Vec<&str> {
        self.file.parameters.iter().map(|p| p.name.as_str()).collect()
    }
}

/// 2⁵³: the largest whole number below which every whole number is a float.
const MAX_WHOLE: f64 = 9_007_199_254_740_992.0;

fn grid(params: &[Parameter]) -> Vec<Vec<Value>> {
    let mut out: Vec<Vec<Value>> = vec![Vec::new()];
    for p in params {
        let values = p.values.as_deref().unwrap_or_default();
        out = out.iter().flat_map(|head| values.iter().map(move |v| [head.clone(), vec![v.clone()]].concat())).collect();
    }
    out
}

fn sample(params: &[Parameter], s: &Sample) -> Vec<Vec<Value>> {
    let mut rng = ChaCha8Rng::seed_from_u64(s.seed);
    (0..s.cases)
        .map(|_| {
            params
                .iter()
                .map(|p| match (&p.values, p.min, p.max) {
                    (Some(v), _, _) => v[rng.random_range(0..v.len())].clone(),
                    (None, Some(lo), Some(hi)) if p.integer => Value::Number(rng.random_range(lo.ceil() as i64..=hi.floor() as i64) as f64),
                    (None, Some(lo), Some(hi)) => Value::Number(if lo == hi { lo } else { rng.random_range(lo..hi) }),
                    _ => unreachable!("checked when loading"),
                })
                .collect()
        })
        .collect()
}

/// A scenario key such as `fault[0].lambda[1]` or `duration_s`, in a TOML table.
fn lookup<'a>(table: &'a mut toml::Table, key: &str) -> Option<&'a mut toml::Value> {
    let mut parts = key.split('.');
    let first = parts.next()?;
    let (name, index) = split_index(first)?;
    let mut v = table.get_mut(name)?;
    if let Some(i) = index {
        v = v.as_array_mut()?.get_mut(i)?;
    }
    for part in parts {
        let (name, index) = split_index(part)?;
        v = v.as_table_mut()?.get_mut(name)?;
        if let Some(i) = index {
            v = v.as_array_mut()?.get_mut(i)?;
        }
    }
    Some(v)
}

/// The leaves of a table as dotted keys: `[fixed] divergence.x = 1` (a nested table) and
/// `"divergence.x" = 1` (a quoted key) both set `divergence.x` alone.
fn flatten(prefix: &str, table: &toml::Table, out: &mut Vec<(String, toml::Value)>) {
    for (k, v) in table {
        let key = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
        match v {
            toml::Value::Table(t) => flatten(&key, t, out),
            v => out.push((key, v.clone())),
        }
    }
}

/// Like [`lookup`], creating missing tables and the last key (arrays must exist).
fn create<'a>(table: &'a mut toml::Table, key: &str) -> Option<&'a mut toml::Value> {
    let parts: Vec<&str> = key.split('.').collect();
    let mut t = table;
    for (n, part) in parts.iter().enumerate() {
        let (name, index) = split_index(part)?;
        let last = n + 1 == parts.len();
        let entry = match index {
            Some(i) => t.get_mut(name)?.as_array_mut()?.get_mut(i)?,
            None if last => return Some(t.entry(name).or_insert(toml::Value::Boolean(false))),
            None => t.entry(name).or_insert_with(|| toml::Value::Table(toml::Table::new())),
        };
        if last {
            return Some(entry);
        }
        t = entry.as_table_mut()?;
    }
    None
}

/// A key's place in the scenario, segment by segment, its indices as numbers (`lambda[01]` and
/// `lambda[1]` are one place).
fn place(key: &str) -> Option<Vec<String>> {
    let mut out = vec![];
    for part in key.split('.') {
        let (name, index) = split_index(part)?;
        if name.is_empty() {
            return None;
        }
        out.push(name.to_owned());
        out.extend(index.map(|i| format!("[{i}]")));
    }
    Some(out)
}

/// The places of a case's scenario the campaign itself sets: its name (the case's id), its
/// controller's variant (`controllers`), and its description. A swept or fixed value there would
/// name flights that fly alike.
const CAMPAIGN_PLACES: [(&str, &str); 3] =
    [("name", "the case's name is its id"), ("description", "a description changes no flight"), ("controller.variant", "`controllers` sets each case's controller")];

/// Whether `at` is one of [`CAMPAIGN_PLACES`] (or holds one): why, if it is.
fn campaign_place(at: &[String]) -> Option<(&'static str, &'static str)> {
    CAMPAIGN_PLACES.into_iter().find(|(k, _)| place(k).is_some_and(|p| overlap(&p, at)))
}

/// The adaptive law's own places: a campaign that flies only the nominal controller (the LQR
/// alone) would fly alike whatever they hold.
const ADAPTIVE_PLACES: [&str; 4] = ["controller.gamma_x", "controller.gamma_d", "controller.theta_max", "controller.channel_rates"];

/// Whether `at` is one of [`ADAPTIVE_PLACES`] (or inside one), when no controller of the
/// campaign adapts.
fn adaptive_place(at: &[String], controllers: &[Variant]) -> Option<&'static str> {
    if controllers.iter().any(|c| *c != Variant::Nominal) {
        return None;
    }
    ADAPTIVE_PLACES.into_iter().find(|k| place(k).is_some_and(|p| overlap(&p, at)))
}

/// Whether two places are one, or one lies inside the other.
fn overlap(a: &[String], b: &[String]) -> bool {
    a.starts_with(b) || b.starts_with(a)
}

fn split_index(part: &str) -> Option<(&str, Option<usize>)> {
    match part.split_once('[') {
        None => Some((part, None)),
        Some((name, rest)) => Some((name, Some(rest.strip_suffix(']')?.parse().ok()?))),
    }
}

/// A case name fit for a folder: letters, digits, `.`, `=`, `_` and `-`.
fn sanitize(s: &str) -> String {
    s.chars().map(|c| if c.is_ascii_alphanumeric() || "._=-".contains(c) { c } else { '_' }).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(dir: &Path, campaign: &str) -> PathBuf {
        std::fs::create_dir_all(dir).unwrap();
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
        std::fs::copy(root.join("scenarios/paper-elevator-channel-loss.toml"), dir.join("base.toml")).unwrap();
        let p = dir.join("c.toml");
        std::fs::write(&p, campaign).unwrap();
        p
    }

    fn dir(name: &str) -> PathBuf {
        simbus_tests::scratch("simbus-campaign-spec", name)
    }

    const GRID: &str = "name = \"g\"\nbase = \"base.toml\"\ncontrollers = [\"nominal\", \"adaptive\"]\n\
        [[parameter]]\nname = \"lambda_e\"\nset = \"fault[0].lambda[1]\"\nvalues = [1.0, 0.5, 0.25]\n\
        [[parameter]]\nname = \"fault_time_s\"\nset = \"fault[0].start_s\"\nvalues = [10.0, 20.0]\n";

    #[test]
    fn a_grid_is_every_combination_for_every_controller_with_the_keys_set() {
        let c = Campaign::load(&write(&dir("grid"), GRID)).unwrap();
        assert_eq!(c.cases.len(), 3 * 2 * 2);
        let case = c.cases.iter().find(|k| k.id == "adaptive__lambda_e=0.25__fault_time_s=20").unwrap();
        let s = Scenario::parse(&case.scenario_text, Path::new("x")).unwrap();
        match &s.faults[0] {
            simbus_shared::scenario::Fault::ChannelEffectiveness { start_s, lambda, .. } => {
                assert_eq!((*start_s, *lambda), (20.0, [1.0, 0.25, 1.0]));
            }
            f => panic!("{f:?}"),
        }
        assert_eq!(s.duration_s, 160.0);
    }

    #[test]
    fn a_grid_past_the_case_limit_is_refused_before_it_is_built() {
        // Eight parameters of ten values: 10⁸ cases, which would take gigabytes to list.
        let values = "[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0]";
        let keys = ["duration_s", "dt_s", "aircraft.weight_lb", "fault[0].start_s", "fault[0].lambda[0]", "fault[0].lambda[1]", "fault[0].lambda[2]", "command.waypoints[0].velocity_fps"];
        let params: String = keys.iter().enumerate().map(|(i, k)| format!("[[parameter]]\nname = \"p{i}\"\nset = \"{k}\"\nvalues = {values}\n")).collect();
        let text = format!("name = \"g\"\nbase = \"base.toml\"\ncontrollers = [\"nominal\"]\n{params}");
        let e = Campaign::load(&write(&dir("huge"), &text)).unwrap_err().to_string();
        assert!(e.contains("p0 (10) × p1 (10)") && e.contains("more than 100000 cases"), "{e}");
    }

    #[test]
    fn extreme_values_name_their_cases_in_the_shortest_exact_form() {
        let c = Campaign::load(&write(&dir("extreme"), &GRID.replace("[10.0, 20.0]", "[1e-250, 150.0]"))).unwrap();
        let ids: Vec<&str> = c.cases.iter().map(|k| k.id.as_str()).filter(|i| i.starts_with("nominal__lambda_e=0.5")).collect();
        assert_eq!(ids, ["nominal__lambda_e=0.5__fault_time_s=1e-250", "nominal__lambda_e=0.5__fault_time_s=150"]);
        for v in [1e308, 1e-250, 0.1, 2.5e-7, 123456789.0, -3e20] {
            assert_eq!(Value::Number(v).cell().parse::<f64>().unwrap(), v, "{v} exactly");
        }
    }

    #[test]
    fn fixed_keys_are_set_in_every_case() {
        let text = GRID.replace("controllers", "fixed = { \"divergence.max_altitude_error_ft\" = 5000.0, \"bus.max_wait_s\" = 5.0 }\ncontrollers");
        let c = Campaign::load(&write(&dir("fixed"), &text)).unwrap();
        let s = Scenario::parse(&c.cases[0].scenario_text, Path::new("x")).unwrap();
        assert_eq!((s.divergence.max_altitude_error_ft, s.bus.max_wait_s, s.divergence.min_altitude_ft), (5000.0, 5.0, 10_000.0));
    }

    #[test]
    fn fixed_keys_as_a_nested_table_set_their_leaves_only() {
        let text = format!("{GRID}[fixed]\ndivergence.max_altitude_error_ft = 4000.0\n");
        let c = Campaign::load(&write(&dir("nested"), &text)).unwrap();
        let s = Scenario::parse(&c.cases[0].scenario_text, Path::new("x")).unwrap();
        assert_eq!((s.divergence.max_altitude_error_ft, s.divergence.max_abs_alpha_deg), (4000.0, 40.0));
    }

    /// Was (the thirteenth session): a DAVE-ML base's model files were found from the working
    /// folder, not from the base scenario, once a case's scenario was read from the plan.
    #[test]
    fn a_data_vehicles_model_files_are_found_from_the_base_scenario() {
        let d = dir("daveml-base");
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
        // Paths that lead to the models from the base's folder only.
        for sub in ["mdl", "base"] {
            std::fs::create_dir_all(d.join(sub)).unwrap();
        }
        for f in ["cannonball_aero.dml", "cannonball_inertia.dml"] {
            std::fs::copy(root.join("models/nesc").join(f), d.join("mdl").join(f)).unwrap();
        }
        let base = std::fs::read_to_string(root.join("checkcases/04.toml")).unwrap().replace("../models/nesc/", "../mdl/");
        std::fs::write(d.join("base/b.toml"), base).unwrap();
        let text = "name = \"d\"\nbase = \"base/b.toml\"\ncontrollers = [\"nominal\"]\n[[parameter]]\nname = \"h\"\nset = \"start.altitude_ft\"\nvalues = [30000.0, 31000.0]\n";
        std::fs::write(d.join("c.toml"), text).unwrap();
        let c = Campaign::load(&d.join("c.toml")).unwrap();
        for case in &c.cases {
            case.prepared().unwrap_or_else(|e| panic!("{}: {e:#}", case.id));
        }
    }

    /// Was (the twelfth session): a check of the day refused the committed right-flap sweep.
    #[test]
    fn every_committed_campaign_loads() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap().join("campaigns");
        let mut n = 0;
        for e in std::fs::read_dir(&root).unwrap().flatten().filter(|e| e.path().extension().is_some_and(|x| x == "toml")) {
            let c = Campaign::load(&e.path()).unwrap_or_else(|err| panic!("{}: {err}", e.path().display()));
            assert!(!c.cases.is_empty());
            n += 1;
        }
        assert!(n >= 3, "{n} campaigns");
    }

    #[test]
    fn values_that_name_the_same_case_and_empty_integer_ranges_are_refused() {
        let e = Campaign::load(&write(&dir("dup"), &GRID.replace("[1.0, 0.5, 0.25]", "[0.5, 0.50]"))).unwrap_err().to_string();
        assert!(e.contains("name the same case"), "{e}");
        // Was (the eleventh session): two parameters on one key, or a key both swept and fixed,
        // flew one value under two names; a controller named twice, blamed on the values.
        let twice = GRID.replace("name = \"fault_time_s\"\nset = \"fault[0].start_s\"", "name = \"again\"\nset = \"fault[0].lambda[1]\"");
        let e = Campaign::load(&write(&dir("same-key"), &twice)).unwrap_err().to_string();
        assert!(e.contains("parameter[1].set") && e.contains("and parameter[0] (\"lambda_e\")") && e.contains("set one place"), "{e}");
        // A fixed key on a place the base has, swept too, would never fly: refused (a fixed key
        // that makes a place the base lacks, for a parameter to sweep, is the right-flap sweep's
        // turbulence: `every_committed_campaign_loads`); one above a swept key sets it whole.
        // Was (the fourteenth session): a swept or fixed controller variant, name or description
        // named cases that flew alike (the variant is `controllers`').
        for (set, words) in [("controller.variant", "`controllers` sets"), ("name", "its id"), ("description", "changes no flight")] {
            let e = Campaign::load(&write(&dir("campaign-place"), &GRID.replace("set = \"fault[0].start_s\"", &format!("set = {set:?}")))).unwrap_err().to_string();
            assert!(e.contains(&format!("{set} is the campaign's to set")) && e.contains(words), "{e}");
            let e = Campaign::load(&write(&dir("campaign-place-fixed"), &format!("{GRID}[fixed]\n{set:?} = \"x\"\n"))).unwrap_err().to_string();
            assert!(e.contains(&format!("`fixed.{set}`")) && e.contains("would never fly"), "{e}");
        }
        // Was (the fifteenth session): the adaptive law's gains swept for the nominal controller
        // alone named cases that flew alike.
        let nominal = GRID.replace("controllers = [\"nominal\", \"adaptive\"]", "controllers = [\"nominal\"]").replace("set = \"fault[0].start_s\"", "set = \"controller.gamma_x\"");
        let e = Campaign::load(&write(&dir("nominal-gamma"), &nominal)).unwrap_err().to_string();
        assert!(e.contains("controller.gamma_x is the adaptive law's") && e.contains("only the nominal controller"), "{e}");
        let fixed = format!("{GRID}[fixed]\n\"fault[0].start_s\" = 12.0\n");
        let e = Campaign::load(&write(&dir("fixed-key"), &fixed)).unwrap_err().to_string();
        assert!(e.contains("is also fixed (`fixed.fault[0].start_s`), a place the base scenario has"), "{e}");
        let empty = GRID.replace("set = \"fault[0].start_s\"", "set = []");
        let e = Campaign::load(&write(&dir("empty-set"), &empty)).unwrap_err().to_string();
        assert!(e.contains("`parameter[1].set` is empty"), "{e}");
        let whole = format!("{GRID}[fixed]\n\"fault[0]\" = 1.0\n");
        let e = Campaign::load(&write(&dir("fixed-whole"), &whole)).unwrap_err().to_string();
        assert!(e.contains("lies inside `fixed.fault[0]`"), "{e}");
        // Was (the twelfth session): a parameter on `fault[0]` before one on `fault[0].lambda[1]`
        // panicked the planner; index spellings aliased one place.
        let parent = GRID.replace("name = \"lambda_e\"\nset = \"fault[0].lambda[1]\"\nvalues = [1.0, 0.5, 0.25]", "name = \"f\"\nset = \"fault[0].start_s\"\nvalues = [5.0]");
        let parent = parent.replace("name = \"fault_time_s\"\nset = \"fault[0].start_s\"", "name = \"g\"\nset = \"fault[0]\"");
        let e = Campaign::load(&write(&dir("parent-key"), &parent)).unwrap_err().to_string();
        assert!(e.contains("set one place"), "{e}");
        let alias = GRID.replace("name = \"fault_time_s\"\nset = \"fault[0].start_s\"", "name = \"again\"\nset = \"fault[+0].lambda[01]\"");
        let e = Campaign::load(&write(&dir("alias-key"), &alias)).unwrap_err().to_string();
        assert!(e.contains("set one place"), "{e}");
        let fixed_alias = format!("{GRID}[fixed]\n\"fault[0].lambda[1]\" = 0.5\n\"fault[0].lambda[01]\" = 0.7\n");
        let e = Campaign::load(&write(&dir("fixed-alias"), &fixed_alias)).unwrap_err().to_string();
        assert!(e.contains("set one place: fix it once"), "{e}");
        let e = Campaign::load(&write(&dir("two-controllers"), &GRID.replace("[\"nominal\", \"adaptive\"]", "[\"adaptive\", \"adaptive\"]"))).unwrap_err().to_string();
        assert!(e.contains("`controllers[1]` = \"adaptive\" is named twice"), "{e}");
        // −0 sets the scenario 0 does.
        let e = Campaign::load(&write(&dir("dup-zero"), &GRID.replace("[10.0, 20.0]", "[0.0, -0.0]"))).unwrap_err().to_string();
        assert!(e.contains("name the same case") && e.contains(", 0) and (1, 0)"), "{e}");
        let text = "name = \"s\"\nbase = \"base.toml\"\ncontrollers = [\"nominal\"]\n[sample]\ncases = 2\nseed = 3\n\
            [[parameter]]\nname = \"t\"\nset = \"fault[0].start_s\"\nmin = 2.5\nmax = 2.9\ninteger = true\n";
        let e = Campaign::load(&write(&dir("int"), text)).unwrap_err().to_string();
        assert!(e.contains("parameter[0].min") && e.contains("no whole number"), "{e}");
    }

    #[test]
    fn the_committed_campaigns_expand_to_valid_cases() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
        let sweep = Campaign::load(&root.join("campaigns/paper-elevator-sweep.toml")).unwrap();
        assert_eq!(sweep.cases.len(), 180);
        let tails = Campaign::load(&root.join("campaigns/tail-damage-sample.toml")).unwrap();
        assert_eq!(tails.cases.len(), 90);
        // A word parameter: both tails drawn, set into the scenario as the surface.
        let surfaces: std::collections::BTreeSet<String> = tails.cases.iter().map(|c| c.values[2].cell()).collect();
        assert_eq!(surfaces.into_iter().collect::<Vec<_>>(), ["left-stabilizer", "right-stabilizer"]);
        let case = tails.cases.iter().find(|c| c.values[2].cell() == "left-stabilizer").unwrap();
        let s = Scenario::parse(&case.scenario_text, Path::new("x")).unwrap();
        assert!(matches!(s.faults[0], simbus_shared::scenario::Fault::SurfaceEffectiveness { surface: simbus_shared::scenario::Surface::LeftStabilizer, .. }));
    }

    #[test]
    fn a_sample_is_seeded_and_shared_by_the_controllers() {
        let text = "name = \"s\"\nbase = \"base.toml\"\ncontrollers = [\"nominal\", \"adaptive\"]\n[sample]\ncases = 5\nseed = 3\n\
            [[parameter]]\nname = \"lambda_e\"\nset = \"fault[0].lambda[1]\"\nmin = 0.1\nmax = 1.0\n";
        let (a, b) = (Campaign::load(&write(&dir("s1"), text)).unwrap(), Campaign::load(&write(&dir("s2"), text)).unwrap());
        assert_eq!(a.cases.len(), 10);
        let values: Vec<f64> = a.cases.iter().map(|c| c.values[0].number().unwrap()).collect();
        assert_eq!(values, b.cases.iter().map(|c| c.values[0].number().unwrap()).collect::<Vec<_>>());
        assert!(values.iter().all(|v| (0.1..1.0).contains(v)));
        assert_eq!(values[0], values[1], "both controllers fly the same draw");
        assert_ne!(values[0], values[2]);
    }

    #[test]
    fn bad_campaigns_name_the_file_and_the_field() {
        let e = Campaign::load(&write(&dir("bad1"), &GRID.replace("fault[0].start_s", "fault[3].start_s"))).unwrap_err().to_string();
        assert!(e.contains("c.toml") && e.contains("parameter[1].set") && e.contains("fault[3].start_s"), "{e}");
        let e = Campaign::load(&write(&dir("bad2"), &GRID.replace("[1.0, 0.5, 0.25]", "[1.0, 0.5, 5.0]"))).unwrap_err().to_string();
        assert!(e.contains("lambda_e = 5") && e.contains("fault[0].lambda[1]") && e.contains("0.01 to 2"), "{e}");
        let e = Campaign::load(&write(&dir("bad3"), &GRID.replace("\"adaptive\"]", "\"fuzzy\"]"))).unwrap_err().to_string();
        assert!(e.contains("c.toml") && e.contains("fuzzy"), "{e}");
        let e = Campaign::load(&write(&dir("bad4"), &GRID.replace("values = [10.0, 20.0]", "min = 1.0\nmax = 2.0"))).unwrap_err().to_string();
        assert!(e.contains("parameter[1].values"), "{e}");
        // Was (the eighteenth hostile session): "gives a non-empty `values` list" of one that did.
        let e = Campaign::load(&write(&dir("bad5"), &GRID.replace("values = [10.0, 20.0]", "values = [10.0]\nmin = 1.0\nmax = 2.0"))).unwrap_err().to_string();
        assert!(e.contains("parameter[1].min") && e.contains("sweeps its `values` alone"), "{e}");
    }

    /// Was (the eighteenth hostile session): a sampled range of −1e308 to 1e308 panicked in the
    /// draw (its width overflows to infinity).
    #[test]
    fn a_sampled_range_wider_than_a_float_is_refused_not_drawn() {
        let text = "name = \"s\"\nbase = \"base.toml\"\ncontrollers = [\"adaptive\"]\n[sample]\ncases = 3\nseed = 1\n\
            [[parameter]]\nname = \"lambda_e\"\nset = \"fault[0].lambda[1]\"\nmin = -1e308\nmax = 1e308\n";
        let e = Campaign::load(&write(&dir("wide"), text)).unwrap_err().to_string();
        assert!(e.contains("parameter[0].min") && e.contains("max − min overflows") && e.contains("min = -1e308"), "{e}");
        // Was (the nineteenth): whole numbers drawn past 2⁶³ saturated below `min`.
        let whole = text.replace("min = -1e308\nmax = 1e308", "min = 1e300\nmax = 1e308\ninteger = true");
        let e = Campaign::load(&write(&dir("whole"), &whole)).unwrap_err().to_string();
        assert!(e.contains("parameter[0].min") && e.contains("within ±2⁵³"), "{e}");
        let e = Campaign::load(&write(&dir("nan"), &text.replace("min = -1e308", "min = nan"))).unwrap_err().to_string();
        assert!(e.contains("parameter[0].min"), "{e}");
        // Was (the twentieth): whole numbers from 9·10¹⁵ to 2⁵³ were written as floats, which
        // a seed refuses.
        assert_eq!(Value::Number(9_007_199_254_740_992.0).to_toml(), toml::Value::Integer(9_007_199_254_740_992));
        assert_eq!(Value::Number(-9_007_199_254_740_991.0).to_toml(), toml::Value::Integer(-9_007_199_254_740_991));
        assert_eq!(Value::Number(1e16).to_toml(), toml::Value::Float(1e16));
    }
}
