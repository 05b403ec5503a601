//! Warm-loop timings of the dynamics algorithms, measured the way Pinocchio's reference
//! benchmark (`bench_pinocchio.cpp` in the anchors) measures them, so that the numbers can be
//! set side by side.
//!
//! Method: `NS` distinct random states are precomputed; a batch is one call on each of them
//! (cycled on one warm [`Data`] workspace); after 3 warm-up batches, `BATCHES` batches are
//! timed with both the wall clock and the thread's CPU clock. Reported per call (batch time
//! divided by `NS`): median and minimum over the batches, in nanoseconds.
//!
//! ```text
//! cargo run --release -p detumble --example timings -- [URDF] [--samples=1000] [--batches=200]
//!                                                          [--only=NAME[,NAME]] [--table]
//! ```
//!
//! Default URDF: `models/dual_arm.urdf` (free base). Output: one JSON object per line (a
//! `"model"` line, one `"call"` line per algorithm, a `"check"` line), or an aligned table with
//! `--table`. Names: `forward_kinematics_qv`, `rnea`, `crba`, `crba_upper`, `aba`,
//! `forward_dynamics_crba`.

use detumble::dynamics::{aba, crba, crba_upper, forward_dynamics_crba, forward_kinematics, rnea, Data};
use detumble::model::random::{random_configuration, random_vector, Rng};
use detumble::model::urdf::{parse_urdf, RootJoint};
use detumble::Model;
use std::hint::black_box;
use std::time::Instant;

/// `struct timespec` of 64-bit Linux.
#[repr(C)]
struct Timespec {
    tv_sec: i64,
    tv_nsec: i64,
}

#[cfg(target_os = "linux")]
extern "C" {
    fn clock_gettime(clk: i32, ts: *mut Timespec) -> i32;
}

/// `CLOCK_THREAD_CPUTIME_ID` on Linux.
#[cfg(target_os = "linux")]
const CLOCK_THREAD_CPUTIME_ID: i32 = 3;

/// CPU time consumed by the calling thread [ns] (`None` where the clock is unavailable).
fn thread_cpu_ns() -> Option<f64> {
    #[cfg(target_os = "linux")]
    {
        let mut ts = Timespec { tv_sec: 0, tv_nsec: 0 };
        // SAFETY: `ts` is a valid, writable `struct timespec`; the clock id is a constant of
        // the Linux ABI.
        let rc = unsafe { clock_gettime(CLOCK_THREAD_CPUTIME_ID, &mut ts) };
        if rc == 0 {
            return Some(ts.tv_sec as f64 * 1e9 + ts.tv_nsec as f64);
        }
        None
    }
    #[cfg(not(target_os = "linux"))]
    {
        None
    }
}

/// Per-call statistics over batches [ns].
struct Stat {
    wall_med: f64,
    wall_min: f64,
    wall_p90: f64,
    cpu_med: Option<f64>,
    cpu_min: Option<f64>,
}

fn median_min_p90(mut x: Vec<f64>) -> (f64, f64, f64) {
    x.sort_by(f64::total_cmp);
    (x[x.len() / 2], x[0], x[(0.9 * x.len() as f64) as usize])
}

/// Times `f(i)` for `i` in `0..ns`, `batches` times after 3 warm-up passes.
fn timeit(ns: usize, batches: usize, mut f: impl FnMut(usize) -> f64) -> Stat {
    let mut sink = 0.0;
    for _ in 0..3 {
        for i in 0..ns {
            sink += f(black_box(i));
        }
    }
    let mut wall = Vec::with_capacity(batches);
    let mut cpu = Vec::with_capacity(batches);
    for _ in 0..batches {
        let c0 = thread_cpu_ns();
        let t0 = Instant::now();
        for i in 0..ns {
            sink += f(black_box(i));
        }
        let dt = t0.elapsed();
        let c1 = thread_cpu_ns();
        wall.push(dt.as_nanos() as f64 / ns as f64);
        if let (Some(c0), Some(c1)) = (c0, c1) {
            cpu.push((c1 - c0) / ns as f64);
        }
    }
    black_box(sink);
    let (wall_med, wall_min, wall_p90) = median_min_p90(wall);
    let (cpu_med, cpu_min) = if cpu.is_empty() {
        (None, None)
    } else {
        let (m, mn, _) = median_min_p90(cpu);
        (Some(m), Some(mn))
    };
    Stat { wall_med, wall_min, wall_p90, cpu_med, cpu_min }
}

fn json_num(x: Option<f64>) -> String {
    x.map_or_else(|| "null".to_string(), |x| format!("{x:.1}"))
}

fn usage() -> ! {
    eprintln!("usage: timings [URDF] [--samples=N] [--batches=N] [--only=NAME[,NAME]] [--table]");
    std::process::exit(2);
}

