//! Divan micro-benchmarks of the dynamics algorithms on the 28-DOF dual-arm tree
//! (`models/dual_arm.urdf` with a free base: 29 coordinates, 28 velocities).
//!
//! As in Pinocchio's benchmark, each call takes the next of `NS` precomputed random states
//! (distinct samples, so no branch predictor or cache sees the same input twice in a row) on
//! one warm, preallocated [`Data`] workspace. One divan sample is `NS` calls, so divan's
//! per-iteration time is the time of one call.
//!
//! Run: `cargo bench -p detumble --bench dynamics` (about 1 s per benchmark).

use detumble::dynamics::{aba, crba, crba_upper, forward_dynamics_crba, forward_kinematics, rnea, Data};
use detumble::model::random::{random_configuration, random_vector, Rng};
use detumble::model::urdf::{parse_urdf, RootJoint};
use detumble::Model;
use divan::Bencher;

/// Distinct random states cycled through (one divan sample = one pass over all of them).
const NS: usize = 64;
/// Samples per benchmark: `SAMPLES * NS` calls, about 0.1 to 1 s of work per benchmark.
const SAMPLES: u32 = 1000;

fn main() {
    divan::main();
}

/// Precomputed inputs: configuration, velocity, acceleration and joint forces per sample.
struct States {
    model: Model,
    q: Vec<Vec<f64>>,
    v: Vec<Vec<f64>>,
    a: Vec<Vec<f64>>,
    tau: Vec<Vec<f64>>,
}

fn states() -> States {
    let model =
        parse_urdf(include_str!("../../../models/dual_arm.urdf"), RootJoint::Free).expect("dual_arm.urdf parses");
    assert_eq!((model.nq(), model.nv()), (29, 28), "the 28-DOF free-base dual-arm tree");
    let mut rng = Rng::new(42);
    let nv = model.nv();
    let (mut q, mut v, mut a, mut tau) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for _ in 0..NS {
        q.push(random_configuration(&model, &mut rng));
        v.push(random_vector(nv, 1.0, &mut rng));
        a.push(random_vector(nv, 1.0, &mut rng));
        tau.push(random_vector(nv, 10.0, &mut rng));
    }
    States { model, q, v, a, tau }
}

/// Benchmarks `f(model, data, sample index)`, cycling through the samples on a warm workspace.
fn run(bencher: Bencher, f: impl Fn(&States, &mut Data, usize) -> f64) {
    let s = states();
    let mut data = Data::new(&s.model);
    // warm the workspace and the caches
    for i in 0..NS {
        divan::black_box(f(&s, &mut data, i));
    }
    let mut i = 0;
    bencher.bench_local(|| {
        i = (i + 1) % NS;
        f(&s, &mut data, divan::black_box(i))
    });
}

#[divan::bench(sample_count = SAMPLES, sample_size = NS as u32)]
fn forward_kinematics_qv(bencher: Bencher) {
    run(bencher, |s, d, i| {
        forward_kinematics(&s.model, d, &s.q[i], Some(&s.v[i]), None);
        d.world_from_body[s.model.nb() - 1].trans[0]
    });
}

#[divan::bench(sample_count = SAMPLES, sample_size = NS as u32)]
fn rnea_qva(bencher: Bencher) {
    run(bencher, |s, d, i| rnea(&s.model, d, &s.q[i], &s.v[i], &s.a[i], None)[0]);
}

#[divan::bench(sample_count = SAMPLES, sample_size = NS as u32)]
fn crba_q(bencher: Bencher) {
    run(bencher, |s, d, i| crba(&s.model, d, &s.q[i])[(0, 0)]);
}

/// The upper triangle only (Pinocchio's `crba` contract).
#[divan::bench(sample_count = SAMPLES, sample_size = NS as u32)]
fn crba_upper_q(bencher: Bencher) {
    run(bencher, |s, d, i| crba_upper(&s.model, d, &s.q[i])[(0, 0)]);
}

#[divan::bench(sample_count = SAMPLES, sample_size = NS as u32)]
fn aba_qvtau(bencher: Bencher) {
    run(bencher, |s, d, i| aba(&s.model, d, &s.q[i], &s.v[i], &s.tau[i], None)[0]);
}

/// CRBA + RNEA(q, v, 0) + sparse `L^T D L` factorization and solve.
#[divan::bench(sample_count = SAMPLES, sample_size = NS as u32)]
fn forward_dynamics_crba_qvtau(bencher: Bencher) {
    run(bencher, |s, d, i| {
        forward_dynamics_crba(&s.model, d, &s.q[i], &s.v[i], &s.tau[i], None).expect("M is positive definite")[0]
    });
}
