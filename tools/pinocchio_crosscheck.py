#!/usr/bin/env python3
"""Cross-check detumble's dynamics against Pinocchio (PyPI `pin` 4.1), gravity zeroed.

For each model, 100 seeded random states (q, v, tau) are written in detumble's convention,
evaluated by `detumble dynamics`, and compared with Pinocchio's crba (mass matrix), rnea at zero
acceleration (bias forces) and aba (forward dynamics).  Joints are matched by name, so the two
libraries may order them differently; the free joint's coordinates are permuted
(detumble q = [p, qw qx qy qz], v = [omega_body, v_body]; Pinocchio q = [p, qx qy qz qw],
v = [v_body, omega_body]).

Models:
  dual_arm       models/dual_arm.urdf, free base (Pinocchio's own URDF parser)
  dual_arm_fixed the same with the root welded to the world
  dual_arm_world the same with a massless `world` root link and a `floating` joint to the base
                 (the ROS pattern; Pinocchio's parser, no root joint added)
  random_std     `detumble random-tree --seed 11 --bodies 30` (revolute, prismatic, fixed joints;
                 Pinocchio's URDF parser)
  random_sph     `detumble random-tree --seed 5 --bodies 40 --spherical` (adds spherical joints,
                 a detumble URDF extension that urdfdom rejects: the Pinocchio model is built
                 joint by joint from the same file with pin.Model.addJoint)

Also compared: centre of mass, centroidal momentum and kinetic energy (pose-dependent, so a wrong
quaternion order or base placement cannot pass).
Pass: every quantity agrees to <= 1e-9 relative (max-norm error / max-norm of Pinocchio's value).
Usage: python tools/pinocchio_crosscheck.py [--detumble target/debug/detumble] [--states 100]
"""
import argparse, json, os, subprocess, sys, tempfile
import xml.etree.ElementTree as ET
import numpy as np
import pinocchio as pin

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TOL = 1e-9


def rpy_matrix(rpy):
    return pin.rpy.rpyToMatrix(*rpy)


def manual_model(urdf_text):
    """Pinocchio model built joint by joint from a detumble URDF (supports type='spherical')."""
    root = ET.fromstring(urdf_text)
    links = {}
    for l in root.findall("link"):
        inert = l.find("inertial")
        if inert is None:
            links[l.get("name")] = pin.Inertia.Zero()
            continue
        o = inert.find("origin")
        xyz = np.array([float(x) for x in o.get("xyz", "0 0 0").split()]) if o is not None else np.zeros(3)
        rpy = [float(x) for x in o.get("rpy", "0 0 0").split()] if o is not None else [0, 0, 0]
        i = inert.find("inertia")
        I = np.array([[float(i.get("ixx")), float(i.get("ixy")), float(i.get("ixz"))],
                      [float(i.get("ixy")), float(i.get("iyy")), float(i.get("iyz"))],
                      [float(i.get("ixz")), float(i.get("iyz")), float(i.get("izz"))]])
        R = rpy_matrix(rpy)
        links[l.get("name")] = pin.Inertia(float(inert.find("mass").get("value")), xyz, R @ I @ R.T)
    joints = root.findall("joint")
    children = {}
    has_parent = set()
    for j in joints:
        children.setdefault(j.find("parent").get("link"), []).append(j)
        has_parent.add(j.find("child").get("link"))
    (base,) = [n for n in links if n not in has_parent]
    model = pin.Model()
    jid = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "root_joint")
    model.appendBodyToJoint(jid, links[base], pin.SE3.Identity())
    where = {base: (jid, pin.SE3.Identity())}  # link -> (joint id, joint_from_link)
    def add_subtree(pl):  # depth-first, as Pinocchio's algorithms require
        for j in children.get(pl, []):
            cl = j.find("child").get("link")
            o = j.find("origin")
            xyz = np.array([float(x) for x in o.get("xyz").split()])
            rpy = [float(x) for x in o.get("rpy").split()]
            pj, pM = where[pl]
            placement = pM * pin.SE3(rpy_matrix(rpy), xyz)
            t = j.get("type")
            if t == "fixed":
                where[cl] = (pj, placement)
                model.appendBodyToJoint(pj, links[cl], placement)
            else:
                axis = np.array([float(x) for x in j.find("axis").get("xyz").split()]) if j.find("axis") is not None else None
                jm = {"revolute": lambda: pin.JointModelRevoluteUnaligned(axis),
                      "continuous": lambda: pin.JointModelRevoluteUnaligned(axis),
                      "prismatic": lambda: pin.JointModelPrismaticUnaligned(axis),
                      "spherical": lambda: pin.JointModelSpherical()}[t]()
                cj = model.addJoint(pj, jm, placement, j.get("name"))
                model.appendBodyToJoint(cj, links[cl], pin.SE3.Identity())
                where[cl] = (cj, pin.SE3.Identity())
            add_subtree(cl)

    add_subtree(base)
    return model


