"""OpenSeesPy on the benchmark case of issue 14, both codes checked against the closed form.

The case (twenty-forces-5span.toml): 20 constant downward forces F at the car's magnet offsets,
60 km/h, five independent simply supported 24 m spans (EI = 3.15e10 N m^2, m = 4600 kg/m),
mass-proportional damping a0 = 2 zeta omega_1 (zeta = 0.035), front force 0.05 m before x = 0 at
t = 0, run until the rear force has left span 5 plus 1 s.

OpenSees: elasticBeamColumn elements of 1 m, lumped particle masses (m l_e, half at span ends;
rotational m l_e^3/12 as in the VFIFE mesh), Hermite-consistent nodal load series (Path time
series per loaded DOF at dt), Newmark average acceleration, dt = 1e-3 s, Linear algorithm,
BandGeneral. Only `analyze` is timed (wall and CPU of this process).

The closed form: the modal series of each span in mode-acceleration form (static influence
lines plus the dynamic correction of 24 sine modes), an independent numpy implementation of
src/guideway/moving_load_series.rs. Errors are max_t |u - u_series| / max_t |u_series| of each
span's mid-span deflection, the worst span reported.

Usage: python opensees_20_forces.py MAGLEV_TIMESERIES.parquet
"""

import sys
import time

import numpy as np
import openseespy.opensees as ops
import pyarrow.parquet as pq

SPANS, L, EI, M_PER_L, ZETA, LE = 5, 24.0, 3.15e10, 4600.0, 0.035, 1.0
E = 3.45e10
F = 10570.275
OFFSETS = np.array([6.875, 6.5875, 6.0125, 5.725, 3.725, 3.4375, 2.8625, 2.575, 0.575, 0.2875,
                    -0.2875, -0.575, -2.575, -2.8625, -3.4375, -3.725, -5.725, -6.0125, -6.5875,
                    -6.875])
V = 60.0 / 3.6
X0 = -OFFSETS.max() - 0.05
T_END = (SPANS * L - X0 - OFFSETS.min()) / V + 1.0
OMEGA1 = (np.pi / L) ** 2 * np.sqrt(EI / M_PER_L)
A0 = 2.0 * ZETA * OMEGA1
N_E = int(round(L / LE))


def series_mid(t, modes=24):
    """Mid-span u_y (upward) of every span at times t: shape (SPANS, len(t))."""
    out = np.zeros((SPANS, t.size))
    sig = 0.5 * A0
    j = np.arange(1, modes + 1)[:, None]
    w = (j * np.pi / L) ** 2 * np.sqrt(EI / M_PER_L)
    big = j * np.pi * V / L
    wd = np.sqrt(w * w - sig * sig)
    fm = -2.0 * F / (M_PER_L * L)
    d = (w * w - big * big) ** 2 + (2 * sig * big) ** 2
    a = fm * 2 * sig * big / d
    b = (sig * a - fm * (w * w - big * big) * big / d) / wd
    t_exit = L / V

    def forced(tau):
        s, c = np.sin(big * tau), np.cos(big * tau)
        qp = fm * ((w * w - big * big) * s - 2 * sig * big * c) / d
        vp = fm * big * ((w * w - big * big) * c + 2 * sig * big * s) / d
        e = np.exp(-sig * tau)
        sd, cd = np.sin(wd * tau), np.cos(wd * tau)
        qh = e * (a * cd + b * sd)
        vh = e * ((-sig * a + wd * b) * cd + (-sig * b - wd * a) * sd)
        return qp + qh, vp + vh

    q_exit, v_exit = forced(np.full((1, 1), t_exit))
    phi_mid = np.sin(j * np.pi / 2)
    for k in range(SPANS):
        for s in OFFSETS:
            t_in = (k * L - (X0 + s)) / V
            tau = t - t_in
            on = (tau > 0) & (tau <= t_exit)
            after = tau > t_exit
            q = np.zeros((modes, t.size))
            qf, _ = forced(np.where(on, tau, 0.0)[None, :])
            q[:, on] = qf[:, on]
            r = np.where(after, tau - t_exit, 0.0)[None, :]
            qa = np.exp(-sig * r) * (q_exit * np.cos(wd * r)
                                     + (v_exit + sig * q_exit) / wd * np.sin(wd * r))
            q[:, after] = qa[:, after]
            pos = np.where(on, V * tau, 0.0)
            # static influence line at mid-span minus the quasi-static modal part
            bb = L - pos
            x = 0.5 * L
            stat = np.where(x <= pos, -F * bb * x * (L * L - bb * bb - x * x),
                            -F * pos * x * (L * L - pos * pos - x * x)) / (6 * L * EI)
            q_qs = fm * np.sin(j * np.pi * pos[None, :] / L) / (w * w)
            q = q - np.where(on[None, :], q_qs, 0.0)
            out[k] += np.where(on, stat, 0.0) + (q * phi_mid).sum(axis=0)
    return out


