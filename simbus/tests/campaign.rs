//! Campaigns as a user runs them: `scripts/campaign.sh` over real trios, in parallel and one by
//! one, interrupted and resumed.

use simbus_tests::{bin_dir, finished_cases, processes, read_text as read, root};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn scratch(name: &str) -> PathBuf {
    let d = simbus_tests::scratch("simbus-campaign", name);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn campaign(dir: &Path, draws: usize) -> PathBuf {
    simbus_tests::short_campaign(dir, draws)
}

fn campaign_sh(campaign: &Path, out: &Path, jobs: usize) -> Command {
    let mut c = Command::new(root().join("scripts/campaign.sh"));
    c.arg(campaign).args(["--jobs", &jobs.to_string(), "--out"]).arg(out).env("SIMBUS_BIN", bin_dir()).current_dir(root());
    c
}

#[test]
fn six_cases_in_parallel_give_the_same_table_as_one_by_one() {
    let dir = scratch("parallel");
    let c = campaign(&dir, 3);
    let (par, seq) = (dir.join("par"), dir.join("seq"));
    let o = campaign_sh(&c, &par, 3).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = campaign_sh(&c, &seq, 1).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (a, b) = (std::fs::read_to_string(par.join("campaign.csv")).unwrap(), std::fs::read_to_string(seq.join("campaign.csv")).unwrap());
    assert_eq!(a.lines().count(), 7, "{a}");
    assert_eq!(a, b);
    // The seeded draws are in the table, each flown by both controllers.
    let rows: Vec<Vec<&str>> = a.lines().skip(1).map(|l| l.split(',').collect()).collect();
    assert_eq!(rows[0][2], rows[1][2]);
    assert!(rows.iter().all(|r| r[0].starts_with(r[1])));
    let report = std::fs::read_to_string(par.join("REPORT.md")).unwrap();
    assert!(report.contains("## Survival boundary in `lambda_e`"), "{report}");
    assert!(par.join("rms_alpha.png").exists() && par.join("map_adaptive.png").exists());
}

#[test]
fn a_campaign_flown_in_one_process_gives_the_table_the_trios_give() {
    // Its faults (an elevator loss, a noisy sensor) need no process: the cases fly on threads
    // of the runner, the same flights to the bit, so the same campaign.csv.
    let dir = scratch("in-process");
    let c = campaign(&dir, 3);
    let (trio, one) = (dir.join("trio"), dir.join("one"));
    let o = campaign_sh(&c, &trio, 2).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = campaign_sh(&c, &one, 2).args(["--mode", "in-process"]).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (a, b) = (std::fs::read_to_string(trio.join("campaign.csv")).unwrap(), std::fs::read_to_string(one.join("campaign.csv")).unwrap());
    assert_eq!(a.lines().count(), 7, "{a}");
    assert_eq!(a, b);
    // Was (the twelfth session): a report that could not be drawn (a full disk) ended the
    // campaign exit 2, "refused", hiding its cases; now they are listed and it ends exit 4,
    // saying how to draw it again. A folder where a figure goes cannot take it.
    std::fs::remove_file(one.join("rms_alpha.png")).unwrap();
    std::fs::create_dir(one.join("rms_alpha.png")).unwrap();
    let o = campaign_sh(&c, &one, 2).args(["--mode", "in-process"]).output().unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(4), "{e}");
    assert!(e.contains("6 of 6 cases finished, 0 failed, 0 missing, but the report could not be written") && e.contains("simbus report campaign"), "{e}");
    std::fs::remove_dir(one.join("rms_alpha.png")).unwrap();
    // A campaign with a process fault is refused in-process, before anything flies.
    let base = std::fs::read_to_string(dir.join("base.toml")).unwrap() + "[[fault]]\nkind = \"controller-crash\"\nstart_s = 25.0\nrestart = \"warm\"\n";
    std::fs::write(dir.join("crash-base.toml"), base).unwrap();
    let crash = dir.join("crash.toml");
    std::fs::write(&crash, std::fs::read_to_string(&c).unwrap().replace("base = \"base.toml\"", "base = \"crash-base.toml\"")).unwrap();
    let o = campaign_sh(&crash, &dir.join("crash"), 1).args(["--mode", "in-process"]).output().unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && e.contains("--mode trio"), "{e}");
    // Was: the refused plan left `plan/` and `schedules/`, and the next attempt was refused as a
    // folder of strangers' files. It leaves nothing: the second attempt is refused as the first.
    assert!(!dir.join("crash/plan").exists() && !dir.join("crash/schedules").exists());
    let o = campaign_sh(&crash, &dir.join("crash"), 1).args(["--mode", "in-process"]).output().unwrap();
    let again = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && again.contains("--mode trio") && !again.contains("holds files"), "{again}");
}

