//! The report's replay recorder and page: frames at the replay rate holding exactly the state
//! the time series records at the same instants (f32 precision), poses consistent with the
//! model and the target's rate, and a page that carries them losslessly and fetches nothing.
//!
//! One short run (4 s, the drive schedule moved to [0, 2] s so the tips touch from about
//! 1.3 s) is shared by the tests. Tolerances: values pass through `f32` (relative 6e-8); the
//! positions are within 10 m, so 1e-5 m and 1e-5 rad are a few f32 ulps with margin.

use detumble::report::{self, base64, decimate, Page};
use detumble::sim::record::Recorder;
use detumble::sim::replay::{HAND_LEN, POSE_LEN, TIP_LEN};
use detumble::sim::{Scenario, Simulation};
use std::sync::OnceLock;

const RATE: f64 = 20.0;

struct Run {
    rec: Recorder,
    shoulder: [[f64; 3]; 2],
    r0: f64,
}

fn run() -> &'static Run {
    static RUN: OnceLock<Run> = OnceLock::new();
    RUN.get_or_init(|| {
        let mut sc = Scenario { duration: 4.0, ..Default::default() };
        sc.effector.schedule = [0.0, 2.0];
        let mut sim = Simulation::new(sc).unwrap();
        let mut rec = Recorder::new(&sim).with_replay(&sim, RATE);
        sim.run(&mut rec, |_| {}).unwrap();
        let b = sim.robot().model.bodies();
        let shoulder = std::array::from_fn(|a| {
            let t = b[sim.robot().arms[a].joint_bodies[0]].placement.trans;
            [t.x, t.y, t.z]
        });
        Run { rec, shoulder, r0: sim.robot().effector.r0 }
    })
}

/// `q = [x y z w]` applied to `v`.
fn rotate(q: &[f64], v: [f64; 3]) -> [f64; 3] {
    let (x, y, z, w) = (q[0], q[1], q[2], q[3]);
    let c = [y * v[2] - z * v[1], z * v[0] - x * v[2], x * v[1] - y * v[0]];
    let d = [y * c[2] - z * c[1], z * c[0] - x * c[2], x * c[1] - y * c[0]];
    [v[0] + 2.0 * (w * c[0] + d[0]), v[1] + 2.0 * (w * c[1] + d[1]), v[2] + 2.0 * (w * c[2] + d[2])]
}

fn f(fr: &[f32], k: usize) -> f64 {
    fr[k] as f64
}

#[test]
fn frames_hold_the_recorded_state_at_the_replay_rate() {
    let r = run();
    let rp = r.rec.replay.as_ref().unwrap();
    let l = &rp.layout;
    assert_eq!(l.frame_len, l.tips + TIP_LEN * rp.scene.tips);
    assert_eq!(l.tips, l.hands + HAND_LEN * rp.scene.hands.len());
    assert_eq!(l.hands, l.bodies + POSE_LEN * rp.scene.bodies.len());
    assert_eq!(rp.data.len(), rp.len() * l.frame_len);
    // records at 0, 0.01, ... 3.99 s: frames at every 1/20 s of them
    let t = r.rec.column("t").unwrap();
    let expected = t.iter().filter(|x| ((**x * RATE) - (**x * RATE).round()).abs() < 1e-6).count();
    assert_eq!(rp.len(), expected);
    let col = |name: &str| r.rec.column(name).unwrap();
    let mut contact_frames = 0;
    for k in 0..rp.len() {
        let fr = rp.frame(k);
        let tk = f(fr, l.t);
        assert!((tk - k as f64 / RATE).abs() < 1e-5, "frame {k} at t = {tk}");
        // the record of the same instant
        let i = t.iter().position(|x| (x - tk).abs() < 1e-5).expect("a record at each frame");
        for (a, ax) in ["x", "y", "z"].iter().enumerate() {
            let w = col(&format!("omega_{ax}"))[i].to_radians();
            assert!((f(fr, l.omega + a) - w).abs() < 1e-5, "omega_{ax} at {tk}");
            let p = col(&format!("target_{ax}"))[i];
            assert!((f(fr, l.target + a) - p).abs() < 1e-5, "target_{ax} at {tk}");
            let b = col(&format!("base_{ax}"))[i];
            assert!((f(fr, l.bodies + a) - b).abs() < 1e-5, "base_{ax} at {tk}");
        }
        for (h, hand) in rp.scene.hands.iter().enumerate() {
            let o = l.hands + HAND_LEN * h;
            let xc = col(&format!("arm{}_xc", h + 1))[i];
            assert!((f(fr, o) - xc).abs() < 1e-6, "arm{} x_c at {tk}", h + 1);
            // the recorded hinge angles obey the drive coupling theta = atan(R0 / x_c)
            for p in 0..hand.fingers.len() {
                assert!(
                    (f(fr, o + 1 + p) - r.r0.atan2(xc)).abs() < 1e-5,
                    "hand {h} finger {p} at {tk}: {} against atan(R0 / x_c) = {} (x_c {} in the frame, {xc} recorded)",
                    f(fr, o + 1 + p),
                    r.r0.atan2(xc),
                    f(fr, o)
                );
            }
        }
        for tip in 0..rp.scene.tips {
            let o = l.tips + TIP_LEN * tip;
            let fnr = col(&format!("tip{}_Fn", tip + 1))[i];
            assert!((f(fr, o + 3) - fnr).abs() <= 1e-5 * fnr.abs().max(1.0), "tip {tip} F_n at {tk}");
            let m = f(fr, o).hypot(f(fr, o + 1)).hypot(f(fr, o + 2));
            assert!(m + 1e-6 >= f(fr, o + 3), "tip {tip}: |F| {m} below its normal part at {tk}");
            contact_frames += usize::from(fnr > 0.0);
        }
    }
    assert!(contact_frames > 10, "the run must exercise the tip forces ({contact_frames} tip-frames in contact)");
}

