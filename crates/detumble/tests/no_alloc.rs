//! The dynamics algorithms do not allocate once a `Data` workspace exists (the library's
//! stated contract: "no algorithm allocates afterwards").
//!
//! A counting `#[global_allocator]` wraps the system allocator. Counting is switched on per
//! thread (a `const`-initialized thread-local flag, which itself never allocates), so the test
//! harness's own threads cannot pollute the count; the file still holds a single `#[test]` so
//! that nothing else runs in this binary. Every algorithm is called once to warm up, then
//! again with counting on, on the dual arm with the paper's effector couplings (three finger
//! hinges per hand following the slider through `atan(R0 / x)`), with external forces.
//!
//! The bound is exact: zero allocations (and zero reallocations) per call. There is no
//! tolerance to justify; an allocation anywhere in these paths is a regression.

mod common;

use detumble::configuration::{configuration_rate, difference, integrate, normalize};
use detumble::dynamics::{
    aba, body_jacobian, center_of_mass, crba, forward_dynamics_crba, forward_kinematics, kinetic_energy, momentum,
    point_jacobian, reduced_dynamics, reduced_forward_dynamics, rnea, Data, Frame,
};
use detumble::math::{Force, Vec3};
use detumble::model::random::{random_configuration, random_vector, Rng};
use detumble::model::CouplingFn;
use detumble::Model;
use nalgebra::DMatrix;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
}

