//! The loader against NASA's published models (their own check cases are the oracle) and
//! against small files that are wrong in one way each.

use daveml::{parse, ErrorKind, Model, Role};
use std::path::{Path, PathBuf};

fn models() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/nesc")
}

fn load(relative: &str) -> Model {
    let path = models().join(relative);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    parse(&text, &path).unwrap_or_else(|e| panic!("{e}"))
}

/// NASA's F-16 aerodynamics (16 static shots) and engine (9) pass their own checkData: every
/// output within its file's tolerance, and every published internal value too.
#[test]
fn the_f16_aerodynamics_and_engine_pass_every_check_case_their_files_publish() {
    for (file, shots) in [("f16/F16_aero.dml", 16), ("f16/F16_prop.dml", 9)] {
        let m = load(file);
        let results = m.run_checks();
        assert_eq!(results.len(), shots, "{file}");
        for r in &results {
            assert!(!r.outputs.is_empty(), "{file}: shot {} checks nothing", r.name);
            for c in r.outputs.iter().chain(&r.internals) {
                assert!(c.passes(), "{file}: shot {:?}: {} = {} not {} ± {}", r.name, c.id, c.got, c.expected, c.tolerance);
            }
        }
    }
}

#[test]
fn every_shipped_model_loads() {
    for file in [
        "brick_aero.dml",
        "brick_inertia.dml",
        "cannonball_aero.dml",
        "cannonball_inertia.dml",
        "f16/F16_aero.dml",
        "f16/F16_control.dml",
        "f16/F16_gnc.dml",
        "f16/F16_inertia.dml",
        "f16/F16_prop.dml",
    ] {
        let m = load(file);
        assert!(m.outputs().count() > 0, "{file} declares no output");
    }
}

/// The brick's damping, by hand: C_l = C_lp·p b/(2V) + C_lr·r b/(2V), C_m = C_mq·q c̄/(2V),
/// with the file's constants (C_lp = C_mq = C_nr = −1, b = 0.33333 ft, c̄ = 0.66667 ft).
#[test]
fn the_brick_damps_its_rates_as_its_equations_say() {
    let m = load("brick_aero.dml");
    let mut v = m.values();
    let (p, q, r, speed) = (0.3, -0.2, 0.5, 40.0);
    let (clp, cmq, cnr) = (-1.0, -1.0, -1.0);
    for (id, x) in [("PB", p), ("QB", q), ("RB", r), ("VRW", speed)] {
        v[m.slot(id).unwrap()] = x;
    }
    m.evaluate(&mut v);
    let get = |v: &[f64], id: &str| v[m.find(id).unwrap()];
    assert!((get(&v, "Cl") - (clp * p * 0.33333 / (2.0 * speed))).abs() < 1e-15);
    assert!((get(&v, "aeroBodyMomentCoefficient_Pitch") - (cmq * q * 0.66667 / (2.0 * speed))).abs() < 1e-15);
    assert!((get(&v, "Cn") - (cnr * r * 0.33333 / (2.0 * speed))).abs() < 1e-15);
    assert_eq!(get(&v, "CD"), 0.01);
    // The airspeed is limited to its minValue 0.5 ft/s: at rest the damping is finite.
    v[m.slot("VRW").unwrap()] = 0.0;
    m.evaluate(&mut v);
    assert_eq!(v[m.slot("VRW").unwrap()], 0.5);
    assert!((get(&v, "Cl") - (clp * p * 0.33333 / 1.0)).abs() < 1e-15);
    assert_eq!(m.variable(m.slot("PB").unwrap()).role, Role::Input);
    assert_eq!(m.variable(m.slot("CD").unwrap()).role, Role::Constant);
}

fn document(body: &str) -> String {
    format!("<?xml version=\"1.0\"?>\n<DAVEfunc xmlns=\"http://daveml.org/2010/DAVEML\">\n<fileHeader name=\"t\"/>\n{body}\n</DAVEfunc>\n")
}

fn refused(body: &str) -> daveml::Error {
    parse(&document(body), Path::new("bad.dml")).expect_err("the file is refused")
}

