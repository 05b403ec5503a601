//! Poses recorded for the report's 3-D replay: at a fixed rate (default 20 Hz) the world pose
//! of the servicer base, every arm link and palm and of the target, each hand's drive position
//! and finger hinge angles, and each tip's contact force, as `f32` in one preallocated buffer
//! (no allocation while the run goes). The page draws exactly these poses; it simulates nothing.

use super::Simulation;
use crate::math::Transform;
use crate::math::{Mat3, Vec3};
use serde::Serialize;

/// Floats per recorded pose: position `[x y z]` \[m\] and quaternion `[qx qy qz qw]`, world.
pub const POSE_LEN: usize = 7;
/// Floats per hand: drive position `x_c` \[m\] and the three finger hinge angles \[rad\].
pub const HAND_LEN: usize = 4;
/// Floats per tip: contact force on the target, world `[Fx Fy Fz]` \[N\], and the normal force
/// magnitude `F_n` \[N\].
pub const TIP_LEN: usize = 4;

/// A body drawn by the page from its recorded world pose.
#[derive(Clone, Debug, Serialize)]
pub struct SceneBody {
    /// Body name in the robot model.
    pub name: String,
    /// `base`, `link` or `palm`.
    pub kind: &'static str,
    /// Origins of its children's joint frames in this body's frame \[m\]: the page draws a strut
    /// from the body origin to each.
    pub segments: Vec<[f64; 3]>,
}

/// A finger on a palm: its joint placement in the palm frame and its hinge axis.
#[derive(Clone, Debug, Serialize)]
pub struct SceneFinger {
    /// Hinge origin in the palm frame \[m\].
    pub position: [f64; 3],
    /// Hinge frame orientation in the palm frame, quaternion `[qx qy qz qw]`.
    pub quaternion: [f64; 4],
    /// Hinge axis in the hinge frame (unit).
    pub axis: [f64; 3],
    /// Tip-sphere centre in the finger frame \[m\].
    pub tip: [f64; 3],
}

/// One deformable effector.
#[derive(Clone, Debug, Serialize)]
pub struct SceneHand {
    /// Index of its palm in [`Scene::bodies`].
    pub palm: usize,
    /// The three fingers.
    pub fingers: Vec<SceneFinger>,
    /// Drive wheel radius `R0` \[m\].
    pub r0: f64,
    /// Finger length, hinge to tip centre \[m\].
    pub finger_length: f64,
    /// Tip sphere radius \[m\].
    pub tip_radius: f64,
}

/// The target's shapes, in its body frame.
#[derive(Clone, Debug, Serialize)]
pub struct SceneTarget {
    /// Half extents of the main box \[m\].
    pub half: [f64; 3],
    /// Solar panels as `(centre, half extents)` \[m\].
    pub panels: Vec<([f64; 3], [f64; 3])>,
    /// The marked corner `(+x, +y, +z)` of the main box \[m\] (drawn as a magenta sphere, always
    /// visible, so that the attitude can be read off a picture).
    pub marker: [f64; 3],
    /// Outward normals of the contact faces (the faces the tips press on).
    pub contact_faces: Vec<[f64; 3]>,
}

/// Static description of what the page draws.
#[derive(Clone, Debug, Serialize)]
pub struct Scene {
    /// Servicer base box edge lengths, body frame \[m\].
    pub base_size: [f64; 3],
    /// Recorded bodies, in frame order.
    pub bodies: Vec<SceneBody>,
    /// The two effectors, in frame order.
    pub hands: Vec<SceneHand>,
    /// The target.
    pub target: SceneTarget,
    /// Number of finger tips (frame order: hand 1's three, then hand 2's).
    pub tips: usize,
}

/// Offsets of the fields in one frame (floats).
#[derive(Clone, Debug, Serialize)]
pub struct Layout {
    /// Floats per frame.
    pub frame_len: usize,
    /// Simulated time \[s\].
    pub t: usize,
    /// Target angular velocity, world [rad/s] (3 floats).
    pub omega: usize,
    /// Target pose (7 floats, see [`POSE_LEN`]).
    pub target: usize,
    /// First body pose (7 floats per body of [`Scene::bodies`]).
    pub bodies: usize,
    /// First hand (4 floats per hand, see [`HAND_LEN`]).
    pub hands: usize,
    /// First tip (4 floats per tip, see [`TIP_LEN`]).
    pub tips: usize,
}

