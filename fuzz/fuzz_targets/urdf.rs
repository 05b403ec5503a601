//! URDF text: parsing never panics or overflows; an accepted model runs ABA.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        if let Ok(model) = detumble::model::urdf::parse_urdf(text, detumble::model::urdf::RootJoint::Free) {
            let mut d = detumble::dynamics::Data::new(&model);
            let q = detumble::configuration::neutral(&model);
            let v = vec![0.1; model.nv()];
            let _ = detumble::dynamics::aba(&model, &mut d, &q, &v, &v, None);
        }
    }
});