fn main() {
    let mut path: Option<String> = None;
    let (mut ns, mut batches, mut table) = (1000usize, 200usize, false);
    let mut only: Option<Vec<String>> = None;
    for arg in std::env::args().skip(1) {
        if let Some(x) = arg.strip_prefix("--samples=") {
            ns = x.parse().unwrap_or_else(|_| usage());
        } else if let Some(x) = arg.strip_prefix("--batches=") {
            batches = x.parse().unwrap_or_else(|_| usage());
        } else if let Some(x) = arg.strip_prefix("--only=") {
            only = Some(x.split(',').map(str::to_string).collect());
        } else if arg == "--table" {
            table = true;
        } else if arg.starts_with('-') || path.is_some() {
            usage();
        } else {
            path = Some(arg);
        }
    }
    if ns == 0 || batches == 0 {
        usage();
    }
    let (text, source) = match &path {
        Some(p) => match std::fs::read_to_string(p) {
            Ok(t) => (t, p.clone()),
            Err(e) => {
                eprintln!("timings: cannot read {p}: {e}");
                std::process::exit(1);
            }
        },
        None => (include_str!("../../../models/dual_arm.urdf").to_string(), "models/dual_arm.urdf".to_string()),
    };
    let model: Model = match parse_urdf(&text, RootJoint::Free) {
        Ok(m) => m,
        Err(e) => {
            eprintln!("timings: {source}: {e}");
            std::process::exit(1);
        }
    };
    let nv = model.nv();

    // NS distinct states, seeded (same distributions as the divan benchmarks)
    let mut rng = Rng::new(42);
    let (mut qs, mut vs, mut as_, mut taus) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for _ in 0..ns {
        qs.push(random_configuration(&model, &mut rng));
        vs.push(random_vector(nv, 1.0, &mut rng));
        as_.push(random_vector(nv, 1.0, &mut rng));
        taus.push(random_vector(nv, 10.0, &mut rng));
    }
    let mut data = Data::new(&model);
    let last = model.nb() - 1;

    let profile = if cfg!(debug_assertions) { "debug" } else { "release" };
    if table {
        println!(
            "detumble {}  model {} ({source})  nq={} nv={} nb={}  profile={profile}",
            env!("CARGO_PKG_VERSION"),
            model.name(),
            model.nq(),
            nv,
            model.nb()
        );
        println!(
            "{:<24} {:>9} {:>9} {:>9} | {:>9} {:>9}  (ns/call; NS={ns} samples x {batches} batches)",
            "call", "wall_med", "wall_min", "wall_p90", "cpu_med", "cpu_min"
        );
    } else {
        println!(
            "{{\"model\":\"{}\",\"source\":\"{}\",\"nq\":{},\"nv\":{},\"nb\":{},\"samples\":{ns},\"batches\":{batches},\"profile\":\"{profile}\"}}",
            model.name(),
            source.replace('\\', "\\\\").replace('"', "\\\""),
            model.nq(),
            nv,
            model.nb()
        );
    }

    type Call<'a> = Box<dyn FnMut(&mut Data, usize) -> f64 + 'a>;
    let calls: Vec<(&str, Call)> = vec![
        (
            "forward_kinematics_qv",
            Box::new(|d: &mut Data, i: usize| {
                forward_kinematics(&model, d, &qs[i], Some(&vs[i]), None);
                d.world_from_body[last].trans[0]
            }),
        ),
        ("rnea", Box::new(|d: &mut Data, i: usize| rnea(&model, d, &qs[i], &vs[i], &as_[i], None)[0])),
        ("crba", Box::new(|d: &mut Data, i: usize| crba(&model, d, &qs[i])[(0, 0)])),
        ("crba_upper", Box::new(|d: &mut Data, i: usize| crba_upper(&model, d, &qs[i])[(0, 0)])),
        ("aba", Box::new(|d: &mut Data, i: usize| aba(&model, d, &qs[i], &vs[i], &taus[i], None)[0])),
        (
            "forward_dynamics_crba",
            Box::new(|d: &mut Data, i: usize| {
                forward_dynamics_crba(&model, d, &qs[i], &vs[i], &taus[i], None).expect("M is positive definite")[0]
            }),
        ),
    ];
    for (name, mut f) in calls {
        if only.as_ref().is_some_and(|o| !o.iter().any(|n| n == name)) {
            continue;
        }
        let s = timeit(ns, batches, |i| f(&mut data, i));
        if table {
            let c = |x: Option<f64>| x.map_or_else(|| "n/a".to_string(), |x| format!("{x:.0}"));
            println!(
                "{name:<24} {:>9.0} {:>9.0} {:>9.0} | {:>9} {:>9}",
                s.wall_med,
                s.wall_min,
                s.wall_p90,
                c(s.cpu_med),
                c(s.cpu_min)
            );
        } else {
            println!(
                "{{\"call\":\"{name}\",\"wall_med_ns\":{:.1},\"wall_min_ns\":{:.1},\"wall_p90_ns\":{:.1},\"cpu_med_ns\":{},\"cpu_min_ns\":{}}}",
                s.wall_med,
                s.wall_min,
                s.wall_p90,
                json_num(s.cpu_med),
                json_num(s.cpu_min)
            );
        }
    }

    // sanity: ABA and CRBA + LTDL agree on the first state
    let a1 = aba(&model, &mut data, &qs[0], &vs[0], &taus[0], None).clone();
    let a2 = forward_dynamics_crba(&model, &mut data, &qs[0], &vs[0], &taus[0], None).expect("M is positive definite");
    let err = (&a1 - a2).amax();
    if table {
        println!("check |aba - forward_dynamics_crba|_inf = {err:.3e}");
    } else {
        println!("{{\"check\":\"aba_vs_forward_dynamics_crba_inf\",\"value\":{err:e}}}");
    }
}