/// The replay recorder: fill it with [`Replay::push`] at the run's record instants (the
/// [`super::record::Recorder`] does it when built `with_replay`).
#[derive(Clone, Debug)]
pub struct Replay {
    /// Recording rate \[Hz\].
    pub rate: f64,
    /// What is drawn.
    pub scene: Scene,
    /// Where each quantity sits in a frame.
    pub layout: Layout,
    /// The frames, `layout.frame_len` floats each.
    pub data: Vec<f32>,
    body_index: Vec<usize>,
    hands: Vec<HandBodies>,
    hand_coord: Vec<usize>,
    /// frames stored
    frames: usize,
    /// index (in periods) of the next frame due
    due: usize,
}

/// Robot bodies of one hand: the palm, each finger as (index into `placements`, body), the
/// fingers' joint placement rotations on the palm and their hinge axes.
#[derive(Clone, Debug)]
struct HandBodies {
    palm: usize,
    fingers: [(usize, usize); 3],
    placements: [Mat3; 3],
    axes: [Vec3; 3],
}

fn quat_xyzw(t: &Transform) -> [f64; 4] {
    let q = crate::math::so3::matrix_to_quat(&t.rot);
    [q[1], q[2], q[3], q[0]]
}

fn arr(v: &Vec3) -> [f64; 3] {
    [v.x, v.y, v.z]
}

impl Replay {
    /// A replay of `sim` at `rate` \[Hz\], preallocated for the scenario's whole duration.
    pub fn new(sim: &Simulation, rate: f64) -> Self {
        let rate = if rate.is_finite() && rate > 0.0 { rate } else { 20.0 };
        let model = &sim.robot().model;
        let bodies = model.bodies();
        let children = |i: usize| -> Vec<[f64; 3]> {
            bodies
                .iter()
                .filter(|b| b.parent == Some(i) && b.placement.trans.norm() > 1e-9)
                .map(|b| arr(&b.placement.trans))
                .collect()
        };
        let mut scene_bodies = vec![SceneBody { name: bodies[0].name.clone(), kind: "base", segments: children(0) }];
        let mut body_index = vec![0];
        let mut hands = Vec::new();
        let mut hand_bodies = Vec::new();
        let mut hand_coord = Vec::new();
        let eff = &sim.robot().effector;
        for arm in &sim.robot().arms {
            for &b in &arm.joint_bodies[..4] {
                scene_bodies.push(SceneBody { name: bodies[b].name.clone(), kind: "link", segments: children(b) });
                body_index.push(b);
            }
            scene_bodies.push(SceneBody { name: bodies[arm.palm].name.clone(), kind: "palm", segments: vec![] });
            body_index.push(arm.palm);
            let fingers = arm
                .fingers
                .iter()
                .map(|&f| {
                    let axis = match bodies[f].joint {
                        crate::model::Joint::Revolute { axis } => arr(&axis),
                        _ => [0.0, 0.0, 1.0],
                    };
                    let tip = sim.contact().tips.iter().find(|t| t.body == f).map(|t| arr(&t.center_body)).unwrap_or([
                        eff.finger_length,
                        0.0,
                        0.0,
                    ]);
                    SceneFinger {
                        position: arr(&bodies[f].placement.trans),
                        quaternion: quat_xyzw(&bodies[f].placement),
                        axis,
                        tip,
                    }
                })
                .collect();
            hands.push(SceneHand {
                palm: scene_bodies.len() - 1,
                fingers,
                r0: eff.r0,
                finger_length: eff.finger_length,
                tip_radius: eff.tip_radius,
            });
            let axis_of = |f: usize| match bodies[f].joint {
                crate::model::Joint::Revolute { axis } => axis,
                _ => Vec3::z(),
            };
            hand_bodies.push(HandBodies {
                palm: arm.palm,
                fingers: [(0, arm.fingers[0]), (1, arm.fingers[1]), (2, arm.fingers[2])],
                placements: arm.fingers.map(|f| bodies[f].placement.rot),
                axes: arm.fingers.map(axis_of),
            });
            hand_coord.push(arm.coords[7]);
        }
        let h = sim.target().half_size;
        let target = SceneTarget {
            half: arr(&h),
            panels: sim.target().panel_boxes.iter().map(|(c, hh)| (arr(c), arr(hh))).collect(),
            marker: [h.x, h.y, h.z],
            contact_faces: vec![[0.0, 1.0, 0.0], [0.0, -1.0, 0.0]],
        };
        let tips = sim.contact().tips.len();
        let scene = Scene { base_size: sim.robot().params.base.size, bodies: scene_bodies, hands, target, tips };
        let bodies_at = 1 + 3 + POSE_LEN;
        let hands_at = bodies_at + POSE_LEN * body_index.len();
        let tips_at = hands_at + HAND_LEN * hand_coord.len();
        let layout = Layout {
            frame_len: tips_at + TIP_LEN * tips,
            t: 0,
            omega: 1,
            target: 4,
            bodies: bodies_at,
            hands: hands_at,
            tips: tips_at,
        };
        let frames = (sim.scenario().duration * rate).ceil() as usize + 2;
        Replay {
            rate,
            scene,
            data: Vec::with_capacity(frames * layout.frame_len),
            layout,
            body_index,
            hands: hand_bodies,
            hand_coord,
            frames: 0,
            due: 0,
        }
    }

