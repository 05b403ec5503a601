//! The dynamics kernels' results on seeded random states, as raw bytes, for checking that a
//! change to a kernel leaves its results bit for bit as they were: build and run it before and
//! after, then `cmp` the two files.
//!
//! ```text
//! cargo run --release -p detumble --example dynamics_dump -- [URDF] OUT [--states=300]
//! ```
//!
//! For each state (seed 42, free base): the upper triangle of `M` from `crba_upper` (the whole
//! `nv x nv` matrix as left), RNEA, ABA, the CRBA + LTDL accelerations and the factor's upper
//! triangle, each `f64` little-endian. Default URDF: `models/dual_arm.urdf`.

use detumble::dynamics::{aba, crba_upper, forward_dynamics_crba, rnea, Data};
use detumble::model::random::{random_configuration, random_vector, Rng};
use detumble::model::urdf::{parse_urdf, RootJoint};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let (mut paths, mut states) = (Vec::new(), 300usize);
    for arg in std::env::args().skip(1) {
        match arg.strip_prefix("--states=") {
            Some(n) => states = n.parse()?,
            None => paths.push(arg),
        }
    }
    let (urdf, out) = match paths.as_slice() {
        [out] => ("models/dual_arm.urdf".to_string(), out.clone()),
        [urdf, out] => (urdf.clone(), out.clone()),
        _ => return Err("usage: dynamics_dump [URDF] OUT [--states=N]".into()),
    };
    let model = parse_urdf(&std::fs::read_to_string(&urdf)?, RootJoint::Free)?;
    let (mut data, mut rng, nv) = (Data::new(&model), Rng::new(42), model.nv());
    let mut bytes = Vec::new();
    let mut put = |xs: &mut dyn Iterator<Item = f64>| xs.for_each(|x| bytes.extend_from_slice(&x.to_le_bytes()));
    for _ in 0..states {
        let q = random_configuration(&model, &mut rng);
        let (v, a, tau) =
            (random_vector(nv, 1.0, &mut rng), random_vector(nv, 1.0, &mut rng), random_vector(nv, 10.0, &mut rng));
        put(&mut crba_upper(&model, &mut data, &q).iter().copied());
        put(&mut rnea(&model, &mut data, &q, &v, &a, None).iter().copied());
        put(&mut aba(&model, &mut data, &q, &v, &tau, None).iter().copied());
        put(&mut forward_dynamics_crba(&model, &mut data, &q, &v, &tau, None)?.iter().copied());
        put(&mut (0..nv).flat_map(|k| (0..=k).map(move |j| (j, k))).map(|jk| data.chol[jk]));
    }
    std::fs::write(&out, &bytes)?;
    println!("{} states, {} bytes -> {out}", states, bytes.len());
    Ok(())
}
