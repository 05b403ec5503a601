//! divan benchmark of one plant step of the detumbling simulation (paper robot, six tip
//! contacts active, controllers evaluated continuously): the default BDF3 step of 5 ms and the
//! BDF2 step of 1 ms (one closed-loop evaluation each), and the ROS2 step (two; used at the
//! start and after contact events): `cargo bench -p detumble --bench simulation`. A 900 s run
//! is 180,000 steps at the default 5 ms; one in two also evaluates the loop at the state for
//! the record (100 Hz).

use detumble::sim::{ControllerKind, IntegratorKind, Scenario, Simulation};

fn main() {
    divan::main();
}

fn warmed(kind: ControllerKind, integrator: IntegratorKind) -> Simulation {
    let mut sc = Scenario::default();
    sc.control.law = detumble::control::ControlLaw::default_for(kind);
    sc.integrator = integrator;
    sc.dt = integrator.default_dt(sc.control.dt);
    sc.duration = 60.0;
    sc.effector.schedule = [0.0, 2.0];
    let sc_dt = sc.dt;
    let mut sim = Simulation::new(sc).expect("default scenario");
    // run into steady contact (8 s)
    for _ in 0..(8.0 / sc_dt).round() as usize {
        sim.step().expect("stable");
    }
    sim
}

#[divan::bench(sample_count = 200, sample_size = 50)]
fn step_smc(b: divan::Bencher) {
    let mut sim = warmed(ControllerKind::Smc, IntegratorKind::Bdf3);
    b.bench_local(|| sim.step().expect("stable"));
}

#[divan::bench(sample_count = 200, sample_size = 50)]
fn step_ppasmc(b: divan::Bencher) {
    let mut sim = warmed(ControllerKind::Ppasmc, IntegratorKind::Bdf3);
    b.bench_local(|| sim.step().expect("stable"));
}

#[divan::bench(sample_count = 200, sample_size = 50)]
fn step_ppasmc_bdf2(b: divan::Bencher) {
    let mut sim = warmed(ControllerKind::Ppasmc, IntegratorKind::Bdf2);
    b.bench_local(|| sim.step().expect("stable"));
}

#[divan::bench(sample_count = 200, sample_size = 50)]
fn step_ppasmc_rosenbrock2(b: divan::Bencher) {
    let mut sim = warmed(ControllerKind::Ppasmc, IntegratorKind::Rosenbrock2);
    b.bench_local(|| sim.step().expect("stable"));
}