const X: &str = r#"<variableDef name="x" varID="x" units="deg"><isInput/></variableDef>"#;

#[test]
fn an_unknown_variable_is_named_with_its_line_and_element() {
    let e = refused(&format!("{X}\n<variableDef name=\"y\" varID=\"y\" units=\"nd\"><calculation><math><apply><times/><ci>x</ci>\n<ci>z</ci></apply></math></calculation></variableDef>"));
    assert_eq!(*e.kind, ErrorKind::UnknownVariable("z".into()));
    assert_eq!((e.place.line, e.place.element.as_str()), (6, "ci"));
    assert!(e.to_string().starts_with("bad.dml:6: <ci>: `z` is not a variable"), "{e}");
}

#[test]
fn cyclic_definitions_are_refused_with_the_cycle() {
    let calc = |id: &str, reads: &str| {
        format!("<variableDef name=\"{id}\" varID=\"{id}\" units=\"nd\"><calculation><math><apply><plus/><ci>{reads}</ci><cn>1</cn></apply></math></calculation></variableDef>\n")
    };
    let e = refused(&(calc("a", "b") + &calc("b", "c") + &calc("c", "a")));
    assert_eq!(*e.kind, ErrorKind::Cycle("a → b → c → a".into()));
    assert!(e.place.element.contains("varID=\"a\""), "{}", e.place.element);
}

#[test]
fn a_breakpoint_set_in_other_units_than_its_variable_is_a_unit_mismatch() {
    let e = refused(&format!(
        "{X}<variableDef name=\"y\" varID=\"y\" units=\"nd\"/>\n<breakpointDef bpID=\"XB\" units=\"rad\"><bpVals>0, 1</bpVals></breakpointDef>\n\
         <function name=\"f\"><independentVarRef varID=\"x\"/><dependentVarRef varID=\"y\"/><functionDefn><griddedTableDef><breakpointRefs><bpRef bpID=\"XB\"/></breakpointRefs><dataTable>1, 2</dataTable></griddedTableDef></functionDefn></function>"
    ));
    assert_eq!(*e.kind, ErrorKind::UnitMismatch { what: "its breakpoint set".into(), variable: "x".into(), found: "rad".into(), expected: "deg".into() });
    assert_eq!(e.place.element, "independentVarRef varID=\"x\"");
}

#[test]
fn a_table_whose_size_does_not_match_its_breakpoints_is_refused_at_its_line() {
    let e = refused(&format!(
        "{X}<variableDef name=\"y\" varID=\"y\" units=\"nd\"/>\n<breakpointDef bpID=\"XB\" units=\"deg\"><bpVals>0, 1, 2</bpVals></breakpointDef>\n\
         <griddedTableDef gtID=\"T\">\n<breakpointRefs><bpRef bpID=\"XB\"/></breakpointRefs><dataTable>1, 2</dataTable></griddedTableDef>"
    ));
    assert_eq!(*e.kind, ErrorKind::TableSize { found: 2, expected: 3, shape: "3".into() });
    assert_eq!((e.place.line, e.place.element.as_str()), (6, "griddedTableDef gtID=\"T\""));
}