#[test]
fn poses_agree_with_the_model_and_the_target_rate() {
    let r = run();
    let rp = r.rec.replay.as_ref().unwrap();
    let l = &rp.layout;
    let pose = |fr: &[f32], off: usize| -> ([f64; 3], [f64; 4]) {
        ([f(fr, off), f(fr, off + 1), f(fr, off + 2)], [f(fr, off + 3), f(fr, off + 4), f(fr, off + 5), f(fr, off + 6)])
    };
    let links: Vec<usize> =
        rp.scene.bodies.iter().enumerate().filter(|(_, b)| b.kind == "link").map(|(k, _)| k).collect();
    assert_eq!(links.len(), 8, "four links per arm");
    for k in 0..rp.len() {
        let fr = rp.frame(k);
        let (pb, qb) = pose(fr, l.bodies);
        for off in [l.target, l.bodies] {
            let q = pose(fr, off).1;
            let n = q.iter().map(|x| x * x).sum::<f64>().sqrt();
            assert!((n - 1.0).abs() < 1e-6, "unit quaternion, frame {k}");
        }
        // each arm's first link sits at its shoulder on the base: p_link1 = p_base + R_base s
        for (arm, &b) in [links[0], links[4]].iter().enumerate() {
            let (p1, _) = pose(fr, l.bodies + POSE_LEN * b);
            let s = rotate(&qb, r.shoulder[arm]);
            for a in 0..3 {
                assert!((p1[a] - pb[a] - s[a]).abs() < 1e-5, "arm {arm} shoulder, frame {k}");
            }
        }
    }
    // attitude change over one frame period = |omega| dt: the quaternions carry the target's
    // rotation (omega changes by under 1 % over 50 ms here, second-order error below 1e-3)
    for k in 0..rp.len() - 1 {
        let (a, b) = (rp.frame(k), rp.frame(k + 1));
        let (qa, qb) = (pose(a, l.target).1, pose(b, l.target).1);
        let dot = qa.iter().zip(&qb).map(|(x, y)| x * y).sum::<f64>().abs().min(1.0);
        let angle = 2.0 * dot.acos();
        let w = |fr: &[f32]| f(fr, l.omega).hypot(f(fr, l.omega + 1)).hypot(f(fr, l.omega + 2));
        let want = 0.5 * (w(a) + w(b)) * (f(b, l.t) - f(a, l.t));
        assert!((angle - want).abs() < 0.01 * want, "frame {k}: turned {angle} rad, |omega| dt = {want} rad");
    }
}

/// Standard base64 decoding, for checking the page.
fn unbase64(s: &str) -> Vec<u8> {
    let val = |c: u8| match c {
        b'A'..=b'Z' => c - b'A',
        b'a'..=b'z' => c - b'a' + 26,
        b'0'..=b'9' => c - b'0' + 52,
        b'+' => 62,
        b'/' => 63,
        _ => panic!("bad base64 byte {c}"),
    };
    let mut out = Vec::new();
    for chunk in s.as_bytes().chunks(4) {
        let pad = chunk.iter().filter(|&&c| c == b'=').count();
        let n = chunk.iter().take(4 - pad).enumerate().fold(0u32, |n, (i, &c)| n | (u32::from(val(c)) << (18 - 6 * i)));
        out.extend_from_slice(&n.to_be_bytes()[1..4 - pad]);
    }
    out
}

#[test]
fn base64_round_trips() {
    // RFC 4648 section 10 test vectors
    for (plain, enc) in
        [("", ""), ("f", "Zg=="), ("fo", "Zm8="), ("foo", "Zm9v"), ("foob", "Zm9vYg=="), ("foobar", "Zm9vYmFy")]
    {
        assert_eq!(base64(plain.as_bytes()), enc);
    }
    let bytes: Vec<u8> = (0..=255u8).cycle().take(1000).collect();
    assert_eq!(unbase64(&base64(&bytes)), bytes);
}

