//! Sweeps: the case enumeration and draws, results that do not depend on the number of workers
//! or on interruptions, failures as rows, and specification errors that name the field before
//! anything runs. Every file is written inside the test's own temporary folder.

use detumble::sweep::{collect, run_case, run_cases, RunSettings, Sweep, SweepFolder};
use detumble::Error;
use std::path::{Path, PathBuf};

/// A fresh folder under the target directory's temporary space, unique to the test.
fn tmp(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("sweep-{name}-{}", std::process::id()));
    if d.exists() {
        // only what this test made earlier (same name and process id)
        std::fs::remove_dir_all(&d).unwrap();
    }
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Six short cases: two friction values on a grid, three random spin vectors each; 1.5 s of
/// Simulation 2 (SMC) with the hands closing at once, so that the tips touch.
const SMALL: &str = r#"
name = "small"
base = "sim2_smc"
set = ["duration=1.5", "effector.schedule=[0.0, 0.5]", "record_dt=0.05"]
seed = 42
draws = 3
window = [1.0, 1.5]
metrics = ["final_omega", "first_contact", "contact_duty", "final_nutation"]

[[axis]]
path = "contact.friction.mu"
values = [0.05, 0.2]

[[dispersion]]
path = "target.omega_deg"
kind = "unit_vector"
low = 5.0
high = 10.0
"#;

fn small() -> Sweep {
    Sweep::parse(SMALL, "small.toml", Path::new(".")).unwrap()
}

#[test]
fn cases_enumerate_the_grid_and_draw_reproducibly() {
    let s = small();
    assert_eq!(s.case_count(), 6);
    assert_eq!(
        s.value_columns(),
        ["contact.friction.mu", "target.omega_deg[0]", "target.omega_deg[1]", "target.omega_deg[2]"]
    );
    for id in 0..6 {
        let c = s.case(id);
        // first axis slowest: cases 0-2 at mu = 0.05, 3-5 at mu = 0.2
        let mu = c.values[0].as_float().unwrap();
        assert_eq!(mu, if id < 3 { 0.05 } else { 0.2 });
        // the spin vector's norm is within [5, 10] deg/s
        let w: Vec<f64> = c.values[1].as_array().unwrap().iter().map(|v| v.as_float().unwrap()).collect();
        let n = (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt();
        assert!((5.0..=10.0).contains(&n), "case {id}: |omega| = {n}");
        // a case drawn alone is the same case (another Sweep, other cases drawn before or not)
        assert_eq!(small().case(id), c);
        // its scenario carries the values
        let sc = s.scenario(&c).unwrap();
        match sc.contact.friction {
            detumble::contact::FrictionLaw::Regularized { mu: m, .. } => assert_eq!(m, mu),
            other => panic!("friction law {other:?}"),
        }
        assert_eq!(sc.target.omega_deg.to_vec(), w);
        assert_eq!(sc.name, format!("case_{id:06}"));
    }
    // different draws differ
    assert_ne!(s.case(0).values[1], s.case(1).values[1]);
}

#[test]
fn results_do_not_depend_on_workers_or_interruptions() {
    let s = small();
    let run = |dir: &Path, jobs: usize| {
        let f = SweepFolder::create(dir, &s, false).unwrap();
        let ids = f.pending(s.case_count());
        assert_eq!(ids.len(), 6);
        run_cases(&s, &f, &ids, &RunSettings { jobs, keep_runs: false }, |_| {}).unwrap();
        assert!(collect(&f).unwrap().is_empty());
        std::fs::read(f.path().join("results.csv")).unwrap()
    };
    let d = tmp("workers");
    let one = run(&d.join("one"), 1);
    let two = run(&d.join("two"), 2);
    assert_eq!(String::from_utf8_lossy(&one), String::from_utf8_lossy(&two), "--jobs 1 and --jobs 2");

    // interrupted after two cases, with a half-written temporary file and a lone wall-time file
    // (as a kill between the two writes leaves them), then resumed
    let r = d.join("resumed");
    let f = SweepFolder::create(&r, &s, false).unwrap();
    run_cases(&s, &f, &[0, 4], &RunSettings { jobs: 2, keep_runs: false }, |_| {}).unwrap();
    std::fs::write(f.path().join("results/.tmp-1-0-case_000001.csv"), "id,con").unwrap();
    std::fs::write(f.path().join("results/case_000002.time"), "0.5\n").unwrap();
    // a second start without --resume is refused, the folder untouched
    assert!(SweepFolder::create(&r, &s, false).is_err());
    let f = SweepFolder::create(&r, &s, true).unwrap();
    let pending = f.pending(s.case_count());
    assert_eq!(pending, [1, 2, 3, 5]);
    // with cases missing, collect says which
    assert_eq!(collect(&f).unwrap(), [1, 2, 3, 5]);
    run_cases(&s, &f, &pending, &RunSettings { jobs: 1, keep_runs: false }, |_| {}).unwrap();
    assert!(collect(&f).unwrap().is_empty());
    let resumed = std::fs::read(f.path().join("results.csv")).unwrap();
    assert_eq!(String::from_utf8_lossy(&one), String::from_utf8_lossy(&resumed), "killed and resumed");

    // the table: a header, one row per case, the statuses of runs that went to the end
    let text = String::from_utf8(one).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 7);
    assert!(lines[0].starts_with("id,contact.friction.mu,target.omega_deg[0],target.omega_deg[1],target.omega_deg[2],status,simulated_time,message,"));
    assert!(lines[0].contains("contact_duty[1]"));
    for (k, l) in lines[1..].iter().enumerate() {
        assert!(l.starts_with(&format!("{k},")));
        assert!(l.contains(",duration,1.5,,"), "row {k}: {l}");
    }
    // cases.csv was written with every case's values
    let cases = std::fs::read_to_string(f.path().join("cases.csv")).unwrap();
    assert_eq!(cases.lines().count(), 7);
    // a different spec in the same folder is refused
    let other = Sweep::parse(&SMALL.replace("seed = 42", "seed = 43"), "other.toml", Path::new(".")).unwrap();
    assert!(SweepFolder::create(&r, &other, true).is_err());
}

