//! DAVE-ML 2.0 text to a checked [`Model`]: the elements read, every reference resolved, the
//! units compared, the tables sized, the definitions ordered (refusing cycles).

use crate::check::{Signal, StaticShot, DEFAULT_TOLERANCE};
use crate::error::{Error, ErrorKind, Place};
use crate::math::{self, Expr, Operator};
use crate::model::{find_in, How, Model, Role, Step, Variable};
use crate::table::{Extrapolate, Gridded, Interpolation, Lookup};
use roxmltree::{Document, Node, ParsingOptions};
use std::collections::HashMap;
use std::path::Path;

const TOP_LEVEL: &str = "fileHeader variableDef breakpointDef griddedTableDef function checkData";

/// The deepest nesting of elements a model may have (NASA's are at most ~20 deep): deeper is
/// refused before the XML is parsed, as the parser and the compiler recurse on it.
pub const MAX_DEPTH: usize = 256;

/// Reads a model from `text`, the contents of `file` (named in every error).
pub fn parse(text: &str, file: &Path) -> Result<Model, Error> {
    let line_starts: Vec<usize> = std::iter::once(0).chain(text.match_indices('\n').map(|(i, _)| i + 1)).collect();
    let line_of = |offset: usize| line_starts.partition_point(|&s| s <= offset) as u32;
    if let Some(at) = too_deep(text.as_bytes(), MAX_DEPTH) {
        return Err(Error {
            place: Place { file: file.to_path_buf(), line: line_of(at), element: "DAVEfunc".into() },
            kind: Box::new(ErrorKind::Invalid(format!("elements nested deeper than {MAX_DEPTH}"))),
        });
    }
    let doc = Document::parse_with_options(text, ParsingOptions { allow_dtd: true, ..ParsingOptions::default() })
        .map_err(|e| Error { place: Place { file: file.to_path_buf(), line: e.pos().row, element: "DAVEfunc".into() }, kind: Box::new(ErrorKind::Xml(e.to_string())) })?;
    Loader { file, doc: &doc, line_starts: &line_starts }.load()
}

/// Where the element nesting first goes deeper than `limit`, if it does: a scan of the tags
/// (comments, CDATA, declarations, processing instructions and quoted attribute values skipped)
/// that counts an opening tag in and a closing or self-closing one out.
fn too_deep(text: &[u8], limit: usize) -> Option<usize> {
    let (mut depth, mut i) = (0usize, 0usize);
    let skip_to = |from: usize, end: &[u8]| text[from..].windows(end.len()).position(|w| w == end).map_or(text.len(), |p| from + p + end.len());
    while i < text.len() {
        if text[i] != b'<' {
            i += 1;
            continue;
        }
        let rest = &text[i..];
        if rest.starts_with(b"<!--") {
            i = skip_to(i + 4, b"-->");
        } else if rest.starts_with(b"<![CDATA[") {
            i = skip_to(i + 9, b"]]>");
        } else if rest.starts_with(b"<?") {
            i = skip_to(i + 2, b"?>");
        } else if rest.starts_with(b"<!") {
            // A DOCTYPE (its internal subset in brackets) or another declaration.
            let mut j = i + 2;
            let mut brackets = 0i32;
            while j < text.len() && !(text[j] == b'>' && brackets <= 0) {
                brackets += i32::from(text[j] == b'[') - i32::from(text[j] == b']');
                j += 1;
            }
            i = j + 1;
        } else if rest.starts_with(b"</") {
            depth = depth.saturating_sub(1);
            i = skip_to(i + 2, b">");
        } else {
            // An opening tag: to its end, past quoted values; self-closing or not.
            let mut j = i + 1;
            let mut quote = None;
            while j < text.len() {
                match (quote, text[j]) {
                    (None, b'"' | b'\'') => quote = Some(text[j]),
                    (Some(q), c) if c == q => quote = None,
                    (None, b'>') => break,
                    _ => {}
                }
                j += 1;
            }
            let self_closing = j > i + 1 && text.get(j - 1) == Some(&b'/');
            if !self_closing {
                depth += 1;
                if depth > limit {
                    return Some(i);
                }
            }
            i = j + 1;
        }
    }
    None
}

struct Loader<'a, 'input> {
    file: &'a Path,
    doc: &'a Document<'input>,
    /// Where each line of the text starts: a node's line by binary search (roxmltree's own
    /// lookup scans the text from its start, which made loading quadratic in its size).
    line_starts: &'a [usize],
}