#[test]
fn decimation_keeps_extremes_and_bounds_the_length() {
    let x: Vec<f64> = (0..100_000).map(|k| k as f64 * 0.01).collect();
    let y: Vec<f64> = x.iter().map(|t| (t * 3.0).sin() + if (t - 512.34).abs() < 0.005 { 5.0 } else { 0.0 }).collect();
    let (xd, yd) = decimate(&x, &y, 3000);
    assert!(xd.len() <= 3000 && xd.len() == yd.len());
    assert!(xd.windows(2).all(|w| w[0] <= w[1]), "time order kept");
    let ymax = yd.iter().cloned().fold(f32::MIN, f32::max);
    assert!((ymax as f64 - y.iter().cloned().fold(f64::MIN, f64::max)).abs() < 1e-6, "a one-sample spike survives");
    // short series are kept whole
    let (xs, _) = decimate(&x[..10], &y[..10], 3000);
    assert_eq!(xs.len(), 10);
}

fn script<'a>(html: &'a str, id: &str) -> &'a str {
    let open = format!("id=\"{id}\">");
    let start = html.find(&open).unwrap_or_else(|| panic!("no element {id}")) + open.len();
    &html[start..start + html[start..].find("</script>").unwrap()]
}

#[test]
fn the_page_carries_the_frames_losslessly_and_fetches_nothing() {
    let r = run();
    let rp = r.rec.replay.as_ref().unwrap();
    let figures = report::run_figures(&r.rec);
    let page = Page {
        title: "test <&>".into(),
        subtitle: String::new(),
        replays: vec![("run".into(), rp)],
        tables: vec![],
        figures: figures.clone(),
        max_replay_bytes: report::MAX_REPLAY_BYTES,
    };
    let html = page.render();
    assert!(html.contains("<title>test &lt;&amp;&gt;</title>"));
    let meta: serde_json::Value = serde_json::from_str(&script(&html, "detumble-meta").replace("<\\/", "</")).unwrap();
    assert_eq!(meta["runs"][0]["frames"], rp.len());
    assert_eq!(meta["figures"].as_array().unwrap().len(), figures.len());
    let bytes = unbase64(script(&html, "detumble-frames-0").trim());
    let floats: Vec<f32> = bytes.chunks(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect();
    assert!(floats.iter().zip(&rp.data).all(|(a, b)| a.to_bits() == b.to_bits()) && floats.len() == rp.data.len());
    // nothing to load: no src/href, no URL but XML namespace names, a CSP that forbids fetching
    assert!(!html.contains(" src=") && !html.contains(" href="));
    for (k, _) in html.match_indices("http") {
        let rest = &html[k..(k + 40).min(html.len())];
        assert!(
            !rest.starts_with("https://") && (!rest.starts_with("http://") || rest.starts_with("http://www.w3.org/"))
        );
    }
    assert!(html.contains("default-src 'none'"));
    // over its budget a page keeps every k-th frame
    let small = Page { max_replay_bytes: rp.data.len() * 4 / 3 + 1, ..page };
    let meta: serde_json::Value =
        serde_json::from_str(&script(&small.render(), "detumble-meta").replace("<\\/", "</")).unwrap();
    assert_eq!(meta["runs"][0]["stride"], 3);
    assert_eq!(meta["runs"][0]["frames"], rp.len().div_ceil(3));
}

/// The paper's report and figures read only [`report::PAPER_FIGURE_CHANNELS`]: records cut
/// down to those (`Recorder::retain_channels`, what `detumble paper` does once a run's own files
/// are written) give the same figures, series for series and bit for bit, with no series empty;
/// the cut records are final (a push adds nothing) and free the other channels.
#[test]
fn paper_figures_need_only_their_channels() {
    let full = &run().rec;
    let mut cut = Recorder::new(&Simulation::new(Scenario { duration: 4.0, ..Default::default() }).unwrap());
    cut.columns.clone_from(&full.columns);
    cut.retain_channels(|name| report::PAPER_FIGURE_CHANNELS.contains(&name));
    assert_eq!(cut.channels.len(), report::PAPER_FIGURE_CHANNELS.len() + 1, "t and the listed channels");
    assert_eq!(cut.columns.len(), cut.channels.len());
    for c in &cut.channels {
        assert_eq!(cut.column(&c.name).unwrap(), full.column(&c.name).unwrap(), "{}", c.name);
    }
    let a = report::paper_figures(full, full, full, full);
    let b = report::paper_figures(&cut, &cut, &cut, &cut);
    let (ra, rb) = (&report::run_figures(full)[0], &report::run_figures(&cut)[0]);
    assert_eq!(a.len(), b.len());
    for (fa, fb) in a.iter().chain([ra]).zip(b.iter().chain([rb])) {
        assert_eq!(fa.series.len(), fb.series.len(), "{}", fa.title);
        for (sa, sb) in fa.series.iter().zip(&fb.series) {
            assert!(!sb.x.is_empty() && sb.x.len() == sb.y.len(), "{}: {} is empty", fa.title, sb.label);
            assert_eq!((&sa.x, &sa.y), (&sb.x, &sb.y), "{}: {}", fa.title, sa.label);
        }
    }
    let n = cut.len();
    let mut sim = Simulation::new(Scenario { duration: 0.1, ..Default::default() }).unwrap();
    sim.run(&mut cut, |_| {}).unwrap();
    assert_eq!(cut.len(), n, "a push after retain_channels adds nothing");
}