#[test]
fn a_case_alone_gives_its_row_of_the_sweep() {
    let s = small();
    let d = tmp("alone");
    let f = SweepFolder::create(&d, &s, false).unwrap();
    run_cases(&s, &f, &[0, 1, 2, 3, 4, 5], &RunSettings { jobs: 2, keep_runs: false }, |_| {}).unwrap();
    collect(&f).unwrap();
    let table = std::fs::read_to_string(f.path().join("results.csv")).unwrap();
    let alone = run_case(&s, 4, None);
    assert_eq!(table.lines().nth(5).unwrap(), alone.row);
}

#[test]
fn failures_are_rows_and_the_sweep_goes_on() {
    // cases 2 and 3 cannot be placed (a 50 m standoff is out of reach): error rows; case 1 diverges
    // (zero-order-hold control with the mass-matrix-diagonal estimate is unstable at 1 ms, once
    // the actuator limits, which would hold it, are lifted to the largest a scenario takes);
    // case 0 runs
    let spec = r#"
name = "failing"
base = "sim2_ppasmc"
set = ["duration=0.5", "record_dt=0.01", "control.limits.joint_torque=[1e12, 1e12, 1e12, 1e12, 1e12, 1e12, 1e12]", "control.limits.drive_force=1e12"]
[[axis]]
path = "effector.standoff"
values = [0.0, 50.0]
[[axis]]
path = "integrator"
values = ["bdf2", "semi_implicit_euler"]
"#;
    let s = Sweep::parse(spec, "failing.toml", Path::new(".")).unwrap();
    assert_eq!(s.case_count(), 4);
    let d = tmp("failing");
    let f = SweepFolder::create(&d, &s, false).unwrap();
    let out = run_cases(&s, &f, &[0, 1, 2, 3], &RunSettings { jobs: 2, keep_runs: false }, |_| {}).unwrap();
    let status: Vec<&str> = out.iter().map(|o| o.status.as_str()).collect();
    assert_eq!(status, ["duration", "diverged", "error", "error"]);
    assert!(out[1].message.contains("diverged") || out[1].message.contains("dynamics failed"), "{}", out[1].message);
    // the placement's IK fails (its message says so)
    assert!(out[2].message.contains("ik") || out[2].message.contains("placement"), "{}", out[2].message);
    assert!(collect(&f).unwrap().is_empty());
    let table = std::fs::read_to_string(f.path().join("results.csv")).unwrap();
    let header_cells = table.lines().next().unwrap().split(',').count();
    // every row has the header's cells (an error row has empty metric cells; the messages
    // here hold no comma, so splitting on commas counts cells)
    for l in table.lines().skip(1) {
        assert_eq!(l.split(',').count(), header_cells, "{l}");
    }
}