/// What a `variableDef` says, before its calculation is compiled.
struct Declared<'a, 'input> {
    node: Node<'a, 'input>,
    calculation: Option<Node<'a, 'input>>,
    explicit_input: bool,
}

/// A `function`: its table, its arguments' slots and lookups, its output's slot.
struct FunctionUse {
    table: usize,
    arguments: Vec<usize>,
    lookups: Vec<Lookup>,
    out: usize,
    line: u32,
}

impl<'a, 'input> Loader<'a, 'input> {
    fn line(&self, node: Node) -> u32 {
        let offset = node.range().start;
        self.line_starts.partition_point(|&s| s <= offset) as u32
    }

    fn err(&self, node: Node, kind: ErrorKind) -> Error {
        let tag = node.tag_name().name();
        let id = ["varID", "bpID", "gtID", "name"].iter().find_map(|a| node.attribute(*a).map(|v| format!(" {a}=\"{v}\"")));
        Error { place: Place { file: self.file.to_path_buf(), line: self.line(node), element: format!("{tag}{}", id.unwrap_or_default()) }, kind: Box::new(kind) }
    }

    fn attribute(&self, node: Node<'a, 'input>, name: &'static str) -> Result<&'a str, Error> {
        node.attribute(name).ok_or_else(|| self.err(node, ErrorKind::MissingAttribute(name)))
    }

    fn number(&self, node: Node, field: &str, text: &str) -> Result<f64, Error> {
        let value: f64 = text.trim().parse().map_err(|_| self.err(node, ErrorKind::NotANumber { field: field.to_string(), value: text.trim().to_string() }))?;
        if !value.is_finite() {
            return Err(self.err(node, ErrorKind::NotFinite { field: field.to_string(), value }));
        }
        Ok(value)
    }

    fn optional_number(&self, node: Node, name: &str) -> Result<Option<f64>, Error> {
        node.attribute(name).map(|t| self.number(node, name, t)).transpose()
    }

    /// Numbers separated by commas and white space, comments skipped (all of an element's text).
    fn numbers(&self, node: Node, field: &str) -> Result<Vec<f64>, Error> {
        let text: String = node.descendants().filter(|n| n.is_text()).filter_map(|n| n.text()).collect::<Vec<_>>().join(" ");
        text.split(|c: char| c == ',' || c.is_whitespace()).filter(|s| !s.is_empty()).map(|s| self.number(node, field, s)).collect()
    }

    fn children(node: Node<'a, 'input>) -> impl Iterator<Item = Node<'a, 'input>> {
        node.children().filter(|n| n.is_element())
    }

    fn child(node: Node<'a, 'input>, tag: &str) -> Option<Node<'a, 'input>> {
        Self::children(node).find(|n| n.tag_name().name() == tag)
    }

    fn load(&self) -> Result<Model, Error> {
        let root = self.doc.root_element();
        if root.tag_name().name() != "DAVEfunc" {
            return Err(self.err(root, ErrorKind::NotDaveFunc(root.tag_name().name().to_string())));
        }
        let mut name = String::new();
        let (mut declared, mut breakpoints, mut tables, mut functions, mut checks) = (vec![], vec![], vec![], vec![], vec![]);
        for node in Self::children(root) {
            match node.tag_name().name() {
                "fileHeader" => name = node.attribute("name").unwrap_or_default().to_string(),
                "variableDef" => declared.push(node),
                "breakpointDef" => breakpoints.push(node),
                "griddedTableDef" => tables.push(node),
                "function" => functions.push(node),
                "checkData" => checks.push(node),
                other => return Err(self.err(node, ErrorKind::Unsupported(other.to_string(), TOP_LEVEL))),
            }
        }

        // Variables first: every reference resolves against them.
        let mut variables = Vec::with_capacity(declared.len());
        let mut by_id: HashMap<String, usize> = HashMap::new();
        let mut details = Vec::with_capacity(declared.len());
        for node in declared {
            let id = self.attribute(node, "varID")?;
            if let Some(first) = by_id.get(id) {
                return Err(self.err(node, ErrorKind::Duplicate { id: id.to_string(), first_line: variables.get(*first).map_or(0, |v: &Variable| v.line) }));
            }
            let (min, max) = (self.optional_number(node, "minValue")?, self.optional_number(node, "maxValue")?);
            if let (Some(min), Some(max)) = (min, max) {
                if min > max {
                    return Err(self.err(node, ErrorKind::EmptyLimits { min, max }));
                }
            }
            let initial = self.optional_number(node, "initialValue")?;
            if let Some(x) = initial {
                if min.is_some_and(|m| x < m) || max.is_some_and(|m| x > m) {
                    return Err(self
                        .err(node, ErrorKind::OutOfLimits { field: "initialValue".into(), variable: id.into(), value: x, min: min.unwrap_or(f64::NEG_INFINITY), max: max.unwrap_or(f64::INFINITY) }));
                }
            }
            let flag = |tag: &str| Self::child(node, tag).is_some();
            let calculation = Self::child(node, "calculation");
            if let Some(second) = Self::children(node).filter(|n| n.tag_name().name() == "calculation").nth(1) {
                return Err(self.err(second, ErrorKind::Invalid("a second <calculation> in one variableDef: a variable is computed once".into())));
            }
            if let Some(c) = calculation {
                match Self::children(c).filter(|n| n.tag_name().name() == "math").nth(1) {
                    Some(second) => return Err(self.err(second, ErrorKind::Invalid("a second <math> in one <calculation>: a calculation is one expression".into()))),
                    None if Self::child(c, "math").is_none() => return Err(self.err(c, ErrorKind::MissingElement("math"))),
                    None => {}
                }
            }
            by_id.insert(id.to_string(), variables.len());
            variables.push(Variable {
                id: id.to_string(),
                name: self.attribute(node, "name")?.to_string(),
                units: self.attribute(node, "units")?.to_string(),
                sign: node.attribute("sign").unwrap_or_default().to_string(),
                role: Role::Constant,
                initial,
                min,
                max,
                is_output: flag("isOutput"),
                is_state: flag("isState"),
                is_state_derivative: flag("isStateDeriv"),
                line: self.line(node),
            });
            details.push(Declared { node, calculation, explicit_input: flag("isInput") });
        }

        // Breakpoint sets and tables.
        let mut sets: HashMap<&str, (Vec<f64>, &str, Node)> = HashMap::new();
        for node in breakpoints {
            let id = self.attribute(node, "bpID")?;
            let values = Self::child(node, "bpVals").ok_or_else(|| self.err(node, ErrorKind::MissingElement("bpVals")))?;
            let set = self.numbers(values, "bpVals")?;
            if let Some((_, _, first)) = sets.insert(id, (set, node.attribute("units").unwrap_or_default(), node)) {
                return Err(self.err(node, ErrorKind::Duplicate { id: id.to_string(), first_line: self.line(first) }));
            }
        }
        let mut compiled: Vec<(Gridded, Vec<&str>)> = vec![];
        let mut named_tables: HashMap<&str, usize> = HashMap::new();
        let mut table_lines: HashMap<&str, u32> = HashMap::new();
        for node in tables {
            let id = self.attribute(node, "gtID")?;
            if let Some(first_line) = table_lines.insert(id, self.line(node)) {
                return Err(self.err(node, ErrorKind::Duplicate { id: id.to_string(), first_line }));
            }
            named_tables.insert(id, compiled.len());
            compiled.push(self.gridded(node, &sets)?);
        }

        // Functions: each computes one variable by a table.
        let mut uses = vec![];
        for node in functions {
            uses.push(self.function(node, &by_id, &variables, &sets, &mut compiled, &named_tables)?);
        }

        // Roles: computed by a calculation or a function, else an input or a constant.
        let mut computed_by: Vec<Option<u32>> = vec![None; variables.len()];
        for (i, d) in details.iter().enumerate() {
            if let Some(c) = d.calculation {
                computed_by[i] = Some(self.line(c));
            }
        }
        for u in &uses {
            if computed_by[u.out].is_some() {
                return Err(Error { place: Place { file: self.file.to_path_buf(), line: u.line, element: "function".into() }, kind: Box::new(ErrorKind::ComputedTwice(variables[u.out].id.clone())) });
            }
            computed_by[u.out] = Some(u.line);
        }
        for (i, v) in variables.iter_mut().enumerate() {
            v.role = if computed_by[i].is_some() {
                if details[i].explicit_input {
                    return Err(self.err(details[i].node, ErrorKind::Invalid(format!("`{}` is marked isInput but is computed", v.id))));
                }
                Role::Computed
            } else if details[i].explicit_input || v.initial.is_none() {
                Role::Input
            } else {
                Role::Constant
            };
        }

        // Each computed variable's step, and what it reads.
        let mut how: Vec<Option<(How, Vec<usize>)>> = (0..variables.len()).map(|_| None).collect();
        for (i, d) in details.iter().enumerate() {
            if let Some(c) = d.calculation {
                let math = Self::child(c, "math").expect("checked above");
                let expr = self.math_root(math, &by_id)?;
                let mut reads = vec![];
                expr.slots(&mut reads);
                how[i] = Some((How::Calculate(expr), reads));
            }
        }
        for u in uses {
            let reads = u.arguments.clone();
            how[u.out] = Some((How::Lookup { table: u.table, arguments: u.arguments, lookups: u.lookups }, reads));
        }
        let order = self.order(&how, &variables, &details)?;
        let steps = order
            .into_iter()
            .map(|i| {
                let (h, _) = how[i].take().expect("ordered variables are computed");
                let v = &variables[i];
                Step { out: i, low: v.min.unwrap_or(f64::NEG_INFINITY), high: v.max.unwrap_or(f64::INFINITY), how: h }
            })
            .collect();

        let mut shots = vec![];
        for node in checks {
            for shot in Self::children(node).filter(|n| n.tag_name().name() == "staticShot") {
                shots.push(self.shot(shot, &variables, &by_id)?);
            }
        }
        let limited_inputs = (0..variables.len()).filter(|&i| variables[i].role == Role::Input && (variables[i].min.is_some() || variables[i].max.is_some())).collect();
        Ok(Model { file: self.file.to_path_buf(), name, variables, by_id, tables: compiled.into_iter().map(|(t, _)| t).collect(), steps, limited_inputs, checks: shots })
    }

    /// A `griddedTableDef`: its breakpoint sets (by reference) and its data.
    fn gridded(&self, node: Node<'a, 'input>, sets: &HashMap<&str, (Vec<f64>, &'a str, Node)>) -> Result<(Gridded, Vec<&'a str>), Error> {
        let refs = Self::child(node, "breakpointRefs").ok_or_else(|| self.err(node, ErrorKind::MissingElement("breakpointRefs")))?;
        let mut breakpoints = vec![];
        let mut units = vec![];
        for r in Self::children(refs).filter(|n| n.tag_name().name() == "bpRef") {
            let id = self.attribute(r, "bpID")?;
            let (set, set_units, _) = sets.get(id).ok_or_else(|| self.err(r, ErrorKind::Invalid(format!("`{id}` is not a breakpoint set of this model (no breakpointDef has that bpID)"))))?;
            breakpoints.push(set.clone());
            units.push(*set_units);
        }
        let data = Self::child(node, "dataTable").ok_or_else(|| self.err(node, ErrorKind::MissingElement("dataTable")))?;
        let values = self.numbers(data, "dataTable")?;
        let table = Gridded::new(breakpoints, values).map_err(|k| self.err(node, k))?;
        Ok((table, units))
    }

    #[allow(clippy::too_many_arguments)]
    fn function(
        &self,
        node: Node<'a, 'input>,
        by_id: &HashMap<String, usize>,
        variables: &[Variable],
        sets: &HashMap<&str, (Vec<f64>, &'a str, Node)>,
        compiled: &mut Vec<(Gridded, Vec<&'a str>)>,
        named: &HashMap<&str, usize>,
    ) -> Result<FunctionUse, Error> {
        let slot = |n: Node, id: &str| by_id.get(id).copied().ok_or_else(|| self.err(n, ErrorKind::UnknownVariable(id.to_string())));
        let mut arguments = vec![];
        let mut lookups = vec![];
        let mut points: Vec<Vec<f64>> = vec![];
        let mut out = None;
        let mut table = None;
        for n in Self::children(node) {
            match n.tag_name().name() {
                "independentVarRef" | "independentVarPts" => {
                    let id = self.attribute(n, "varID")?;
                    arguments.push((slot(n, id)?, n));
                    lookups.push(self.lookup(n)?);
                    if n.tag_name().name() == "independentVarPts" {
                        points.push(self.numbers(n, "independentVarPts")?);
                    }
                }
                "dependentVarRef" | "dependentVarPts" => {
                    let id = self.attribute(n, "varID")?;
                    out = Some(slot(n, id)?);
                    if n.tag_name().name() == "dependentVarPts" {
                        let values = self.numbers(n, "dependentVarPts")?;
                        let grid = Gridded::new(points.clone(), values).map_err(|k| self.err(n, k))?;
                        compiled.push((grid, vec![""; points.len()]));
                        table = Some(compiled.len() - 1);
                    }
                }
                "functionDefn" => {
                    let def = Self::children(n).next().ok_or_else(|| self.err(n, ErrorKind::MissingElement("griddedTableDef")))?;
                    table = Some(match def.tag_name().name() {
                        "griddedTableDef" => {
                            compiled.push(self.gridded(def, sets)?);
                            compiled.len() - 1
                        }
                        "griddedTableRef" => {
                            let id = self.attribute(def, "gtID")?;
                            *named.get(id).ok_or_else(|| self.err(def, ErrorKind::Invalid(format!("`{id}` is not a table of this model (no griddedTableDef has that gtID)"))))?
                        }
                        other => return Err(self.err(def, ErrorKind::Unsupported(other.to_string(), "griddedTableDef griddedTableRef (ungridded tables: none of the shipped models has one)"))),
                    });
                }
                _ => {}
            }
        }
        let out = out.ok_or_else(|| self.err(node, ErrorKind::MissingElement("dependentVarRef")))?;
        let table = table.ok_or_else(|| self.err(node, ErrorKind::MissingElement("functionDefn")))?;
        let (grid, set_units) = &compiled[table];
        if grid.dimensions() != arguments.len() {
            return Err(self.err(node, ErrorKind::TableArity { tables: grid.dimensions(), arguments: arguments.len() }));
        }
        for ((slot, n), set_units) in arguments.iter().zip(set_units) {
            let v = &variables[*slot];
            if !set_units.is_empty() && !v.units.is_empty() && *set_units != v.units {
                return Err(self.err(*n, ErrorKind::UnitMismatch { what: "its breakpoint set".into(), variable: v.id.clone(), found: set_units.to_string(), expected: v.units.clone() }));
            }
        }
        Ok(FunctionUse { table, arguments: arguments.into_iter().map(|(s, _)| s).collect(), lookups, out, line: self.line(node) })
    }

    fn lookup(&self, n: Node) -> Result<Lookup, Error> {
        let interpolation = match n.attribute("interpolate").unwrap_or("linear") {
            "linear" => Interpolation::Linear,
            "floor" => Interpolation::Floor,
            "ceiling" => Interpolation::Ceiling,
            other => return Err(self.err(n, ErrorKind::Unsupported(format!("interpolate=\"{other}\""), "linear floor ceiling"))),
        };
        let extrapolate = match n.attribute("extrapolate").unwrap_or("neither") {
            "neither" => Extrapolate::Neither,
            "min" => Extrapolate::Min,
            "max" => Extrapolate::Max,
            "both" => Extrapolate::Both,
            other => return Err(self.err(n, ErrorKind::Unsupported(format!("extrapolate=\"{other}\""), "neither min max both"))),
        };
        let (min, max) = (self.optional_number(n, "min")?, self.optional_number(n, "max")?);
        if let (Some(min), Some(max)) = (min, max) {
            if min > max {
                return Err(self.err(n, ErrorKind::Invalid(format!("min {min} is above max {max}: the lookup's range is empty"))));
            }
        }
        Ok(Lookup { interpolation, extrapolate, min, max })
    }

    /// The one expression under `<math>`.
    fn math_root(&self, math: Node<'a, 'input>, by_id: &HashMap<String, usize>) -> Result<Expr, Error> {
        let mut it = Self::children(math);
        let e = it.next().ok_or_else(|| self.err(math, ErrorKind::Invalid("<math> holds no expression".into())))?;
        if let Some(extra) = it.next() {
            return Err(self.err(extra, ErrorKind::Invalid("<math> holds more than one expression".into())));
        }
        self.expr(e, by_id)
    }

    fn expr(&self, n: Node<'a, 'input>, by_id: &HashMap<String, usize>) -> Result<Expr, Error> {
        let text = || n.text().unwrap_or_default().trim().to_string();
        match n.tag_name().name() {
            "cn" => self.constant(n),
            "ci" => {
                let id = text();
                by_id.get(id.as_str()).map(|i| Expr::Var(*i)).ok_or_else(|| self.err(n, ErrorKind::UnknownVariable(id)))
            }
            "pi" => Ok(Expr::Const(std::f64::consts::PI)),
            "exponentiale" => Ok(Expr::Const(std::f64::consts::E)),
            "true" => Ok(Expr::Const(1.0)),
            "false" => Ok(Expr::Const(0.0)),
            "piecewise" => {
                let mut pieces = vec![];
                let mut otherwise = None;
                for c in Self::children(n) {
                    let parts: Vec<Node> = Self::children(c).collect();
                    match (c.tag_name().name(), parts.as_slice()) {
                        ("piece", [value, condition]) => pieces.push((self.expr(*value, by_id)?, self.expr(*condition, by_id)?)),
                        ("piece", _) => return Err(self.err(c, ErrorKind::Arity { op: "piece".into(), expected: "2 (a value and a condition)", found: parts.len() })),
                        ("otherwise", [value]) => otherwise = Some(Box::new(self.expr(*value, by_id)?)),
                        ("otherwise", _) => return Err(self.err(c, ErrorKind::Arity { op: "otherwise".into(), expected: "1", found: parts.len() })),
                        (other, _) => return Err(self.err(c, ErrorKind::Unsupported(other.to_string(), "piece otherwise"))),
                    }
                }
                Ok(Expr::Piecewise(pieces, otherwise))
            }
            "apply" => {
                let mut it = Self::children(n);
                let head = it.next().ok_or_else(|| self.err(n, ErrorKind::Invalid("an empty <apply>".into())))?;
                let tag = head.tag_name().name();
                // An apply of a lone expression is that expression (NASA's F-16 wraps its
                // piecewise calculations so).
                if math::operator(tag).is_none() && tag != "csymbol" && Self::children(n).count() == 1 {
                    return self.expr(head, by_id);
                }
                let mut qualifier = None;
                let mut args = vec![];
                for a in it {
                    match a.tag_name().name() {
                        "logbase" | "degree" => qualifier = Some(self.math_root(a, by_id)?),
                        _ => args.push(self.expr(a, by_id)?),
                    }
                }
                let op = if tag == "csymbol" {
                    let name = head.text().unwrap_or_default().trim();
                    let url = head.attribute("definitionURL").unwrap_or_default();
                    if name == "atan2" || url.ends_with("#atan2") {
                        Operator::Two(math::Fn2::Atan2)
                    } else {
                        return Err(self.err(head, ErrorKind::Unsupported(format!("csymbol {name}"), "csymbol atan2")));
                    }
                } else {
                    math::operator(tag).ok_or_else(|| self.err(head, ErrorKind::Unsupported(tag.to_string(), math::SUPPORTED_OPERATORS)))?
                };
                math::apply(tag, op, args, qualifier).map_err(|k| self.err(n, k))
            }
            other => Err(self.err(n, ErrorKind::Unsupported(other.to_string(), "cn ci apply piecewise pi exponentiale true false"))),
        }
    }

    /// A `cn`: a real, an integer, or `e-notation` (mantissa `<sep/>` exponent).
    fn constant(&self, n: Node) -> Result<Expr, Error> {
        let parts: Vec<&str> = n.children().filter(|c| c.is_text()).filter_map(|c| c.text()).collect();
        match n.attribute("type").unwrap_or("real") {
            "real" | "integer" | "double" | "constant" => Ok(Expr::Const(self.number(n, "cn", &parts.concat())?)),
            "e-notation" => match parts.as_slice() {
                [mantissa, exponent] => {
                    let value = self.number(n, "cn", mantissa)? * 10f64.powf(self.number(n, "cn", exponent)?);
                    // As `<cn>1e400</cn>` is: a constant is finite.
                    if !value.is_finite() {
                        return Err(self.err(n, ErrorKind::NotFinite { field: "cn".into(), value }));
                    }
                    Ok(Expr::Const(value))
                }
                _ => Err(self.err(n, ErrorKind::Invalid("an e-notation <cn> is a mantissa, <sep/> and an exponent".into()))),
            },
            other => Err(self.err(n, ErrorKind::Unsupported(format!("cn type=\"{other}\""), "real integer double e-notation"))),
        }
    }

    /// The computed variables in an order where each follows everything it reads; a cycle is
    /// refused with its path.
    fn order(&self, how: &[Option<(How, Vec<usize>)>], variables: &[Variable], details: &[Declared]) -> Result<Vec<usize>, Error> {
        #[derive(Clone, Copy, PartialEq)]
        enum Mark {
            New,
            Open,
            Done,
        }
        let mut mark = vec![Mark::New; variables.len()];
        let mut order = vec![];
        for start in 0..variables.len() {
            if how[start].is_none() || mark[start] == Mark::Done {
                continue;
            }
            // Depth first without recursion (a long chain must not overflow the stack).
            let mut stack: Vec<(usize, usize)> = vec![(start, 0)];
            mark[start] = Mark::Open;
            while let Some(&mut (v, ref mut next)) = stack.last_mut() {
                let reads = &how[v].as_ref().expect("computed").1;
                if *next < reads.len() {
                    let w = reads[*next];
                    *next += 1;
                    if how[w].is_none() {
                        continue;
                    }
                    match mark[w] {
                        Mark::Done => {}
                        Mark::New => {
                            mark[w] = Mark::Open;
                            stack.push((w, 0));
                        }
                        Mark::Open => {
                            let from = stack.iter().position(|(x, _)| *x == w).expect("open is on the stack");
                            let path: Vec<&str> = stack[from..].iter().map(|(x, _)| variables[*x].id.as_str()).chain([variables[w].id.as_str()]).collect();
                            return Err(self.err(details[w].node, ErrorKind::Cycle(path.join(" → "))));
                        }
                    }
                } else {
                    mark[v] = Mark::Done;
                    order.push(v);
                    stack.pop();
                }
            }
        }
        Ok(order)
    }

    fn shot(&self, node: Node<'a, 'input>, variables: &[Variable], by_id: &HashMap<String, usize>) -> Result<StaticShot, Error> {
        let mut shot = StaticShot { name: node.attribute("name").unwrap_or_default().to_string(), line: self.line(node), inputs: vec![], internals: vec![], outputs: vec![] };
        for group in Self::children(node) {
            let kind = group.tag_name().name();
            match kind {
                "checkInputs" | "internalValues" | "checkOutputs" => {}
                "description" | "provenance" | "provenanceRef" => continue,
                other => return Err(self.err(group, ErrorKind::Unsupported(other.to_string(), "checkInputs internalValues checkOutputs"))),
            }
            for s in Self::children(group).filter(|n| n.tag_name().name() == "signal") {
                let text = |tag: &str| Self::child(s, tag).and_then(|c| c.text()).map(|t| t.trim().to_string());
                let key = text("varID").or_else(|| text("signalID")).or_else(|| text("signalName")).ok_or_else(|| self.err(s, ErrorKind::MissingElement("signalName")))?;
                let slot = find_in(variables, by_id, &key).ok_or_else(|| self.err(s, ErrorKind::UnknownSignal(key.clone())))?;
                let v = &variables[slot];
                if let Some(units) = text("signalUnits") {
                    if !units.is_empty() && !v.units.is_empty() && units != v.units {
                        return Err(self.err(s, ErrorKind::UnitMismatch { what: format!("signal `{key}`"), variable: v.id.clone(), found: units, expected: v.units.clone() }));
                    }
                }
                let value_node = Self::child(s, "signalValue").ok_or_else(|| self.err(s, ErrorKind::MissingElement("signalValue")))?;
                let value = self.number(value_node, "signalValue", value_node.text().unwrap_or_default())?;
                let tolerance = match Self::child(s, "tol") {
                    Some(t) => {
                        let tol = self.number(t, "tol", t.text().unwrap_or_default())?;
                        if tol < 0.0 {
                            return Err(self.err(t, ErrorKind::Invalid(format!("tol = {tol}: a tolerance is 0 or more"))));
                        }
                        tol
                    }
                    None => DEFAULT_TOLERANCE,
                };
                let signal = Signal { slot, value, tolerance, line: self.line(s) };
                match kind {
                    "checkInputs" => {
                        if v.role == Role::Computed {
                            return Err(self.err(s, ErrorKind::Invalid(format!("check input `{key}` is computed by the model, not an input"))));
                        }
                        shot.inputs.push(signal)
                    }
                    "internalValues" => shot.internals.push(signal),
                    _ => shot.outputs.push(signal),
                }
            }
        }
        Ok(shot)
    }
}
