//! divan benchmark of one plant step of the detumbling simulation (paper robot, six tip
//! contacts active, controllers evaluated continuously, default linearly implicit step):
//! `cargo bench -p detumble --bench simulation`. A 900 s run is 900,000 such steps.

use detumble::sim::{ControllerKind, Scenario, Simulation};

fn main() {
    divan::main();
}

fn warmed(kind: ControllerKind) -> Simulation {
    let mut sc = Scenario::default();
    sc.control.kind = kind;
    sc.duration = 60.0;
    sc.effector.schedule = [0.0, 2.0];
    let mut sim = Simulation::new(sc).expect("default scenario");
    // run into steady contact
    for _ in 0..8000 {
        sim.step().expect("stable");
    }
    sim
}

#[divan::bench(sample_count = 200, sample_size = 50)]
fn step_smc(b: divan::Bencher) {
    let mut sim = warmed(ControllerKind::Smc);
    b.bench_local(|| sim.step().expect("stable"));
}

#[divan::bench(sample_count = 200, sample_size = 50)]
fn step_ppasmc(b: divan::Bencher) {
    let mut sim = warmed(ControllerKind::Ppasmc);
    b.bench_local(|| sim.step().expect("stable"));
}