/// Was: Ctrl-C while a campaign designed its schedules was not seen until they were all done.
/// A stop is seen between two cases: exit 130's error (an `Ending`), nothing of the attempt
/// left in a folder never planned, and the next plan goes through.
#[test]
fn a_campaign_stopped_while_it_plans_stops_before_the_next_case_and_leaves_the_folder_as_it_was() {
    use simbus::campaign::{spec::Campaign, Flight, Mode};
    use std::sync::atomic::AtomicBool;
    let dir = scratch("stopped-planning");
    let c = Campaign::load(&campaign(&dir, 1)).unwrap();
    let flight = Flight { mode: Mode::InProcess, record: false, lean: false };
    let e = simbus::campaign::plan_folder(&c, &dir.join("out"), flight, &AtomicBool::new(true)).unwrap_err();
    let ending = e.downcast_ref::<sim::fly::Ending>().expect("a stop says how the command ends");
    assert_eq!(ending.exit, simbus_shared::status::RunExit::Interrupted, "{e:#}");
    assert!(ending.reason.contains("0 of 2 cases planned"), "{e:#}");
    let left: Vec<_> = std::fs::read_dir(dir.join("out")).unwrap().flatten().map(|e| e.file_name()).filter(|n| n != "campaign.lock").collect();
    assert!(left.is_empty(), "{left:?}");
    let out = simbus::campaign::plan_folder(&c, &dir.join("out"), flight, &AtomicBool::new(false)).unwrap();
    // Was (the seventh session): a re-plan refused after its design (a case the new schedule
    // does not cover) rewrote the planned folder's schedule — its `design_time_s` — while
    // `plan.json` kept the old hash, and every `run-case` then failed as "changed". Nothing is
    // written until every case is planned.
    let files = |d: &Path| -> Vec<(PathBuf, Vec<u8>)> {
        let mut v: Vec<_> = std::fs::read_dir(d.join("schedules")).unwrap().flatten().map(|e| (e.path(), std::fs::read(e.path()).unwrap())).collect();
        v.push((d.join("plan.json"), std::fs::read(d.join("plan.json")).unwrap()));
        v.sort();
        v
    };
    let before = files(&out);
    let base = std::fs::read_to_string(dir.join("base.toml")).unwrap().replace("altitude_ft = 54614.3", "altitude_ft = 130000.0");
    std::fs::write(dir.join("high.toml"), base).unwrap();
    let high = dir.join("high-campaign.toml");
    std::fs::write(&high, std::fs::read_to_string(dir.join("campaign.toml")).unwrap().replace("base = \"base.toml\"", "base = \"high.toml\"")).unwrap();
    let e = simbus::campaign::plan_folder(&Campaign::load(&high).unwrap(), &out, flight, &AtomicBool::new(false)).unwrap_err();
    assert!(format!("{e:#}").contains("covered region"), "{e:#}");
    assert!(files(&out) == before, "the refused re-plan changed the planned folder");
    // A case no longer planned leaves with its scenario (was: 4,000 files for 2,000 cases).
    std::fs::write(out.join("plan/gone-case.toml"), "name = \"gone\"\n").unwrap();
    simbus::campaign::plan_folder(&c, &out, flight, &AtomicBool::new(false)).unwrap();
    assert!(!out.join("plan/gone-case.toml").exists());
    assert_eq!(std::fs::read_dir(out.join("plan")).unwrap().count(), 2);
}