fn error_of(spec: &str) -> Error {
    Sweep::parse(spec, "bad.toml", Path::new(".")).expect_err("a bad spec")
}

fn field_of(e: &Error) -> String {
    match e {
        Error::Scenario { field, .. } => field.clone(),
        other => panic!("not a located error: {other}"),
    }
}

#[test]
fn bad_specs_are_located_errors() {
    let base = "name = \"b\"\nbase = \"sim2_smc\"\nset = [\"duration=1\"]\n";
    // an unknown scenario path: the axis is named, with the case and the field
    let e = error_of(&format!("{base}[[axis]]\npath = \"target.mas\"\nvalues = [1.0]\n"));
    assert_eq!(field_of(&e), "sweep.axis[0]", "{e}");
    assert!(e.to_string().contains("target.mas"), "{e}");
    // an empty axis
    let e = error_of(&format!("{base}[[axis]]\npath = \"target.mass\"\nvalues = []\n"));
    assert_eq!(field_of(&e), "sweep.axis[0].values", "{e}");
    // a uniform with low >= high, on its line
    let e =
        error_of(&format!("{base}[[dispersion]]\npath = \"target.mass\"\nkind = \"uniform\"\nlow = 3.0\nhigh = 1.0\n"));
    assert_eq!(field_of(&e), "sweep.dispersion[0].high", "{e}");
    match &e {
        Error::Scenario { line, .. } => assert!(line.is_some(), "{e}"),
        _ => unreachable!(),
    }
    // a log-uniform through zero, a normal without std, a parameter that does not apply
    let e = error_of(&format!(
        "{base}[[dispersion]]\npath = \"target.mass\"\nkind = \"log_uniform\"\nlow = 0.0\nhigh = 1.0\n"
    ));
    assert_eq!(field_of(&e), "sweep.dispersion[0].low", "{e}");
    let e = error_of(&format!("{base}[[dispersion]]\npath = \"target.mass\"\nkind = \"normal\"\nmean = 1.0\n"));
    assert_eq!(field_of(&e), "sweep.dispersion[0].std", "{e}");
    let e = error_of(&format!(
        "{base}[[dispersion]]\npath = \"target.mass\"\nkind = \"uniform\"\nlow = 1.0\nhigh = 2.0\nstd = 1.0\n"
    ));
    assert_eq!(field_of(&e), "sweep.dispersion[0].std", "{e}");
    // an unknown distribution, an unknown key
    let e = error_of(&format!("{base}[[dispersion]]\npath = \"target.mass\"\nkind = \"cauchy\"\n"));
    assert!(e.to_string().contains("cauchy"), "{e}");
    let e = error_of(&format!("{base}seeds = 3\n"));
    assert!(e.to_string().contains("seeds"), "{e}");
    // a value a scenario refuses (a negative mass), found before any case runs
    let e = error_of(&format!("{base}[[axis]]\npath = \"target.mass\"\nvalues = [500.0, -1.0]\n"));
    assert_eq!(field_of(&e), "sweep.axis[0]", "{e}");
    assert!(e.to_string().contains("case 1"), "{e}");
    // a metric that does not exist; draws without a dispersion; a base that is not there
    let e = error_of(&format!("{base}metrics = [\"final_omegaa\"]\n"));
    assert_eq!(field_of(&e), "sweep.metrics[0]", "{e}");
    let e = error_of(&format!("{base}draws = 5\n"));
    assert_eq!(field_of(&e), "sweep.draws", "{e}");
    let e = error_of("name = \"b\"\nbase = \"no_such_scenario\"\n");
    assert_eq!(field_of(&e), "sweep.base", "{e}");
    // a name that could leave the output folder, a swept name
    let e = error_of("name = \"../x\"\nbase = \"sim2_smc\"\n");
    assert_eq!(field_of(&e), "sweep.name", "{e}");
    let e = error_of(&format!("{base}[[axis]]\npath = \"name\"\nvalues = [\"a\"]\n"));
    assert_eq!(field_of(&e), "sweep.axis[0].path", "{e}");
    // figures that draw columns results.csv will not have, or too many bins: before any case
    let spin = "[[dispersion]]\npath = \"target.omega_deg\"\nkind = \"unit_vector\"\nlow = 5.0\nhigh = 6.0\n";
    let e = error_of(&format!("{base}metrics = [\"final_omega\"]\n{spin}[[plot]]\nmetric = \"contact_duty[0]\"\nx = \"target.omega_deg|norm\"\n"));
    assert_eq!(field_of(&e), "sweep.plot[0].metric", "{e}");
    let e = error_of(&format!("{base}{spin}[[plot]]\nmetric = \"final_omega\"\nx = \"target.mass|norm\"\n"));
    assert_eq!(field_of(&e), "sweep.plot[0].x", "{e}");
    let e = error_of(&format!(
        "{base}{spin}[[plot]]\nmetric = \"final_omega\"\nx = \"target.omega_deg[0]\"\nlines = \"status:detumbled\"\n"
    ));
    assert_eq!(field_of(&e), "sweep.plot[0].lines", "{e}");
    let e =
        error_of(&format!("{base}{spin}[[plot]]\nmetric = \"final_omega\"\nx = \"target.omega_deg|norm\"\nbins = 0\n"));
    assert_eq!(field_of(&e), "sweep.plot[0].bins", "{e}");
    let e = error_of(&format!(
        "{base}{spin}[[map]]\nmetric = \"final_omega\"\nx = \"target.omega_deg[0]\"\ny = \"target.omega_deg[3]\"\n"
    ));
    assert_eq!(field_of(&e), "sweep.map[0].y", "{e}");
    // and the derived forms are accepted
    let ok = format!("{base}{spin}[[plot]]\nmetric = \"status:detumbled\"\nx = \"target.omega_deg|norm\"\nbins = 4\n");
    Sweep::parse(&ok, "ok.toml", Path::new(".")).unwrap();
}