def detumble_layout(summary_lines):
    """Parse `detumble model` output: list of (joint name, type, q index, v index)."""
    out = []
    for line in summary_lines[2:]:
        parts = line.split()
        if len(parts) >= 7 and parts[0].isdigit():
            out.append((parts[2], parts[3], int(parts[4]), int(parts[5])))
    return out


def check(name, urdf_path, base, builder, exe, nstates, seed):
    urdf_text = open(urdf_path).read()
    if builder == "urdf":
        model = pin.buildModelFromUrdf(urdf_path, pin.JointModelFreeFlyer()) if base == "free" else pin.buildModelFromUrdf(urdf_path)
    elif builder == "urdf_world":
        model = pin.buildModelFromUrdf(urdf_path)  # the file's own floating joint
    else:
        model = manual_model(urdf_text)
    model.gravity = pin.Motion.Zero()  # orbital free fall: Pinocchio's default is -9.81 z
    data = model.createData()
    summary = subprocess.run([exe, "model", urdf_path, "--base", base], check=True, capture_output=True, text=True).stdout.splitlines()
    layout = detumble_layout(summary)
    nq = sum({"revolute": 1, "prismatic": 1, "spherical": 4, "floating": 7, "fixed": 0}[t] for _, t, _, _ in layout)
    nv = sum({"revolute": 1, "prismatic": 1, "spherical": 3, "floating": 6, "fixed": 0}[t] for _, t, _, _ in layout)
    assert nv == model.nv, f"{name}: detumble nv {nv} vs pinocchio nv {model.nv}"
    # permutations: detumble index -> pinocchio index
    pq = np.zeros(nq, dtype=int)
    pv = np.zeros(nv, dtype=int)
    for jn, t, iq, iv in layout:
        if t == "fixed":
            continue
        j = model.getJointId(jn)
        assert j < model.njoints, f"{name}: joint {jn} missing in pinocchio"
        Q, V = model.joints[j].idx_q, model.joints[j].idx_v
        if t == "floating":
            pq[iq:iq + 7] = [Q, Q + 1, Q + 2, Q + 6, Q + 3, Q + 4, Q + 5]
            pv[iv:iv + 6] = [V + 3, V + 4, V + 5, V, V + 1, V + 2]
        elif t == "spherical":
            pq[iq:iq + 4] = [Q + 3, Q, Q + 1, Q + 2]
            pv[iv:iv + 3] = [V, V + 1, V + 2]
        else:
            pq[iq], pv[iv] = Q, V
    rng = np.random.default_rng(seed)
    states = []
    for _ in range(nstates):
        q = np.zeros(nq)
        for _, t, iq, _ in layout:
            if t in ("revolute", "prismatic"):
                q[iq] = rng.uniform(-np.pi, np.pi) if t == "revolute" else rng.uniform(-0.5, 0.5)
            elif t == "spherical":
                u = rng.normal(size=4); q[iq:iq + 4] = u / np.linalg.norm(u)
            elif t == "floating":
                q[iq:iq + 3] = rng.uniform(-2, 2, 3)
                u = rng.normal(size=4); q[iq + 3:iq + 7] = u / np.linalg.norm(u)
        states.append({"q": q.tolist(), "v": rng.normal(size=nv).tolist(), "tau": (10 * rng.normal(size=nv)).tolist()})
    with tempfile.TemporaryDirectory() as tmp:
        sp = os.path.join(tmp, "states.json")
        op = os.path.join(tmp, "out.json")
        json.dump({"states": states}, open(sp, "w"))
        subprocess.run([exe, "dynamics", urdf_path, sp, "--base", base, "--out", op], check=True)
        ours = json.load(open(op))["states"]
    worst = {"M": 0.0, "h": 0.0, "ddq_aba": 0.0, "ddq_crba": 0.0, "com": 0.0, "momentum": 0.0, "energy": 0.0}
    for s, o in zip(states, ours):
        qp = np.zeros(model.nq); qp[pq] = s["q"]
        vp = np.zeros(model.nv); vp[pv] = s["v"]
        tp = np.zeros(model.nv); tp[pv] = s["tau"]
        M = pin.crba(model, data, qp); M = np.triu(M) + np.triu(M, 1).T
        h = pin.rnea(model, data, qp, vp, np.zeros(model.nv))
        a = pin.aba(model, data, qp, vp, tp)
        # map ours (detumble order) into pinocchio order
        Mo_p = np.zeros_like(M); Mo_p[np.ix_(pv, pv)] = np.array(o["mass_matrix"])
        rel = lambda x, y: np.abs(x - y).max() / max(np.abs(y).max(), 1e-300)
        hp = np.zeros(model.nv); hp[pv] = o["bias"]
        ap = np.zeros(model.nv); ap[pv] = o["ddq_aba"]
        cp = np.zeros(model.nv); cp[pv] = o["ddq_crba"]
        worst["M"] = max(worst["M"], rel(Mo_p, M))
        worst["h"] = max(worst["h"], rel(hp, h))
        worst["ddq_aba"] = max(worst["ddq_aba"], rel(ap, a))
        worst["ddq_crba"] = max(worst["ddq_crba"], rel(cp, a))
        # pose-dependent quantities (M, h and the accelerations are invariant to the base pose at
        # zero gravity, so a wrong quaternion order would pass them): centre of mass, centroidal
        # momentum (world axes, about the CoM) and kinetic energy
        # Pinocchio leaves out what is welded to the universe (model.inertias[0], the root link
        # of a fixed base); detumble counts it: add it back, and compare the angular momentum
        # about the world origin, which the welded link (at rest) does not change
        com = pin.centerOfMass(model, data, qp)
        m_moving, i0 = data.mass[0], model.inertias[0]
        com_all = (m_moving * com + i0.mass * i0.lever) / (m_moving + i0.mass)
        worst["com"] = max(worst["com"], rel(np.array(o["center_of_mass"]), com_all))
        hg = pin.computeCentroidalMomentum(model, data, qp, vp)
        h_origin = np.concatenate([hg.linear, hg.angular + np.cross(com, hg.linear)])
        ours_h = np.concatenate([o["momentum"]["linear"], o["momentum"]["angular_origin"]])
        worst["momentum"] = max(worst["momentum"], rel(ours_h, h_origin))
        ke = pin.computeKineticEnergy(model, data, qp, vp)
        worst["energy"] = max(worst["energy"], abs(o["kinetic_energy"] - ke) / max(abs(ke), 1e-300))
    ok = all(v <= TOL for v in worst.values())
    print(f"{name:<15} nq={nq:<3} nv={nv:<3} states={nstates}  " + "  ".join(f"{k} {v:.2e}" for k, v in worst.items()) + ("  ok" if ok else "  FAIL"))
    return ok


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--detumble", default=os.path.join(ROOT, "target", "debug", "detumble"))
    ap.add_argument("--states", type=int, default=100)
    args = ap.parse_args()
    exe = args.detumble
    print(f"pinocchio {pin.__version__}; tolerance {TOL:g} relative (max-norm); gravity zero")
    with tempfile.TemporaryDirectory() as tmp:
        std = os.path.join(tmp, "random_std.urdf")
        sph = os.path.join(tmp, "random_sph.urdf")
        open(std, "w").write(subprocess.run([exe, "random-tree", "--seed", "11", "--bodies", "30"], check=True, capture_output=True, text=True).stdout)
        open(sph, "w").write(subprocess.run([exe, "random-tree", "--seed", "5", "--bodies", "40", "--spherical"], check=True, capture_output=True, text=True).stdout)
        dual = os.path.join(ROOT, "models", "dual_arm.urdf")
        # the ROS free-base pattern: a massless `world` link and one `floating` joint under it
        world = os.path.join(tmp, "dual_arm_world.urdf")
        tree = ET.parse(dual)
        robot = tree.getroot()
        has_parent = {j.find("child").get("link") for j in robot.findall("joint")}
        (base_link,) = [l.get("name") for l in robot.findall("link") if l.get("name") not in has_parent]
        ET.SubElement(robot, "link", name="world")
        fj = ET.SubElement(robot, "joint", name="world_joint", type="floating")
        ET.SubElement(fj, "parent", link="world")
        ET.SubElement(fj, "child", link=base_link)
        tree.write(world)
        results = [
            check("dual_arm", dual, "free", "urdf", exe, args.states, 1),
            check("dual_arm_fixed", dual, "fixed", "urdf", exe, args.states, 2),
            check("dual_arm_world", world, "free", "urdf_world", exe, args.states, 5),
            check("random_std", std, "free", "urdf", exe, args.states, 3),
            check("random_sph", sph, "free", "manual", exe, args.states, 4),
        ]
    if not all(results):
        print("pinocchio cross-check FAILED")
        sys.exit(1)
    print("pinocchio cross-check passed")


if __name__ == "__main__":
    main()
