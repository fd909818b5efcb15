#!/usr/bin/env python3
"""MuJoCo's cost per 10 ms control period of the flagship body (scripts/mjcf/arm_pendulum.xml).

The loop `somalab bench physics` compares somalab's muscle arm with: the arm pretensioned at its
rest pose (every active tendon >= 18 N with gravity balanced, by non-negative least squares,
docs/model/muscle-arm.md §3.5), the bob released 0.15 rad fore-aft and 0.045 rad sideways, then
at 100 Hz a slow sine on every motor's target rest length (amplitude 0.05 of the 0.03 m stroke,
0.5 Hz, phases 2πi/9) under the servo's speed and stall limits, and mj_step(nstep=10) per tick.

Prints one JSON line: the median seconds per control period over --runs runs of --seconds
simulated seconds, and the MuJoCo version.

Usage: python mujoco_arm_bench.py [--model FILE] [--runs 5] [--seconds 20]
"""

import argparse
import json
import math
import os
import statistics
import time

import mujoco
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
K = 6000.0                 # spring rate, N/m
F_PRE = K * 0.1 * 0.03     # pretension: 10 % of the 0.03 m spring travel, 18 N
STROKE = 0.03              # motor stroke per unit command, m
T_M, V_MAX, F_STALL = 0.02, 0.3, 300.0
ARM_JOINTS = ("q1_flexion", "q2_abduction", "q3_rotation", "q4_elbow")


def nonnegative_lstsq(a, b, iters=500):
    """min |a x - b| subject to x >= 0, by an active-set iteration."""
    n = a.shape[1]
    tol = 1e-12 * max(1.0, np.abs(a).max() * np.abs(b).max())
    x, free = np.zeros(n), np.zeros(n, dtype=bool)
    for _ in range(iters):
        grad = a.T @ (b - a @ x)
        j = int(np.argmax(np.where(free, -np.inf, grad)))
        if free.all() or grad[j] <= tol:
            break
        free[j] = True
        while True:
            z = np.zeros(n)
            z[free] = np.linalg.lstsq(a[:, free], b, rcond=None)[0]
            if (z[free] > tol).all():
                x = z
                break
            out = free & (z <= tol)
            x = x + np.min(x[out] / (x[out] - z[out])) * (z - x)
            free &= x > tol
    return x


def quat(axis, angle):
    q = np.zeros(4)
    mujoco.mju_axisAngle2Quat(q, np.asarray(axis, dtype=float), angle)
    return q



def tendon_jacobian(m, d):
    """The tendons' Jacobian, dense (ntendon × nv). MuJoCo 3.3 keeps it dense for small models
    and its sparsity pattern in mjData; later versions keep it sparse, the pattern in mjModel."""
    jac = np.zeros((m.ntendon, m.nv))
    pattern = m if hasattr(m, "ten_J_rownnz") else d
    if pattern is m or mujoco.mj_isSparse(m):
        mujoco.mju_sparse2dense(jac, d.ten_J, pattern.ten_J_rownnz, pattern.ten_J_rowadr,
                                pattern.ten_J_colind)
    else:
        jac[:] = np.asarray(d.ten_J).reshape(m.ntendon, m.nv)
    return jac

class Arm:
    def __init__(self, path):
        m = self.m = mujoco.MjModel.from_xml_path(path)
        self.d = mujoco.MjData(m)
        names = [m.actuator(i).name for i in range(m.nu)]
        self.sea = np.array([i for i, n in enumerate(names) if not n.endswith("_solid")])
        self.solid = np.array([names.index(names[i] + "_solid") for i in self.sea
                               if names[i] + "_solid" in names], dtype=int)
        self.tendon = m.actuator_trnid[self.sea, 0]
        self.dof = np.array([m.jnt_dofadr[m.joint(j).id] for j in ARM_JOINTS])
        self.pend = m.jnt_qposadr[m.joint("pendulum").id]
        self.substeps = int(round(0.01 / m.opt.timestep))
        self.rest = self._pretension()

    def tension(self):
        f = -self.d.actuator_force[self.sea]
        return f - self.d.actuator_force[self.solid] if len(self.solid) else f

    def _pretension(self):
        m, d = self.m, self.d
        mujoco.mj_resetData(m, d)
        mujoco.mj_forward(m, d)
        jac = tendon_jacobian(m, d)
        arms = -jac[self.tendon][:, self.dof].T
        bias = d.qfrc_bias[self.dof]
        f0 = np.full(len(self.sea), F_PRE)
        force = f0 + nonnegative_lstsq(arms, bias - arms @ f0)
        self.ell_ref = d.ten_length[self.tendon] - force / K
        for idx in (self.sea, self.solid):
            if len(idx):
                d.act[idx] = self.ell_ref
                d.ctrl[idx] = self.ell_ref
        mujoco.mj_forward(m, d)
        return d.qpos.copy(), d.qvel.copy(), d.act.copy(), d.ctrl.copy()

    def reset(self):
        m, d = self.m, self.d
        qpos, qvel, act, ctrl = self.rest
        mujoco.mj_resetData(m, d)
        d.qpos[:], d.qvel[:], d.act[:], d.ctrl[:] = qpos, qvel, act, ctrl
        q = np.zeros(4)
        mujoco.mju_mulQuat(q, quat([0, -1, 0], 0.15), quat([-1, 0, 0], 0.045))
        d.qpos[self.pend:self.pend + 4] = q
        mujoco.mj_forward(m, d)

    def command(self, target):
        ell = self.d.act[self.sea]
        step = np.clip(target - ell, -V_MAX * T_M, V_MAX * T_M)
        stalled = self.tension() > F_STALL
        step[stalled] = np.maximum(step[stalled], 0.0)
        self.d.ctrl[self.sea] = ell + step
        if len(self.solid):
            self.d.ctrl[self.solid] = self.d.ctrl[self.sea]


def run(arm, ticks):
    arm.reset()
    phase = 2 * math.pi * np.arange(len(arm.sea)) / len(arm.sea)
    start = time.perf_counter()
    for i in range(ticks):
        t = i * 0.01
        arm.command(arm.ell_ref + STROKE * 0.05 * np.sin(2 * math.pi * 0.5 * t + phase))
        mujoco.mj_step(arm.m, arm.d, nstep=arm.substeps)
    wall = time.perf_counter() - start
    if not np.isfinite(arm.d.qpos).all():
        raise SystemExit("the MuJoCo arm diverged")
    return wall / ticks


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--model", default=os.path.join(HERE, "mjcf", "arm_pendulum.xml"))
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--seconds", type=float, default=20.0)
    a = ap.parse_args()
    arm = Arm(a.model)
    ticks = int(round(a.seconds / 0.01))
    run(arm, 100)  # warm-up
    per_period = statistics.median(run(arm, ticks) for _ in range(a.runs))
    print(json.dumps({"per_period_s": per_period, "mujoco": mujoco.__version__,
                      "physics_steps_per_period": arm.substeps}))


if __name__ == "__main__":
    main()