fn note() {
    // `try_with`: the flag may be gone while the thread is being torn down
    if COUNTING.try_with(|c| c.get()).unwrap_or(false) {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
    }
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note();
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note();
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Number of allocations made by `f` on this thread.
fn allocations<R>(f: impl FnOnce() -> R) -> (usize, R) {
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    COUNTING.with(|c| c.set(true));
    let r = f();
    COUNTING.with(|c| c.set(false));
    (ALLOCATIONS.load(Ordering::SeqCst) - before, r)
}

/// A named call under test; it returns one value of its result so that it cannot be elided.
type Call<'a> = (&'static str, Box<dyn FnMut(&mut Data) -> f64 + 'a>);

/// The dual arm with each hand's three finger hinges coupled to its slider.
fn coupled_dual_arm() -> Model {
    let mut b = common::dual_arm().to_builder();
    for side in ["L", "R"] {
        for f in 0..3 {
            b.couple(
                format!("{side}_f{f}"),
                format!("{side}_slide"),
                CouplingFn::Atan { r0: 0.2, multiplier: 1.0, offset: 0.0 },
            );
        }
    }
    b.build().expect("coupled dual arm")
}

#[test]
fn algorithms_do_not_allocate_after_warm_up() {
    // the counter works (otherwise a zero below would prove nothing)
    let (n, v) = allocations(|| vec![1.0f64; 10]);
    assert!(n >= 1, "the counting allocator sees a Vec allocation");
    drop(v);

    let model = coupled_dual_arm();
    let red = model.reduction();
    assert_eq!(red.nv(), model.nv() - 6);
    let (nq, nv) = (model.nq(), model.nv());
    let mut rng = Rng::new(1);
    let q = random_configuration(&model, &mut rng);
    let v = random_vector(nv, 1.0, &mut rng);
    let a = random_vector(nv, 1.0, &mut rng);
    let tau = random_vector(nv, 1.0, &mut rng);
    let mut fext = vec![Force::ZERO; model.nb()];
    fext[model.nb() - 1] = Force::new(Vec3::new(0.1, 0.2, 0.3), Vec3::new(1.0, -2.0, 0.5));
    let mut q_r = vec![0.0; red.nq()];
    red.reduce_q(&q, &mut q_r);
    let v_r = random_vector(red.nv(), 1.0, &mut rng);
    let tau_r = random_vector(red.nv(), 1.0, &mut rng);
    let (mut jac, mut jac_l) = (DMatrix::zeros(6, nv), DMatrix::zeros(6, nv));
    let mut jac_p = DMatrix::zeros(3, nv);
    let (mut q_out, mut qdot, mut dv) = (vec![0.0; nq], vec![0.0; nq], vec![0.0; nv]);
    let (mut q_tree, mut v_tree, mut a_tree) = (vec![0.0; nq], vec![0.0; nv], vec![0.0; nv]);
    let mut data = Data::new(&model);
    let body = model.body_index("L_finger1").unwrap();
    let point = Vec3::new(0.3, 0.0, 0.0);

    let mut calls: Vec<Call<'_>> = vec![
        (
            "forward_kinematics(q)",
            Box::new(|d| {
                forward_kinematics(&model, d, &q, None, None);
                d.world_from_body[1].trans.x
            }),
        ),
        (
            "forward_kinematics(q, v, a)",
            Box::new(|d| {
                forward_kinematics(&model, d, &q, Some(&v), Some(&a));
                d.a[3].lin.x
            }),
        ),
        ("rnea", Box::new(|d| rnea(&model, d, &q, &v, &a, None)[0])),
        ("rnea with f_ext", Box::new(|d| rnea(&model, d, &q, &v, &a, Some(&fext))[0])),
        ("crba", Box::new(|d| crba(&model, d, &q)[(0, 0)])),
        ("aba", Box::new(|d| aba(&model, d, &q, &v, &tau, None)[0])),
        ("aba with f_ext", Box::new(|d| aba(&model, d, &q, &v, &tau, Some(&fext))[0])),
        (
            "forward_dynamics_crba",
            Box::new(|d| forward_dynamics_crba(&model, d, &q, &v, &tau, Some(&fext)).unwrap()[0]),
        ),
        (
            "reduced_dynamics",
            Box::new(|d| {
                reduced_dynamics(&model, d, &q_r, &v_r, Some(&fext));
                d.bias_r[0]
            }),
        ),
        (
            "reduced_forward_dynamics",
            Box::new(|d| reduced_forward_dynamics(&model, d, &q_r, &v_r, &tau_r, Some(&fext)).unwrap()[0]),
        ),
        (
            "momentum",
            Box::new(|d| {
                forward_kinematics(&model, d, &q, Some(&v), None);
                momentum(&model, d).lin.x + center_of_mass(&model, d).x + kinetic_energy(&model, d)
            }),
        ),
        (
            "body_jacobian (world)",
            Box::new(|d| {
                body_jacobian(&model, d, body, Frame::World, &mut jac);
                jac[(0, 0)]
            }),
        ),
        (
            "body_jacobian (local)",
            Box::new(|d| {
                body_jacobian(&model, d, body, Frame::Local, &mut jac_l);
                jac_l[(0, 0)]
            }),
        ),
        (
            "point_jacobian",
            Box::new(|d| {
                point_jacobian(&model, d, body, &point, &mut jac_p);
                jac_p[(0, 0)]
            }),
        ),
        (
            "configuration maps",
            Box::new(|_| {
                integrate(&model, &q, &v, 0.01, &mut q_out);
                difference(&model, &q, &q_out, &mut dv);
                configuration_rate(&model, &q, &v, &mut qdot);
                normalize(&model, &mut q_out);
                q_out[3] + dv[0] + qdot[3]
            }),
        ),
        (
            "reduction maps",
            Box::new(|_| {
                red.expand_q(&q_r, &mut q_tree);
                red.expand_v(&q_r, &v_r, &mut v_tree);
                red.expand_a(&q_r, &v_r, &tau_r, &mut a_tree);
                q_tree[0] + v_tree[0] + a_tree[0]
            }),
        ),
    ];

    // warm-up (also checks that every call produces a finite result); its allocations are
    // allowed by the contract and only reported
    for (name, f) in calls.iter_mut() {
        let (n, x) = allocations(|| f(&mut data));
        assert!(x.is_finite(), "{name}: non-finite result");
        if n != 0 {
            println!("{name}: {n} allocations in the warm-up call");
        }
    }
    let mut failures = Vec::new();
    for (name, f) in calls.iter_mut() {
        let (n, x) = allocations(|| f(&mut data));
        assert!(x.is_finite());
        println!("{name}: {n} allocations");
        if n != 0 {
            failures.push(format!("{name}: {n} allocations"));
        }
    }
    assert!(failures.is_empty(), "allocations after warm-up:\n{}", failures.join("\n"));
}