#[test]
fn an_interrupted_campaign_resumes_without_flying_finished_cases_again() {
    let dir = scratch("resume");
    let c = campaign(&dir, 4);
    let out = dir.join("out");
    let mut child = campaign_sh(&c, &out, 1).stdout(Stdio::null()).stderr(Stdio::null()).spawn().unwrap();
    let deadline = Instant::now() + Duration::from_secs(120);
    while finished_cases(&out).len() < 2 {
        assert!(Instant::now() < deadline, "no two cases finished in 120 s");
        std::thread::sleep(Duration::from_millis(20));
    }
    // Ctrl-C to the campaign (campaign.sh has become `simbus campaign`; it stops the case in
    // flight).
    assert_eq!(unsafe { libc::kill(child.id() as i32, libc::SIGINT) }, 0);
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(130), "interrupted campaigns exit 130");
    let before = finished_cases(&out);
    assert!((2..8).contains(&before.len()), "{} finished", before.len());
    let stamps: Vec<_> = before.iter().map(|p| std::fs::metadata(p).unwrap().modified().unwrap()).collect();
    // No trio of the stopped case is left running.
    std::thread::sleep(Duration::from_millis(500));
    let left: Vec<String> = processes().into_iter().map(|(_, cmdline)| cmdline).filter(|c| c.contains(&out.display().to_string())).collect();
    assert!(left.is_empty(), "processes left: {left:?}");

    let o = campaign_sh(&c, &out, 2).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let log = String::from_utf8_lossy(&o.stderr);
    assert!(log.contains(&format!("{} of 8 cases already finished: skipped", before.len())), "{log}");
    assert_eq!(finished_cases(&out).len(), 8);
    for (p, t) in before.iter().zip(stamps) {
        assert_eq!(std::fs::metadata(p).unwrap().modified().unwrap(), t, "{} was flown again", p.display());
    }
    assert_eq!(std::fs::read_to_string(out.join("campaign.csv")).unwrap().lines().count(), 9);

    // A case record this runner cannot read (another version's, or damaged) is set aside with
    // its flight, never deleted, and the case flown again.
    let damaged = before[0].clone();
    std::fs::write(&damaged, "{\"case\": ").unwrap();
    let o = campaign_sh(&c, &out, 2).output().unwrap();
    let log = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success() && log.contains("unreadable") && log.contains("flown again"), "{log}");
    let case_dir = damaged.parent().unwrap();
    let aside = case_dir.with_file_name(format!("{}.unreadable", case_dir.file_name().unwrap().to_string_lossy()));
    assert!(aside.join("run").join("summary.json").exists() && std::fs::read_to_string(aside.join("case.json")).unwrap() == "{\"case\": ", "{}", aside.display());
    assert_eq!(finished_cases(&out).len(), 8);

    // An edited campaign (another seed: other draws) makes new cases: nothing is taken from
    // the old flights.
    let table_before = std::fs::read_to_string(out.join("campaign.csv")).unwrap();
    std::fs::write(&c, std::fs::read_to_string(&c).unwrap().replace("seed = 5", "seed = 6")).unwrap();
    let o = campaign_sh(&c, &out, 2).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(!String::from_utf8_lossy(&o.stderr).contains("already finished"));
    let table_after = std::fs::read_to_string(out.join("campaign.csv")).unwrap();
    assert_eq!(table_after.lines().count(), 9);
    assert_ne!(table_after.lines().nth(1), table_before.lines().nth(1));
}