#[test]
fn ranges_include_their_ends() {
    let spec = "name = \"r\"\nbase = \"sim2_smc\"\nset = [\"duration=1\"]\n[[axis]]\npath = \"target.mass\"\nrange = { start = 250.0, stop = 2000.0, count = 4, log = true }\n";
    let s = Sweep::parse(spec, "r.toml", Path::new(".")).unwrap();
    let v: Vec<f64> = (0..4).map(|k| s.case(k).values[0].as_float().unwrap()).collect();
    assert_eq!(v[0], 250.0);
    assert_eq!(v[3], 2000.0);
    // geometric: equal ratios (to rounding)
    assert!(((v[1] / v[0]) / (v[2] / v[1]) - 1.0).abs() < 1e-12, "{v:?}");
    assert!(((v[1] - 500.0).abs()) < 1e-9, "{v:?}");
}

#[test]
fn the_shipped_sweeps_are_valid() {
    // every case of every sweep in sweeps/ builds a valid scenario (what `detumble sweep`
    // checks before running)
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../sweeps");
    let mut n = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "toml") {
            let text = std::fs::read_to_string(&p).unwrap();
            let s = Sweep::parse(&text, &p.display().to_string(), &dir).unwrap_or_else(|e| panic!("{e}"));
            assert!(s.case_count() >= 6, "{}", p.display());
            assert_rectangular(&s.cases_csv(), &p.display().to_string());
            n += 1;
        }
    }
    assert!(n >= 4, "sweeps found: {n}");
}

/// Number of cells of one CSV line (quoted cells may hold commas).
fn cell_count(line: &str) -> usize {
    let (mut n, mut quoted) = (1, false);
    for c in line.chars() {
        match c {
            '"' => quoted = !quoted,
            ',' if !quoted => n += 1,
            _ => {}
        }
    }
    n
}

/// Every row of a table has as many cells as its header.
fn assert_rectangular(csv: &str, what: &str) {
    let mut lines = csv.lines();
    let width = cell_count(lines.next().expect("a header"));
    for (i, l) in lines.enumerate() {
        assert_eq!(cell_count(l), width, "{what}: row {i} `{l}`");
    }
}

