"""How fast Scenario 2 could run in pure Python at all: a lower bound for issue 18's 0.25 s.

The paper's base law, its joint law and the kinematic plant, written here as one loop over
plain floats: no object built, no method called, no check, no branch the real step takes near a
limit (the damped solve near a singular M, the saturation-aware solve, the wheel-speed scaling,
the joint limits), and the reference read from lists. It does less than the real closed loop
(:mod:`controllers.sliding_mode`, :class:`~wmm_pin.plant.KinematicPlant`, :mod:`wmm_pin.sim`),
so its time is a floor no pure-Python implementation of Scenario 2 goes under, whatever its
structure. It is not the law the library runs: it follows the real run only while no limit
binds, which in Scenario 2 is the whole run (the printed gap: the two final x, 9e-13 m apart).

Prints, measured in turn (median of ``--repeat``):

- the floor's loop over Scenario 2's 12,690 steps at 1 ms;
- what any run adds to it and the floor leaves out: sampling the trajectory once
  (:meth:`PostureTrajectory.sample`) and turning the recorded lists into the log
  (``simulate`` minus its loop, from the library's own run);
- the library's Scenario 2 (``simulate``, as ``benchmarks/control_step.py`` times it), in
  whichever loop it takes (the fused loop over floats, for this run).

Usage: ``python benchmarks/python_floor.py [--repeat N]``.
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

import numpy as np

from controllers.sliding_mode import SlidingModeGains, SlidingModeTracker
from wmm_pin import WMM, sim
from wmm_pin.scenarios import SCENARIOS, displaced_start
from wmm_pin.trajectory import PostureTrajectory


def floor_loop(rows: list[tuple], start: tuple[float, float, float, list[float]], g, h: float):
    """Scenario 2's closed loop as floats only (see the module docstring); the final x [m]."""
    x, y, phi, q = start[0], start[1], start[2], list(start[3])
    gx, gy, g0, band = g.gamma_x, g.gamma_y, g.gamma_0, g.lateral_band
    px, qx, py, qy, width = g.p_x, g.q_x, g.p_y, g.q_y, g.boundary
    gt, pt, qt, wt = g.gamma_theta, g.p_theta, g.q_theta, g.boundary_theta
    dv = w = 0.0
    rates, feedback = [0.0] * len(q), [0.0] * len(q)
    log: list[tuple] = []
    for x_d, y_d, phi_d, v_d, vd_dot, w_d, wd_dot, q_d, qdot_d, qddot_d in rows:
        cd, sd = math.cos(phi_d), math.sin(phi_d)
        dx, dy = x - x_d, y - y_d
        x_e, y_e = cd * dx + sd * dy, cd * dy - sd * dx
        phi_e = (phi - phi_d + math.pi) % (2.0 * math.pi) - math.pi
        v = v_d + dv
        c, s = math.cos(phi_e), math.sin(phi_e)
        xe_dot, ye_dot = v * c - v_d + w_d * y_e, v * s - w_d * x_e
        th = math.tanh(y_e / band)
        s1 = xe_dot + gx * x_e
        s2 = ye_dot + gy * band * th + g0 * phi_e
        z1, z2 = s1 / width, s2 / width
        a1 = (-px * s1 - qx * (1.0 if z1 > 1.0 else (-1.0 if z1 < -1.0 else z1))
              - gx * xe_dot - wd_dot * y_e - w_d * ye_dot + vd_dot)  # fmt: skip
        a2 = (-py * s2 - qy * (1.0 if z2 > 1.0 else (-1.0 if z2 < -1.0 else z2))
              - gy * (1.0 - th * th) * ye_dot + wd_dot * x_e + w_d * xe_dot)  # fmt: skip
        m12, m22 = -v * s, v * c + g0
        det = c * m22 - m12 * s
        v_dot, dw = (m22 * a1 - m12 * a2) / det, (c * a2 - s * a1) / det
        w_dot = (w_d + h * wd_dot + dw - w) / h
        v_new, w_new = v + 0.5 * h * v_dot, w + 0.5 * h * w_dot
        dv += (v_dot - vd_dot) * h
        w += h * w_dot
        sent = []
        for j, (qi, qr, qdi, qddi) in enumerate(zip(q, q_d, qdot_d, qddot_d, strict=False)):
            e, e_dot = qi - qr, rates[j] - qdi
            sj = e_dot + gt * e
            z = sj / wt
            fb = -pt * sj - qt * (1.0 if z > 1.0 else (-1.0 if z < -1.0 else z)) - gt * e_dot
            sent.append(qdi + 0.5 * h * (qddi + fb) + feedback[j])
            feedback[j] += fb * h
            rates[j] = qdi + h * qddi + feedback[j]
        ds, dphi = v_new * h, w_new * h
        d2 = dphi * dphi
        bx, by = ds * (1.0 - d2 / 6.0), ds * dphi * 0.5
        cp, sp = math.cos(phi), math.sin(phi)
        x, y, phi = x + cp * bx - sp * by, y + sp * bx + cp * by, phi + dphi
        q = [qi + r * h for qi, r in zip(q, sent, strict=False)]
        log.append((x, y, phi, v_new, w_new, s1, s2))
    return x


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5, help="runs of each, in turn")
    args = parser.parse_args()

    robot = WMM.paper()
    scen = SCENARIOS["2"]
    traj = PostureTrajectory(robot, scen.start, scen.goal)
    start = displaced_start(traj.at(0.0), scen.initial_error)
    h = 1e-3
    steps = round((traj.duration + 2.0) / h)
    times = np.arange(steps + 1) * h
    arrays = traj.sample_arrays(times)
    columns = [arrays[k].tolist() for k in ("x", "y", "phi", "v", "v_dot", "w", "w_dot")]
    rows = list(zip(*columns, arrays["q"].tolist(), arrays["qdot"].tolist(),
                    arrays["qddot"].tolist(), strict=True))  # fmt: skip
    first = (start.x, start.y, start.phi, start.q.tolist())
    gains = SlidingModeGains()

    loop_time: list[float] = []
    loops = {name: getattr(sim, name) for name in ("_loop", "_fused_loop")}

    def timed(original):
        def timed_loop(*a, **k):
            t0 = time.perf_counter()
            original(*a, **k)
            loop_time.append(time.perf_counter() - t0)

        return timed_loop

    samples: dict[str, list[float]] = {"floor": [], "sample": [], "library": [], "outside": []}
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        x_floor = floor_loop(rows, first, gains, h)
        samples["floor"].append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        traj.sample(times)
        samples["sample"].append(time.perf_counter() - t0)
        for name, original in loops.items():  # whichever loop the run takes
            setattr(sim, name, timed(original))
        try:
            t0 = time.perf_counter()
            log = sim.simulate(robot, SlidingModeTracker(robot), traj, initial_state=start)
            total = time.perf_counter() - t0
        finally:
            for name, original in loops.items():
                setattr(sim, name, original)
        samples["library"].append(total)
        samples["outside"].append(total - loop_time[-1])
    med = {k: statistics.median(v) for k, v in samples.items()}
    print(f"Scenario 2, {steps + 1} steps at 1 ms, median of {args.repeat} runs in turn:")
    print(f"  floor loop (floats only, less work)  {med['floor']:.3f} s"
          f"  ({med['floor'] / (steps + 1) * 1e6:.2f} us a step)")  # fmt: skip
    print(f"  sampling the trajectory              {med['sample']:.3f} s")
    print(f"  the library's run outside its loop   {med['outside']:.3f} s (sampling, the log)")
    print(f"  floor of a whole run                 {med['floor'] + med['outside']:.3f} s")
    print(f"  the library's run (simulate)         {med['library']:.3f} s")
    print("  target (issue 18, quiet machine)     0.250 s")
    print(f"  the floor's final x against the library's: {abs(x_floor - log.x[-1]):.2e} m")


if __name__ == "__main__":
    main()