#[test]
fn an_initial_value_outside_its_declared_limits_is_refused() {
    let e = refused(r#"<variableDef name="k" varID="k" units="nd" initialValue="3" minValue="-1" maxValue="1"/>"#);
    assert_eq!(*e.kind, ErrorKind::OutOfLimits { field: "initialValue".into(), variable: "k".into(), value: 3.0, min: -1.0, max: 1.0 });
}

/// Was (the sixth hostile session): a lookup's `min` above its `max` was taken (every value
/// clamped to an empty range), and a second `<math>` in a calculation was silently ignored.
#[test]
fn an_empty_lookup_range_and_a_second_math_are_refused_at_their_lines() {
    let e = refused(&format!(
        "{X}<variableDef name=\"y\" varID=\"y\" units=\"nd\"/>\n<breakpointDef bpID=\"XB\" units=\"deg\"><bpVals>0, 1</bpVals></breakpointDef>\n\
         <function name=\"f\">\n<independentVarRef varID=\"x\" min=\"5\" max=\"1\"/><dependentVarRef varID=\"y\"/><functionDefn><griddedTableDef><breakpointRefs><bpRef bpID=\"XB\"/></breakpointRefs><dataTable>1, 2</dataTable></griddedTableDef></functionDefn></function>"
    ));
    assert!(matches!(e.kind.as_ref(), ErrorKind::Invalid(m) if m.contains("min 5 is above max 1")), "{e}");
    assert_eq!((e.place.line, e.place.element.as_str()), (7, "independentVarRef varID=\"x\""));
    let e = refused(&format!("{X}<variableDef name=\"y\" varID=\"y\" units=\"nd\"><calculation><math><ci>x</ci></math>\n<math><cn>2</cn></math></calculation></variableDef>"));
    assert!(matches!(e.kind.as_ref(), ErrorKind::Invalid(m) if m.contains("second <math>")), "{e}");
    assert_eq!((e.place.line, e.place.element.as_str()), (5, "math"));
    // The seventh: a second <calculation> (the first won), and an e-notation of 10⁴⁰⁰.
    let e =
        refused(&format!("{X}<variableDef name=\"y\" varID=\"y\" units=\"nd\"><calculation><math><ci>x</ci></math></calculation>\n<calculation><math><cn>2</cn></math></calculation></variableDef>"));
    assert!(matches!(e.kind.as_ref(), ErrorKind::Invalid(m) if m.contains("second <calculation>")), "{e}");
    assert_eq!(e.place.line, 5);
    let e = refused(&format!("{X}<variableDef name=\"y\" varID=\"y\" units=\"nd\"><calculation><math><cn type=\"e-notation\">1<sep/>400</cn></math></calculation></variableDef>"));
    assert!(matches!(e.kind.as_ref(), ErrorKind::NotFinite { .. }), "{e}");
}

/// Was (the seventh hostile session): 8 breakpoint sets of 256 points in a 9 kB file overflowed
/// the table's size (2⁶⁴) and panicked.
#[test]
fn a_table_whose_breakpoints_multiply_past_any_size_is_refused_not_a_panic() {
    let points: Vec<String> = (0..256).map(|i| i.to_string()).collect();
    let mut body = String::new();
    let mut refs = String::new();
    let mut args = String::new();
    for d in 0..8 {
        body += &format!(
            "<variableDef name=\"x{d}\" varID=\"x{d}\" units=\"nd\"><isInput/></variableDef>\n<breakpointDef bpID=\"B{d}\" units=\"nd\"><bpVals>{}</bpVals></breakpointDef>\n",
            points.join(",")
        );
        refs += &format!("<bpRef bpID=\"B{d}\"/>");
        args += &format!("<independentVarRef varID=\"x{d}\"/>");
    }
    body += &format!("<variableDef name=\"y\" varID=\"y\" units=\"nd\"/>\n<function name=\"f\">{args}<dependentVarRef varID=\"y\"/><functionDefn><griddedTableDef><breakpointRefs>{refs}</breakpointRefs><dataTable>1, 2</dataTable></griddedTableDef></functionDefn></function>");
    let e = refused(&body);
    assert!(matches!(e.kind.as_ref(), ErrorKind::Invalid(m) if m.contains("256 × 256") && m.contains("more values than any table")), "{e}");
}

#[test]
fn an_unsupported_operator_and_a_duplicate_id_are_named() {
    let e = refused(&format!("{X}<variableDef name=\"y\" varID=\"y\" units=\"nd\"><calculation><math><apply><factorial/><ci>x</ci></apply></math></calculation></variableDef>"));
    assert!(matches!(e.kind.as_ref(), ErrorKind::Unsupported(op, list) if op == "factorial" && list.contains("arctan")), "{e}");
    let e = refused(&format!("{X}\n{X}"));
    assert_eq!(*e.kind, ErrorKind::Duplicate { id: "x".into(), first_line: 4 });
}

#[test]
fn a_file_that_is_not_xml_or_not_a_model_is_refused() {
    let e = parse("<DAVEfunc><variableDef", Path::new("cut.dml")).unwrap_err();
    assert!(matches!(*e.kind, ErrorKind::Xml(_)), "{e}");
    let e = parse("<?xml version=\"1.0\"?><svg/>", Path::new("a.svg")).unwrap_err();
    assert_eq!(*e.kind, ErrorKind::NotDaveFunc("svg".into()));
}

/// A check case whose expected output is wrong fails, naming the output and its line.
#[test]
fn a_check_case_that_disagrees_with_the_model_fails() {
    let m = parse(
        &document(&format!(
            "{X}<variableDef name=\"twice\" varID=\"y\" units=\"nd\"><calculation><math><apply><times/><cn>2</cn><ci>x</ci></apply></math></calculation><isOutput/></variableDef>\n\
             <checkData><staticShot name=\"s\"><checkInputs><signal><signalName>x</signalName><signalUnits>deg</signalUnits><signalValue>4</signalValue></signal></checkInputs>\n\
             <checkOutputs><signal><signalName>twice</signalName><signalValue>8.5</signalValue><tol>0.1</tol></signal></checkOutputs></staticShot></checkData>"
        )),
        Path::new("c.dml"),
    )
    .unwrap();
    let r = &m.run_checks()[0];
    assert!(!r.passes());
    let negative =
        document(&format!("{X}<checkData><staticShot name=\"s\"><checkOutputs><signal><varID>x</varID><signalValue>1</signalValue><tol>-0.1</tol></signal></checkOutputs></staticShot></checkData>"));
    let e = parse(&negative, Path::new("t.dml")).unwrap_err();
    assert_eq!((*e.kind).clone(), ErrorKind::Invalid("tol = -0.1: a tolerance is 0 or more".into()));
    assert_eq!(e.place.element, "tol");
    assert_eq!((r.outputs[0].got, r.outputs[0].expected, r.outputs[0].line), (8.0, 8.5, 6));
}

/// Nesting deeper than the loader allows is refused by line before the parser recurses on it (a
/// stack overflow before); a model of 40,000 variables loads (in 7.8 s when a line lookup scanned
/// the text from its start, quadratic; now in linear time).
#[test]
fn deep_nesting_is_refused_and_a_large_model_loads_in_linear_time() {
    let deep = document(&format!("{X}\n{}{}", "<a>".repeat(20_000), "</a>".repeat(20_000)));
    let e = parse(&deep, Path::new("deep.dml")).unwrap_err();
    assert_eq!(*e.kind, ErrorKind::Invalid("elements nested deeper than 256".into()));
    assert_eq!(e.place.line, 5);
    let nested = document(&format!(
        "{X}<variableDef name=\"y\" varID=\"y\" units=\"nd\"><calculation><math>{}<ci>x</ci>{}</math></calculation></variableDef>",
        "<apply><minus/>".repeat(10_000),
        "</apply>".repeat(10_000)
    ));
    assert!(matches!(*parse(&nested, Path::new("n.dml")).unwrap_err().kind, ErrorKind::Invalid(_)));
    // At the limit, with comments, quoted '>' and a DOCTYPE in the way: loaded.
    let ok = format!("<?xml version=\"1.0\"?>\n<!DOCTYPE DAVEfunc [<!ENTITY e \"x\">]>\n<DAVEfunc><!-- <a><a> --><fileHeader name=\"a > b\"/>{X}<variableDef name=\"y\" varID=\"y\" units=\"nd\"><calculation><math>{}<ci>x</ci>{}</math></calculation></variableDef></DAVEfunc>", "<apply><minus/>".repeat(250), "</apply>".repeat(250));
    assert!(parse(&ok, Path::new("ok.dml")).is_ok());
    let many: String = (0..40_000).map(|i| format!("<variableDef name=\"v{i}\" varID=\"v{i}\" units=\"nd\" initialValue=\"{i}\"/>\n")).collect();
    let m = parse(&document(&many), Path::new("many.dml")).unwrap();
    assert_eq!(m.variables().len(), 40_000);
}