#[test]
fn array_axes_take_one_column_per_element() {
    let base = "name = \"a\"\nbase = \"sim2_smc\"\nset = [\"duration=1\"]\n";
    // equal lengths: path[0], path[1]
    let s = Sweep::parse(
        &format!("{base}[[axis]]\npath = \"effector.schedule\"\nvalues = [[0.0, 0.5], [0.0, 0.8]]\n"),
        "a.toml",
        Path::new("."),
    )
    .unwrap();
    let csv = s.cases_csv();
    assert!(csv.starts_with("id,effector.schedule[0],effector.schedule[1]\n0,0,0.5\n"), "{csv}");
    assert_rectangular(&csv, "cases.csv");
    assert!(s.results_header().starts_with("id,effector.schedule[0],effector.schedule[1],status"));
    // unequal lengths: the whole value in one cell
    let s = Sweep::parse(
        &format!("{base}[[axis]]\npath = \"target.omega_deg\"\nvalues = [[1.0, 20.0, -1.0], [0.0, 20.0, 0.0, 1.0]]\n"),
        "b.toml",
        Path::new("."),
    );
    // a 4-vector spin is refused by the scenario; a consistent two-length axis does not exist
    // among the scenario's fields, so check the rule on the spec alone
    assert!(s.is_err());
    let axis: detumble::sweep::Axis = toml::from_str("path = \"x\"\nvalues = [[1.0, 2.0], [1.0, 2.0, 3.0]]").unwrap();
    assert_eq!(axis.width(), None);
    let axis: detumble::sweep::Axis = toml::from_str("path = \"x\"\nvalues = [1.0, 2.0]").unwrap();
    assert_eq!(axis.width(), None);
    let axis: detumble::sweep::Axis = toml::from_str("path = \"x\"\nvalues = [[1.0], [2.0]]").unwrap();
    assert_eq!(axis.width(), Some(1));
}

#[test]
fn common_draws_repeat_the_draws_at_every_grid_point() {
    let common = SMALL.replace("draws = 3", "draws = 3\ncommon_draws = true");
    let s = Sweep::parse(&common, "common.toml", Path::new(".")).unwrap();
    let own = small();
    for k in 0..3 {
        // grid point 0 (mu = 0.05) and 1 (mu = 0.2): the same spin vector for draw k
        let (a, b) = (s.case(k), s.case(3 + k));
        assert_eq!(a.values[1], b.values[1], "draw {k}");
        assert_ne!(a.values[0], b.values[0]);
        // and the first grid point's draws are those of the default seeding
        assert_eq!(a.values, own.case(k).values);
    }
    // without it, the second grid point draws anew
    assert_ne!(own.case(0).values[1], own.case(3).values[1]);
}

#[test]
fn a_release_is_a_row_with_its_reason() {
    // 0.5 F_pr for 0.5 s is reached right after contact (~2.7 s with the hands closing over
    // [0, 5] s); 1e9 F_pr never is
    let spec = r#"
name = "releasing"
base = "sim2_ppasmc"
set = ["duration=8", "effector.schedule=[0.0, 5.0]", "record_dt=0.05"]
[[axis]]
path = "supervisor.normal_force_factor"
values = [0.5, 1e9]
"#;
    let s = Sweep::parse(spec, "releasing.toml", Path::new(".")).unwrap();
    let d = tmp("releasing");
    let f = SweepFolder::create(&d, &s, false).unwrap();
    let out = run_cases(&s, &f, &[0, 1], &RunSettings { jobs: 2, keep_runs: false }, |_| {}).unwrap();
    assert_eq!(out[0].status, "released");
    assert!(out[0].message.starts_with("released at t = "), "{}", out[0].message);
    assert!(out[0].message.contains("normal force on effector") && out[0].message.contains("0.5 F_pr"));
    assert_eq!(out[1].status, "duration");
    assert!(out[1].message.is_empty());
    // the same row when the run keeps its folder (the other code path)
    let kept = run_case(&s, 0, Some(&d));
    assert_eq!((kept.status.as_str(), kept.message.as_str()), ("released", out[0].message.as_str()));
    assert_eq!(kept.row, out[0].row);
    collect(&f).unwrap();
    let table = std::fs::read_to_string(f.path().join("results.csv")).unwrap();
    assert!(table.lines().nth(1).unwrap().contains(",released,"), "{table}");
}