    /// Number of frames recorded.
    pub fn len(&self) -> usize {
        self.frames
    }

    /// Whether no frame was recorded.
    pub fn is_empty(&self) -> bool {
        self.frames == 0
    }

    /// One frame's floats.
    pub fn frame(&self, k: usize) -> &[f32] {
        let n = self.layout.frame_len;
        &self.data[k * n..(k + 1) * n]
    }

    /// Records the state of `sim` if a frame is due (`t >= frames / rate`, to a millionth of
    /// the period) and the buffer has room; allocates nothing.
    pub fn push(&mut self, sim: &Simulation) {
        let period = 1.0 / self.rate;
        if sim.t() < (self.due as f64 - 1e-6) * period {
            return;
        }
        if self.data.len() + self.layout.frame_len > self.data.capacity() {
            return;
        }
        // the next frame is due one period after this one, whatever the record spacing
        self.due = (sim.t() / period + 1e-6).floor() as usize + 1;
        self.frames += 1;
        let d = &mut self.data;
        let start = d.len();
        d.push(sim.t() as f32);
        d.extend(sim.target_omega_world().iter().map(|x| *x as f32));
        let pose = |d: &mut Vec<f32>, t: &Transform| {
            d.extend(t.trans.iter().map(|x| *x as f32));
            d.extend(quat_xyzw(t).iter().map(|x| *x as f32));
        };
        pose(d, &sim.target_data().world_from_body[0]);
        let rd = sim.robot_data();
        for &b in &self.body_index {
            pose(d, &rd.world_from_body[b]);
        }
        for (hand, &coord) in self.hands.iter().zip(&self.hand_coord) {
            d.push(sim.q()[coord] as f32);
            // the hinge angle from the fingers' world poses: (palm * placement)^T * finger is
            // the rotation by theta about the hinge axis a, sin theta = a . vee(R - R^T) / 2
            let palm = &rd.world_from_body[hand.palm];
            for (f, axis) in hand.fingers.iter().zip(&hand.axes) {
                let r = (palm.rot * hand.placements[f.0]).transpose() * rd.world_from_body[f.1].rot;
                let vee = Vec3::new(r[(2, 1)] - r[(1, 2)], r[(0, 2)] - r[(2, 0)], r[(1, 0)] - r[(0, 1)]);
                let theta = (0.5 * axis.dot(&vee)).atan2(0.5 * (r.trace() - 1.0));
                d.push(theta as f32);
            }
        }
        for c in sim.records() {
            let f = -c.force_on_tip();
            d.extend(f.iter().map(|x| *x as f32));
            d.push(c.normal_force as f32);
        }
        debug_assert_eq!(d.len() - start, self.layout.frame_len);
    }
}
