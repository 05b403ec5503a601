"""detumble.Model against Pinocchio's Python API (pin 4.1) on the repository's URDFs.

Tolerance 1e-10, relative to the max-norm of Pinocchio's value: both libraries evaluate the
same recursive algorithms in double precision, whose round-off on this 28-DOF tree stays at
~1e-15 relative for the mass matrix, RNEA, Jacobians and centre of mass; 1e-10 leaves margin
for summation-order differences and still catches any modelling error (a wrong inertia, axis or
frame shows at 1e-3 or more).

Forward dynamics is a linear solve with M, whose condition number reaches 1e8 at random
configurations of this robot (a 1000 kg base carrying light links), so two correct solvers
differ in the accelerations by up to cond(M) times round-off: ours, Pinocchio's ABA and
LAPACK's dense solve differ among themselves by up to 2.4e-10 at such states. For `aba` the
1e-10 bound is therefore on the normwise backward error, |M (a - a_pin)| / (|M| |a_pin|)
(the difference in generalized forces, independent of the conditioning), and the forward error
is held to max(1e-10, 1e-14 cond(M)).
"""
import os

import numpy as np
import pytest

import detumble
from detumble import InputError, ModelError, ShapeError

pin = pytest.importorskip("pinocchio")
TOL = 1e-10
STATES = 20


def rel(a, b):
    return np.max(np.abs(np.asarray(a) - np.asarray(b))) / max(np.max(np.abs(b)), 1e-300)


class Pair:
    """A detumble Model and the Pinocchio model of the same URDF, with the coordinate maps:
    q_pin = q[pq] (free base quaternion reordered), v_pin = P v (free base [v, w])."""

    def __init__(self, path, base):
        self.ours = detumble.Model.from_urdf(path, base=base)
        self.pm = pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer()) if base == "free" else \
            pin.buildModelFromUrdf(path)
        self.pm.gravity = pin.Motion.Zero()  # detumble: orbital free fall
        self.pd = self.pm.createData()
        nq, nv = self.ours.nq, self.ours.nv
        assert (nq, nv) == (self.pm.nq, self.pm.nv)
        self.pq = np.zeros(nq, dtype=int)  # pinocchio q index -> ours
        self.P = np.zeros((nv, nv))
        for name, kind, iq, iv, jnq, jnv in self.ours.joints:
            if jnv == 0:
                continue
            jid = self.pm.getJointId(name)
            piq, piv = self.pm.idx_qs[jid], self.pm.idx_vs[jid]
            if kind == "floating":
                self.pq[piq:piq + 7] = [iq, iq + 1, iq + 2, iq + 4, iq + 5, iq + 6, iq + 3]
                for k in range(3):
                    self.P[piv + k, iv + 3 + k] = 1.0  # pinocchio linear first
                    self.P[piv + 3 + k, iv + k] = 1.0
            else:
                assert kind in ("revolute", "prismatic"), kind
                self.pq[piq] = iq
                self.P[piv, iv] = 1.0

    def random_state(self, rng):
        q = rng.uniform(-np.pi, np.pi, self.ours.nq)
        for name, kind, iq, iv, jnq, jnv in self.ours.joints:
            if kind == "floating":
                q[iq:iq + 3] = rng.uniform(-1, 1, 3)
                quat = rng.normal(size=4)
                q[iq + 3:iq + 7] = quat / np.linalg.norm(quat)
        return q, rng.normal(size=self.ours.nv), rng.normal(size=self.ours.nv)

    def qp(self, q):
        return q[self.pq]


def pairs(root):
    path = os.path.join(root, "models", "dual_arm.urdf")
    return [Pair(path, "free"), Pair(path, "fixed")]


@pytest.fixture(scope="module")
def models(root):
    return pairs(root)