#[test]
fn a_planned_folder_flies_case_by_case_and_gathers_whatever_is_there() {
    // The index contract any array engine (Slurm, Kubernetes Indexed Jobs, AWS Batch) drives.
    let dir = scratch("index");
    let c = campaign(&dir, 2);
    let (local, out) = (dir.join("local"), dir.join("out"));
    let simbus = simbus_tests::bin("simbus");
    let cmd = |args: &[&str]| Command::new(&simbus).args(args).env("SIMBUS_BIN", bin_dir()).output().unwrap();
    let o = cmd(&["plan", c.to_str().unwrap(), "--out", out.to_str().unwrap(), "--mode", "in-process"]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("4 cases planned"), "{}", String::from_utf8_lossy(&o.stderr));
    let plan: serde_json::Value = serde_json::from_str(&read(&out.join("plan.json"))).unwrap();
    assert_eq!(plan["cases"].as_array().unwrap().len(), 4);
    assert!(out.join("plan").join(format!("{}.toml", plan["cases"][3]["id"].as_str().unwrap())).exists());

    // An index out of range names the plan and the range.
    let o = cmd(&["run-case", out.to_str().unwrap(), "4"]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.code() == Some(2) && e.contains("plan.json") && e.contains("0 to 3"), "{e}");

    // Cases 0 and 2 flown, then a gathering: two rows, two missing, exit 1.
    for i in ["0", "2"] {
        let o = cmd(&["run-case", out.to_str().unwrap(), i]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let o = cmd(&["run-case", out.to_str().unwrap(), "0"]);
    assert!(o.status.success() && String::from_utf8_lossy(&o.stderr).contains("not flown again"));
    let o = cmd(&["gather", out.to_str().unwrap()]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.code() == Some(1) && e.contains("missing") && e.contains("2 of 4 cases finished"), "{e}");
    let meta: serde_json::Value = serde_json::from_str(&read(&out.join("campaign.json"))).unwrap();
    assert_eq!((meta["finished"].as_u64(), meta["missing"].as_array().map(Vec::len)), (Some(2), Some(2)), "{meta}");

    // The other two, and the table is the local engine's.
    for i in ["1", "3"] {
        assert!(cmd(&["run-case", out.to_str().unwrap(), i]).status.success());
    }
    assert!(cmd(&["gather", out.to_str().unwrap()]).status.success());
    // Slurm's options without the Slurm engine, and the Slurm engine without Slurm's commands,
    // are refused with the reason.
    let o = cmd(&["campaign", c.to_str().unwrap(), "--out", out.to_str().unwrap(), "--partition", "short"]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.code() == Some(2) && e.contains("--partition is for --engine slurm"), "{e}");
    let o = Command::new(&simbus)
        .args(["campaign", c.to_str().unwrap(), "--out", dir.join("no-slurm").to_str().unwrap(), "--engine", "slurm", "--mode", "in-process"])
        .env("SIMBUS_BIN", bin_dir())
        .env("PATH", "/nonexistent")
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.code() == Some(2) && e.contains("sbatch is not on PATH"), "{e}");
    let o = campaign_sh(&c, &local, 2).args(["--mode", "in-process"]).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(read(&out.join("campaign.csv")), read(&local.join("campaign.csv")));
}

#[test]
fn a_case_another_process_finished_while_the_engine_worked_counts_as_finished_not_as_flown_by_it() {
    use simbus::campaign::case::{self, CaseEnd, Host, Schedules};
    use simbus::campaign::{local, spec::Campaign, Flight, Mode};
    use std::sync::atomic::AtomicBool;
    let dir = scratch("elsewhere");
    let c = Campaign::load(&campaign(&dir, 1)).unwrap();
    let out = simbus::campaign::plan_folder(&c, &dir.join("out"), Flight { mode: Mode::InProcess, record: false, lean: false }, &std::sync::atomic::AtomicBool::new(false)).unwrap();
    let plan = simbus_shared::campaign::CampaignPlan::read(&out).unwrap();
    assert_eq!(plan.cases.len(), 2);
    let (stop, host) = (AtomicBool::new(false), Host::binaries(Some(bin_dir())));
    // Case 0 is finished by "another process" after the engine listed both cases to fly.
    assert!(matches!(case::fly(&out, &plan, 0, &host, &Schedules::default(), &stop).unwrap(), CaseEnd::Finished(_)));
    let flown = local::fly(&out, &plan, &[0, 1], 1, host, &stop).unwrap();
    assert_eq!((flown.count(), flown.elsewhere(), flown.failures()), (1, 1, 0), "the engine flew case 1 only");
}

/// Was (the twenty-first hostile session): a campaign of the F-16 over its centre of mass flew
/// every case on the first case's schedule, and one with a case lost before its fault (so with
/// no tracking errors) could not write its report. Each set-up designs its own schedule; the
/// early loss is a result the report draws.
#[test]
fn an_f16_campaign_designs_a_schedule_for_each_set_up_and_reports_a_case_lost_before_its_fault() {
    let dir = scratch("f16");
    let c = dir.join("f16.toml");
    std::fs::write(
        &c,
        format!(
            "name = \"f16\"\nbase = {:?}\ncontrollers = [\"adaptive\"]\n[fixed]\n\"divergence.max_abs_alpha_deg\" = 40.0\n\
             [[parameter]]\nname = \"cg\"\nset = \"aircraft.daveml.inertia_set.CG_PCT_MAC\"\nvalues = [25.0, 35.0]\n\
             [[parameter]]\nname = \"amax\"\nset = \"divergence.max_abs_alpha_deg\"\nvalues = [40.0, 2.0]\n",
            root().join("scenarios/f16-climb-elevator-loss.toml").display().to_string()
        ),
    )
    .unwrap();
    let out = dir.join("out");
    let o = campaign_sh(&c, &out, 2).args(["--mode", "in-process"]).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let schedules: Vec<_> = std::fs::read_dir(out.join("schedules")).unwrap().flatten().map(|e| e.file_name()).collect();
    assert_eq!(schedules.len(), 2, "{schedules:?}");
    let table = read(&out.join("campaign.csv"));
    // Lost at once, |α| above 2° (the trim's α is 2.2° at CG 25 %), before the fault at 30 s.
    let early: Vec<&str> = table.lines().filter(|l| l.contains("__amax=2,")).collect();
    assert!(early.len() == 2 && early.iter().all(|l| l.contains(",false,true,") && l.contains(",alpha,")), "{table}");
    assert!(read(&out.join("REPORT.md")).contains("## Survival boundary"), "the report drawn");
    // The aft centre of mass flies another trim, on its own schedule: another flight.
    let flown = |id: &str| table.lines().find(|l| l.starts_with(id)).unwrap().split(',').skip(10).collect::<Vec<_>>().join(",");
    assert_ne!(flown("adaptive__cg=25__amax=40"), flown("adaptive__cg=35__amax=40"));
    // A case flown on another schedule (another version's design) is no finished case of this
    // plan: resumed, it flies again.
    let record = out.join("cases/adaptive__cg=25__amax=40/case.json");
    let mut r: serde_json::Value = serde_json::from_str(&read(&record)).unwrap();
    r["summary"]["schedule_sha256"] = serde_json::Value::String("0".repeat(64));
    std::fs::write(&record, r.to_string()).unwrap();
    let o = campaign_sh(&c, &out, 2).args(["--mode", "in-process"]).output().unwrap();
    let log = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success() && log.contains("3 of 4 cases already finished"), "{log}");
}