def hermite(xi):
    return np.array([1 - 3 * xi**2 + 2 * xi**3, LE * (xi - 2 * xi**2 + xi**3),
                     3 * xi**2 - 2 * xi**3, LE * (-xi**2 + xi**3)])


def nodal_loads(dt, steps):
    """Consistent nodal loads: fy[node, n], mz[node, n] of the 20 forces at t_n = n dt."""
    n_nodes = SPANS * (N_E + 1)
    fy = np.zeros((n_nodes, steps + 1))
    mz = np.zeros((n_nodes, steps + 1))
    t = np.arange(steps + 1) * dt
    for s in OFFSETS:
        x = X0 + s + V * t
        ok = (x >= 0) & (x < SPANS * L)
        k = np.minimum((x[ok] // L).astype(int), SPANS - 1)
        xl = x[ok] - k * L
        e = np.minimum((xl / LE).astype(int), N_E - 1)
        xi = xl / LE - e
        p = k * (N_E + 1) + e
        nn = hermite(xi) * -F
        idx = np.nonzero(ok)[0]
        np.add.at(fy, (p, idx), nn[0])
        np.add.at(mz, (p, idx), nn[1])
        np.add.at(fy, (p + 1, idx), nn[2])
        np.add.at(mz, (p + 1, idx), nn[3])
    return fy, mz


def build(dt, steps):
    ops.wipe()
    ops.model('basic', '-ndm', 2, '-ndf', 3)
    ops.geomTransf('Linear', 1)
    area, iz = M_PER_L / 2500.0, EI / E
    for k in range(SPANS):
        for i in range(N_E + 1):
            tag = k * (N_E + 1) + i + 1
            ops.node(tag, k * L + i * LE, 0.0)
            end = i in (0, N_E)
            mp = M_PER_L * LE * (0.5 if end else 1.0)
            ops.mass(tag, mp, mp, M_PER_L * LE**3 / (24.0 if end else 12.0))
        ops.fix(k * (N_E + 1) + 1, 1, 1, 0)
        ops.fix((k + 1) * (N_E + 1), 0, 1, 0)
        for i in range(N_E):
            a = k * (N_E + 1) + i + 1
            ops.element('elasticBeamColumn', k * N_E + i + 1, a, a + 1, area, E, iz, 1)
    fy, mz = nodal_loads(dt, steps)
    ts = 1
    for node in range(fy.shape[0]):
        for dof, series in ((2, fy[node]), (3, mz[node])):
            if not series.any():
                continue
            ops.timeSeries('Path', ts, '-dt', dt, '-values', *series.tolist())
            ops.pattern('Plain', ts, ts)
            load = [0.0, 0.0, 0.0]
            load[dof - 1] = 1.0
            ops.load(node + 1, *load)
            ts += 1
    ops.rayleigh(A0, 0.0, 0.0, 0.0)
    ops.system('BandGeneral')
    ops.numberer('RCM')
    ops.constraints('Plain')
    ops.integrator('Newmark', 0.5, 0.25)
    ops.algorithm('Linear')
    ops.analysis('Transient')


def main():
    dt = 1e-3
    steps = int(np.ceil(T_END / dt))
    mids = [k * (N_E + 1) + N_E // 2 + 1 for k in range(SPANS)]
    # timed: analyze alone, no output
    build(dt, steps)
    w0, c0 = time.perf_counter(), time.process_time()
    ops.analyze(steps, dt)
    wall, cpu = time.perf_counter() - w0, time.process_time() - c0
    # accuracy: the same analysis step by step, recording the mid-spans
    build(dt, steps)
    rec = np.zeros((SPANS, steps + 1))
    for n in range(1, steps + 1):
        ops.analyze(1, dt)
        rec[:, n] = [ops.nodeDisp(m, 2) for m in mids]
    t = np.arange(steps + 1) * dt
    exact = series_mid(t)
    err_os = max(np.abs(rec[k] - exact[k]).max() / np.abs(exact[k]).max() for k in range(SPANS))

    table = pq.read_table(sys.argv[1])
    tm = table.column('t_s').to_numpy()
    got = np.array([table.column(f'span{k + 1}_mid_disp_m').to_numpy() for k in range(SPANS)])
    exact_m = series_mid(tm)
    err_mg = max(np.abs(got[k] - exact_m[k]).max() / np.abs(exact_m[k]).max()
                 for k in range(SPANS))
    print(f"steps {steps} of {dt} s; peak mid-span u_y {exact.min():.6e} m (closed form)")
    print(f"OpenSeesPy analyze: {wall:.3f} s wall, {cpu:.3f} s CPU; "
          f"max error / peak {err_os:.2e}")
    print(f"maglev simulate: max error / peak {err_mg:.2e} ({tm.size} samples)")


if __name__ == '__main__':
    main()