def test_dynamics_match_pinocchio(models):
    rng = np.random.default_rng(12)
    worst = {}
    for p in models:
        P = p.P
        for _ in range(STATES):
            q, v, tau = p.random_state(rng)
            qp, vp, tp = p.qp(q), P @ v, P @ tau
            M_pin = pin.crba(p.pm, p.pd, qp)
            M_pin = np.triu(M_pin) + np.triu(M_pin, 1).T  # pin.crba fills the upper triangle
            a_ours = p.ours.aba(q, v, tau)
            a_pin = P.T @ pin.aba(p.pm, p.pd, qp, vp, tp)
            M = P.T @ M_pin @ P
            backward = np.max(np.abs(M @ (a_ours - a_pin))) / (np.max(np.abs(M)) * np.max(np.abs(a_pin)))
            worst["aba (backward)"] = max(worst.get("aba (backward)", 0.0), backward)
            # scaled so that the common bound TOL applies: rel / max(1e-10, 1e-14 cond) * TOL <= TOL
            forward = rel(a_ours, a_pin) / max(TOL, 1e-14 * np.linalg.cond(M)) * TOL
            worst["aba (forward, scaled)"] = max(worst.get("aba (forward, scaled)", 0.0), forward)
            checks = {
                "mass_matrix": (p.ours.mass_matrix(q), P.T @ M_pin @ P),
                "crba": (p.ours.crba(q), P.T @ M_pin @ P),
                "bias": (p.ours.bias(q, v), P.T @ pin.rnea(p.pm, p.pd, qp, vp, np.zeros(p.ours.nv))),
                "rnea": (p.ours.rnea(q, v, tau), P.T @ pin.rnea(p.pm, p.pd, qp, vp, tp)),
            }
            if p.ours.nv == p.pm.nv and p.pm.joints[1].shortname() == "JointModelFreeFlyer":
                # (a fixed-base Pinocchio model leaves the root link's mass out of the centre of mass)
                checks["com"] = (p.ours.com(q), pin.centerOfMass(p.pm, p.pd, qp))
            pin.computeJointJacobians(p.pm, p.pd, qp)
            pin.updateFramePlacements(p.pm, p.pd)
            swap = np.r_[3:6, 0:3]  # pinocchio rows [linear; angular]
            for body in p.ours.body_names[1::5]:
                fid = p.pm.getFrameId(body, pin.BODY)
                for frame, ref in (("world", pin.WORLD), ("local", pin.LOCAL)):
                    J_pin = pin.getFrameJacobian(p.pm, p.pd, fid, ref)[swap] @ P
                    checks[f"jacobian {frame}"] = (p.ours.jacobian(q, body, frame=frame), J_pin)
            for k, (a, b) in checks.items():
                assert a.shape == b.shape, k
                worst[k] = max(worst.get(k, 0.0), rel(a, b))
    print("worst relative differences:", {k: f"{v:.1e}" for k, v in worst.items()})
    for k, v in worst.items():
        assert v <= TOL, (k, v)


def test_model_api(root, models):
    m = models[0].ours
    assert m.nq == 29 and m.nv == 28 and m.nb == len(m.body_names)
    assert m.total_mass > 0 and "Model(" in repr(m)
    q = m.neutral()
    assert q.shape == (29,) and q[3] == 1.0
    v = np.linspace(-1, 1, m.nv)
    M = m.mass_matrix(q)
    np.testing.assert_array_equal(M, M.T)
    # kinetic energy and momentum against the mass matrix
    assert m.kinetic_energy(q, v) == pytest.approx(0.5 * v @ M @ v, rel=1e-12)
    assert m.momentum(q, v).shape == (6,)
    R, p = m.placement(q, m.body_names[-1])
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
    # bodies by index as well as by name
    np.testing.assert_array_equal(m.jacobian(q, 3), m.jacobian(q, m.body_names[3]))
    # lists are accepted
    np.testing.assert_array_equal(m.mass_matrix(list(q)), M)
    # from text
    text = open(os.path.join(root, "models", "dual_arm.urdf")).read()
    np.testing.assert_array_equal(detumble.Model.from_urdf_str(text).mass_matrix(q), M)


def test_bad_inputs_raise(models):
    m = models[0].ours
    q, v = m.neutral(), np.zeros(m.nv)
    with pytest.raises(ShapeError) as e:
        m.mass_matrix(q[:-1])
    assert e.value.quantity == "q" and e.value.expected == [29] and e.value.found == [28]
    with pytest.raises(ShapeError):
        m.aba(q, v, np.zeros(m.nv + 1))
    with pytest.raises(ShapeError):
        m.bias(q, np.zeros((m.nv, 1)))
    with pytest.raises(ShapeError):
        m.rnea(q.reshape(1, -1), v, v)
    bad = q.copy()
    bad[3] = 2.0
    with pytest.raises(InputError) as e:
        m.mass_matrix(bad)
    assert e.value.index == 3
    with pytest.raises(InputError):
        m.aba(q, np.full(m.nv, np.nan), v)
    with pytest.raises(ModelError):
        m.jacobian(q, "no_such_link")
    with pytest.raises(ValueError):
        m.jacobian(q, 0, frame="nope")
    with pytest.raises(ValueError):
        m.jacobian(q, 10_000)
    # a wrong-length float64 array through the fast path, and a non-array
    with pytest.raises(ShapeError):
        m.com(np.zeros(3))
    with pytest.raises(InputError):
        m.com("abc")


def test_bad_urdf_raises_model_error(tmp_path):
    with pytest.raises(ModelError):
        detumble.Model.from_urdf_str("<robot name='x'><link name='a'/><joint name='j' type='revolute'>"
                                     "<parent link='a'/><child link='b'/></joint></robot>")
    with pytest.raises(ModelError):
        detumble.Model.from_urdf_str("not xml")
    with pytest.raises(ModelError):
        detumble.Model.from_urdf(str(tmp_path / "missing.urdf"))
    with pytest.raises(ValueError):
        detumble.Model.from_urdf_str("<robot name='x'><link name='a'/></robot>", base="wobbly")
