#!/usr/bin/env python3
"""An independent axisymmetric explicit Lagrangian finite-element Taylor bar (issue 9).

Written from the textbook scheme (Wilkins' HEMP, Hallquist's DYNA2D, Flanagan & Belytschko
1981), numpy only, sharing no code with calor, to say what an FE code gives with exactly the
constants of `scenes/taylor-bar.toml` (bilinear) and `scenes/taylor-bar-jc.toml` (Johnson-Cook).

Usage:
    python scripts/taylor-fe.py --case bilinear|jc [--nr N --nz M] [--set key=value ...] [--json F]
    python scripts/taylor-fe.py --check-jc [--set key=value ...]     # proof 3, one element

Scheme (units SI; coordinates (r, z), z the bar's axis, the anvil the plane z = 0)
--------------------------------------------------------------------------------------
Mesh: nr x nz 4-node quadrilaterals over the half-section 0 <= r <= R, 0 <= z <= L0 (default
nz = round(nr L0 / R): square elements). Nodes (r_I, z_I), counter-clockwise element nodes 1-4.

One-point (centroid) quadrature, Flanagan & Belytschko's mean B matrix:
    A   = 1/2 [(r1 - r3)(z2 - z4) + (r2 - r4)(z3 - z1)]
    b_r = 1/(2A) [z2 - z4, z3 - z1, z4 - z2, z1 - z3]          (dN_I/dr at the centroid)
    b_z = 1/(2A) [r4 - r2, r1 - r3, r2 - r4, r3 - r1]          (dN_I/dz at the centroid)
    rbar = (r1 + r2 + r3 + r4) / 4,   element volume V = 2 pi rbar A
Rate of deformation and spin at the centroid (velocities v^{n+1/2}, geometry x^{n+1/2}):
    D_rr = b_r.v_r,  D_zz = b_z.v_z,  D_rz = (b_z.v_r + b_r.v_z)/2,
    D_tt = vbar_r / rbar (the hoop rate, vbar_r the mean nodal v_r),
    W_rz = (b_z.v_r - b_r.v_z)/2.
(dV/dt = V (D_rr + D_zz + D_tt) holds exactly for this V, so the pressure's volume and the
strain rates agree.) Internal nodal forces, the same quadrature (virtual work of sigma : D):
    f_rI = V [b_rI s_rr + b_zI s_rz + s_tt / (4 rbar)],   f_zI = V [b_rI s_rz + b_zI s_zz]
    (sigma = s - (p + q) 1, s the deviator.)
Masses: lumped, each element's rho0 V0 = rho0 2 pi rbar0 A0 split equally among its four
nodes (the volume-weighted "2 pi r A" lumping, one-point row sum; not Wilkins' area weighting).

Hourglass: Flanagan-Belytschko viscous form, h = (1, -1, 1, -1),
    Gamma_I = h_I - (h.r) b_rI - (h.z) b_zI,  q_i = 1/4 sum_I v_iI Gamma_I,
    f^hg_iI = -kappa rho c sqrt(A) 2 pi rbar q_i Gamma_I,   kappa = `hg` (default 0.05).
Its work is booked (`hourglass`).

Time integration: central difference, v^{n+1/2} = v^{n-1/2} + dt_n f_n / m, x^{n+1} = x^n +
dt^{n+1/2} v^{n+1/2}; dt^{n+1/2} = cfl x min_e l_e / (Q + sqrt(Q^2 + c^2)) (DYNA's form with
the bulk viscosity, Q = Q2 c + Q1 l |div v| for div v < 0, else 0), recomputed every step;
l_e = A / (longest side), c = sqrt((K + 4G/3) / rho) the dilatational speed; cfl = 0.6.

Stress: hypoelastic, Jaumann rate, s^* = s^n + dt [2 G D' + W s - s W], i.e.
    s_rr += 2 dt W_rz s_rz,  s_zz -= 2 dt W_rz s_rz,  s_rz += dt W_rz (s_zz - s_rr),
then + 2 G dt D' (D' the deviator of D, all four components rr, zz, tt, rz).
J2 radial return: sigma_eq^* = sqrt(3/2 s^*:s^*) (s:s = s_rr^2 + s_zz^2 + s_tt^2 + 2 s_rz^2);
if sigma_eq^* > sigma_y(ep, rate 0, T), solve sigma_eq^* - 3 G dep = sigma_y(ep + dep, dep/dt, T)
for dep, s = s^* (1 - 3 G dep / sigma_eq^*), ep += dep.
 (a) bilinear: sigma_y = sigma_y0 + H ep, H = E Et / (E - Et): dep = (sigma_eq^* - sigma_y)/(3G + H).
 (b) Johnson-Cook: sigma_y = (A + B ep^n)(1 + C ln(max(ep_rate / ep_rate0, 1)))(1 - T*^m),
     T* = (T - T_room)/(T_melt - T_room) clipped to [0, 1], ep_rate = dep / dt: a scalar
     Newton iteration per element, bracketed (bisection where Newton leaves the bracket).
     T is the element's temperature before this step's heat (every earlier step's heat).
Adiabatic heat: T += fwork sigma_y dep / (rho cp) (rho the current density), after the return.
Pressure: p = K (rho / rho0 - 1) = K (V0 / V - 1), calor's form (`eos=calor`; `eos=log`:
K ln(V0 / V)), K = E / (3 (1 - 2 nu)), G = E / (2 (1 + nu)).
Bulk viscosity (DYNA's): q = rho l (Q1^2 l (div v)^2 - Q2 c div v) for div v < 0, else 0,
Q1 = 1.5, Q2 = 0.06, l = sqrt(A), div v = D_rr + D_zz + D_tt.

Boundaries: the rigid frictionless wall z = 0: a node that would cross it is put on it, z = 0,
and v_z = max(v_z, 0) (it slides radially and leaves the wall when pulled off); the kinetic
energy the projection removes is booked as `wall`. Axis nodes (r = 0): v_r = 0.

Energy books (J): kinetic (nodal, half-step velocities), internal = sum_e V (sigma^n +
sigma^{n+1})/2 : D dt (elastic + plastic; plastic = sum V sigma_y dep, elastic = the rest),
viscous = -sum q div v V dt, hourglass = -sum f^hg . v dt, wall. Balance: KE + internal +
viscous + hourglass + wall - KE0, printed relative to KE0.

Outputs at t_end: length = max z of the nodes; face radius = largest r of the nodes on the wall
(z < 1e-9; 0 where the bar has left the wall), and of the nodes that formed the impact face at
t = 0 (with that node's height), and of the nodes on the wall at the last contact; largest
radius = largest r of any node; largest diameter = 2 x largest radius. `--json` adds the
final nodes (nodes_r, nodes_z).

Constants (copied from the scenes, the contract)
------------------------------------------------
bilinear (scenes/taylor-bar.toml, Wilkins & Guinan 1973): L0 32.4 mm, R 3.2 mm, V 227 m/s,
    rho 8930, E 117 GPa, nu 0.35, sigma_y0 0.40 GPa, Et 0.1 GPa, cp 383, fwork 0.9 (the
    temperature is an output only), T0 295 K, 80 us. FE band: 21.42-21.48 mm, face 7.1-7.3 mm.
jc (scenes/taylor-bar-jc.toml, Johnson & Cook 1983 OFHC copper): L0 25.4 mm, D0 7.62 mm
    (R 3.81 mm), V 190 m/s, A 90 MPa, B 292 MPa, n 0.31, C 0.025, m 1.09, T_melt 1356 K,
    T_room 295 K, ep_rate0 1/s, rho 8960, cp 383, E 124 GPa, nu 0.34, fwork 0.9, T0 295 K,
    80 us. Measured: length 16.2 mm, largest diameter 13.56 mm.

`--set` keys: L0 R v rho E nu cp fwork T0 t_end cfl hg q1 q2 eos plastic(0/1) and
sy0 Et (bilinear); A B n c m t_melt t_room rate0 (jc; `c` is the rate constant C).
"""

import argparse
import json
import math
import sys

try:
    import numpy as np
except ImportError:
    sys.exit("taylor-fe: needs numpy (pip install numpy)")

CASES = {
    "bilinear": dict(
        L0=32.4e-3, R=3.2e-3, v=227.0, rho=8930.0, E=1.17e11, nu=0.35,
        sy0=4.0e8, Et=1.0e8, cp=383.0, fwork=0.9, T0=295.0,
    ),
    "jc": dict(
        L0=25.4e-3, R=3.81e-3, v=190.0, rho=8960.0, E=1.24e11, nu=0.34,
        A=9.0e7, B=2.92e8, n=0.31, c=0.025, m=1.09, t_melt=1356.0, t_room=295.0,
        rate0=1.0, cp=383.0, fwork=0.9, T0=295.0,
    ),
}
POSITIVE = {"L0", "R", "rho", "E", "cp", "t_end", "cfl", "t_melt", "rate0", "T0"}
COMMON = dict(t_end=8.0e-5, cfl=0.6, hg=0.05, q1=1.5, q2=0.06, eos="calor", plastic=1)


class Material:
    """Elastic constants, the yield stress and the radial return (bilinear or Johnson-Cook)."""

    def __init__(self, case, p):
        self.case = case
        self.p = p
        E, nu = p["E"], p["nu"]
        self.G = E / (2.0 * (1.0 + nu))
        self.K = E / (3.0 * (1.0 - 2.0 * nu))
        self.rho0 = p["rho"]
        self.plastic = bool(int(p["plastic"]))
        if case == "bilinear":
            self.H = E * p["Et"] / (E - p["Et"])

    def yield_stress(self, ep, rate, T):
        p = self.p
        if self.case == "bilinear":
            return p["sy0"] + self.H * ep
        tstar = np.clip((T - p["t_room"]) / (p["t_melt"] - p["t_room"]), 0.0, 1.0)
        rfac = 1.0 + p["c"] * np.log(np.maximum(rate / p["rate0"], 1.0))
        return (p["A"] + p["B"] * ep ** p["n"]) * rfac * (1.0 - tstar ** p["m"])

    def return_map(self, seq, ep, T, dt):
        """dep >= 0 per element so that seq - 3 G dep = sigma_y(ep + dep, dep / dt, T)."""
        dep = np.zeros_like(seq)
        if not self.plastic:
            return dep
        sy = self.yield_stress(ep, 0.0 * ep, T)
        yl = np.nonzero(seq > sy)[0]
        if yl.size == 0:
            return dep
        G3 = 3.0 * self.G
        s, e0, Ty = seq[yl], ep[yl], T[yl]
        if self.case == "bilinear":
            dep[yl] = (s - sy[yl]) / (G3 + self.H)
            return dep
        p = self.p
        tstar = np.clip((Ty - p["t_room"]) / (p["t_melt"] - p["t_room"]), 0.0, 1.0)
        soft = 1.0 - tstar ** p["m"]
        lo = np.zeros_like(s)
        hi = s / G3
        x = 0.5 * (s - sy[yl]) / G3
        for _ in range(80):
            e = e0 + x
            rate = x / dt / p["rate0"]
            fast = rate > 1.0
            rfac = 1.0 + p["c"] * np.log(np.where(fast, rate, 1.0))
            hard = p["A"] + p["B"] * e ** p["n"]
            g = s - G3 * x - hard * rfac * soft
            dhard = p["B"] * p["n"] * np.maximum(e, 1e-300) ** (p["n"] - 1.0)
            drfac = np.where(fast, p["c"] / np.maximum(x, 1e-300), 0.0)
            dg = -G3 - (dhard * rfac + hard * drfac) * soft
            pos = g > 0.0
            lo = np.where(pos, x, lo)
            hi = np.where(pos, hi, x)
            xn = x - g / dg
            bad = ~((xn > lo) & (xn < hi))
            xn = np.where(bad, 0.5 * (lo + hi), xn)
            done = np.abs(xn - x) <= 1e-13 * np.maximum(hi, 1e-30)
            x = xn
            if done.all():
                break
        else:
            raise RuntimeError("Johnson-Cook return did not converge")
        dep[yl] = x
        return dep


def bad_input(msg):
    print(f"taylor-fe.py: {msg}", file=sys.stderr)
    sys.exit(2)


def parse_sets(items):
    out = {}
    for it in items or []:
        if "=" not in it:
            bad_input(f"--set {it!r}: expected key=value")
        k, v = it.split("=", 1)
        out[k.strip()] = v.strip()
    return out


def params_for(case, sets):
    p = dict(COMMON)
    p.update(CASES[case])
    for k, v in sets.items():
        if k not in p:
            bad_input(f"--set {k}: unknown key for case {case} (known: {', '.join(sorted(p))})")
        if k == "eos":
            p[k] = v
            continue
        try:
            p[k] = float(v)
        except ValueError:
            bad_input(f"--set {k}={v}: not a number")
        if not math.isfinite(p[k]) or (p[k] < 0.0 and k != "T0") or (p[k] <= 0.0 and k in POSITIVE):
            bad_input(f"--set {k}={v}: must be finite and {'> 0' if k in POSITIVE else '>= 0'}")
    if p["eos"] not in ("calor", "log"):
        bad_input(f"--set eos={p['eos']}: calor or log")
    if not 0.0 < p["cfl"] <= 1.0:
        bad_input(f"--set cfl={p['cfl']}: in (0, 1]")
    if not 0.0 <= p["nu"] < 0.5:
        bad_input(f"--set nu={p['nu']}: in [0, 0.5)")
    return p


class Mesh:
    def __init__(self, nr, nz, R, L):
        self.nr, self.nz = nr, nz
        r = np.linspace(0.0, R, nr + 1)
        z = np.linspace(0.0, L, nz + 1)
        rr, zz = np.meshgrid(r, z)  # index [j, i]
        self.X = np.stack([rr.ravel(), zz.ravel()], axis=1)
        nid = lambda i, j: j * (nr + 1) + i  # noqa: E731
        conn = []
        for j in range(nz):
            for i in range(nr):
                conn.append([nid(i, j), nid(i + 1, j), nid(i + 1, j + 1), nid(i, j + 1)])
        self.conn = np.array(conn)
        self.axis = np.nonzero(self.X[:, 0] == 0.0)[0]
        self.nn = self.X.shape[0]


def geometry(X, conn):
    x = X[conn, 0]
    y = X[conn, 1]
    A = 0.5 * ((x[:, 0] - x[:, 2]) * (y[:, 1] - y[:, 3]) + (x[:, 1] - x[:, 3]) * (y[:, 2] - y[:, 0]))
    inv = 0.5 / A
    br = np.stack([y[:, 1] - y[:, 3], y[:, 2] - y[:, 0], y[:, 3] - y[:, 1], y[:, 0] - y[:, 2]], 1) * inv[:, None]
    bz = np.stack([x[:, 3] - x[:, 1], x[:, 0] - x[:, 2], x[:, 1] - x[:, 3], x[:, 2] - x[:, 0]], 1) * inv[:, None]
    rbar = x.mean(axis=1)
    return x, y, A, br, bz, rbar


HG = np.array([1.0, -1.0, 1.0, -1.0])


class Solver:
    def __init__(self, mat, mesh, p, v0=(0.0, 0.0), top_velocity=None, q_on=True):
        self.mat, self.mesh, self.p = mat, mesh, p
        self.X = mesh.X.copy()
        self.conn = conn = mesh.conn
        ne = conn.shape[0]
        _, _, A, _, _, rbar = geometry(self.X, conn)
        if np.any(A <= 0.0):
            raise ValueError("mesh has non-positive element areas")
        self.V0 = 2.0 * math.pi * rbar * A
        self.me = mat.rho0 * self.V0
        self.mn = np.zeros(mesh.nn)
        for k in range(4):
            self.mn += np.bincount(conn[:, k], weights=0.25 * self.me, minlength=mesh.nn)
        self.v = np.zeros_like(self.X)
        self.v[:, 0] = v0[0]
        self.v[:, 1] = v0[1]
        self.s = np.zeros((ne, 4))  # deviator rr, zz, tt, rz
        self.pres = np.zeros(ne)
        self.q = np.zeros(ne)
        self.ep = np.zeros(ne)
        self.T = np.full(ne, p["T0"])
        self.rho = np.full(ne, mat.rho0)
        # callable(t, X) -> the prescribed v_z of the top nodes (--check-jc; no energy book)
        self.top_velocity = top_velocity
        self.top = np.nonzero(self.X[:, 1] == self.X[:, 1].max())[0]
        self.q_on = q_on
        self.t = 0.0
        self.steps = 0
        self.E = dict(internal=0.0, plastic=0.0, viscous=0.0, hourglass=0.0, wall=0.0)
        self.KE0 = self.kinetic()
        self.t_last_contact = 0.0
        self.wall_radius_last = 0.0
        self.dt_prev = None

    def kinetic(self):
        return 0.5 * float(np.sum(self.mn[:, None] * self.v ** 2))

    def sound(self):
        return np.sqrt((self.mat.K + 4.0 / 3.0 * self.mat.G) / self.rho)

    def stress_divergence(self, A, br, bz, rbar):
        V = 2.0 * math.pi * rbar * A
        pq = self.pres + self.q
        srr = self.s[:, 0] - pq
        szz = self.s[:, 1] - pq
        stt = self.s[:, 2] - pq
        srz = self.s[:, 3]
        fr = V[:, None] * (br * srr[:, None] + bz * srz[:, None] + (0.25 * stt / rbar)[:, None])
        fz = V[:, None] * (br * srz[:, None] + bz * szz[:, None])
        return fr, fz

    def hourglass(self, x, y, A, br, bz, rbar, c):
        hr = x @ HG
        hz = y @ HG
        gam = HG[None, :] - hr[:, None] * br - hz[:, None] * bz
        vr = self.v[self.conn, 0]
        vz = self.v[self.conn, 1]
        qr = 0.25 * np.sum(vr * gam, axis=1)
        qz = 0.25 * np.sum(vz * gam, axis=1)
        coef = self.p["hg"] * self.rho * c * np.sqrt(A) * 2.0 * math.pi * rbar
        return -(coef * qr)[:, None] * gam, -(coef * qz)[:, None] * gam

    def scatter(self, fe):
        out = np.zeros(self.mesh.nn)
        for k in range(4):
            out += np.bincount(self.conn[:, k], weights=fe[:, k], minlength=self.mesh.nn)
        return out

    def time_step(self, x, y, A, c):
        sides = []
        for k in range(4):
            k2 = (k + 1) % 4
            sides.append(np.hypot(x[:, k2] - x[:, k], y[:, k2] - y[:, k]))
        l = A / np.max(np.stack(sides, 1), axis=1)
        Q = np.zeros_like(l)
        if self.q_on:
            comp = self.divv < 0.0
            Q = np.where(comp, self.p["q2"] * c + self.p["q1"] * l * np.abs(self.divv), 0.0)
        return self.p["cfl"] * float(np.min(l / (Q + np.sqrt(Q * Q + c * c))))

    def run(self, t_end, history=None):
        conn = self.conn
        mat = self.mat
        self.divv = np.zeros(conn.shape[0])
        geo = geometry(self.X, conn)
        while self.t < t_end * (1.0 - 1e-12):
            x, y, A, br, bz, rbar = geo
            if np.any(A <= 0.0):
                raise RuntimeError(f"element inverted at t = {self.t:.4e} s, step {self.steps}")
            c = self.sound()
            dt = min(self.time_step(x, y, A, c), t_end - self.t)
            dtn = 0.5 * dt if self.dt_prev is None else 0.5 * (dt + self.dt_prev)
            # forces at x^n
            fr, fz = self.stress_divergence(A, br, bz, rbar)
            hr, hz = self.hourglass(x, y, A, br, bz, rbar, c)
            Fr = self.scatter(hr) - self.scatter(fr)
            Fz = self.scatter(hz) - self.scatter(fz)
            Fhr, Fhz = self.scatter(hr), self.scatter(hz)
            v_old = self.v.copy()
            self.v[:, 0] += dtn * Fr / self.mn
            self.v[:, 1] += dtn * Fz / self.mn
            self.v[self.mesh.axis, 0] = 0.0
            if self.top_velocity is not None:
                self.v[self.top, 1] = self.top_velocity(self.t + 0.5 * dt, self.X)
            Xn = self.X + dt * self.v
            cross = Xn[:, 1] < 0.0
            if np.any(cross):
                vz = self.v[cross, 1]
                vzn = np.maximum(vz, 0.0)
                # the wall's impulse m (vzn - vz) times the node's mean velocity over the step
                # (a node at rest on the wall: no work; one arriving at -V: 1/2 m V^2 lost)
                self.E["wall"] -= float(np.sum(self.mn[cross] * (vzn - vz) * 0.5 * (v_old[cross, 1] + vzn)))
                self.v[cross, 1] = vzn
                Xn[cross, 1] = 0.0
                self.t_last_contact = self.t + dt
                self.wall_radius_last = float(Xn[Xn[:, 1] <= 0.0, 0].max())
            vavg = 0.5 * (v_old + self.v)
            self.E["hourglass"] -= dtn * float(np.sum(Fhr * vavg[:, 0] + Fhz * vavg[:, 1]))
            # rates at x^{n+1/2}
            _, _, Am, brm, bzm, rbm = geometry(0.5 * (self.X + Xn), conn)
            vr = self.v[conn, 0]
            vz = self.v[conn, 1]
            dvr_dr = np.sum(brm * vr, 1)
            dvr_dz = np.sum(bzm * vr, 1)
            dvz_dr = np.sum(brm * vz, 1)
            dvz_dz = np.sum(bzm * vz, 1)
            Dtt = vr.mean(axis=1) / rbm
            D = np.stack([dvr_dr, dvz_dz, Dtt, 0.5 * (dvr_dz + dvz_dr)], 1)
            W = 0.5 * (dvr_dz - dvz_dr)
            divv = D[:, 0] + D[:, 1] + D[:, 2]
            Dd = D.copy()
            Dd[:, :3] -= divv[:, None] / 3.0
            s_old = self.s.copy()
            p_old = self.pres.copy()
            s = self.s
            srr, szz, srz = s[:, 0].copy(), s[:, 1].copy(), s[:, 3].copy()
            s[:, 0] = srr + 2.0 * dt * W * srz
            s[:, 1] = szz - 2.0 * dt * W * srz
            s[:, 3] = srz + dt * W * (szz - srr)
            s += 2.0 * mat.G * dt * Dd
            seq = np.sqrt(1.5 * (s[:, 0] ** 2 + s[:, 1] ** 2 + s[:, 2] ** 2 + 2.0 * s[:, 3] ** 2))
            dep = mat.return_map(seq, self.ep, self.T, dt)
            yl = dep > 0.0
            sy_new = seq - 3.0 * mat.G * dep
            scale = np.where(yl, sy_new / np.where(seq > 0, seq, 1.0), 1.0)
            s *= scale[:, None]
            self.ep += dep
            # new geometry, pressure, bulk viscosity, heat
            geo = geometry(Xn, conn)
            An, rbn = geo[2], geo[5]
            Vn = 2.0 * math.pi * rbn * An
            self.rho = self.me / Vn
            if self.p["eos"] == "calor":
                self.pres = mat.K * (self.V0 / Vn - 1.0)
            else:
                self.pres = mat.K * np.log(self.V0 / Vn)
            Vm = 2.0 * math.pi * rbm * Am
            self.T += self.p["fwork"] * sy_new * dep / (self.rho * self.p["cp"])
            self.E["plastic"] += float(np.sum(Vm * sy_new * dep))
            sa = 0.5 * (s_old + s)
            pa = 0.5 * (p_old + self.pres)
            power = sa[:, 0] * D[:, 0] + sa[:, 1] * D[:, 1] + sa[:, 2] * D[:, 2] + 2.0 * sa[:, 3] * D[:, 3] - pa * divv
            self.E["internal"] += dt * float(np.sum(Vm * power))
            self.E["viscous"] -= dt * float(np.sum(Vm * self.q * divv))
            self.divv = divv
            if self.q_on:
                l = np.sqrt(An)
                cn = self.sound()
                self.q = np.where(
                    divv < 0.0,
                    self.rho * l * (self.p["q1"] ** 2 * l * divv ** 2 - self.p["q2"] * cn * divv),
                    0.0,
                )
            self.X = Xn
            self.t += dt
            self.dt_prev = dt
            self.steps += 1
            if history is not None:
                history(self, dt, D, dep)
        return self

    def books(self):
        ke = self.kinetic()
        e = self.E
        bal = ke + e["internal"] + e["viscous"] + e["hourglass"] + e["wall"] - self.KE0
        return dict(
            kinetic=ke, internal=e["internal"], plastic=e["plastic"],
            elastic=e["internal"] - e["plastic"], viscous=e["viscous"], hourglass=e["hourglass"],
            wall=e["wall"], KE0=self.KE0, balance=bal, balance_rel=bal / self.KE0 if self.KE0 else 0.0,
        )


def bar(case, p, nr, nz):
    mat = Material(case, p)
    mesh = Mesh(nr, nz, p["R"], p["L0"])
    sol = Solver(mat, mesh, p, v0=(0.0, -p["v"]))
    sol.run(p["t_end"])
    X = sol.X
    on_wall = X[:, 1] < 1e-9
    face_row = np.arange(nr + 1)  # the nodes of the impact face at t = 0 (j = 0)
    b = sol.books()
    res = dict(
        case=case, nr=nr, nz=nz, steps=sol.steps, t=sol.t,
        length=float(X[:, 1].max()),
        face_radius=float(X[on_wall, 0].max()) if on_wall.any() else 0.0,
        face_row_radius=float(X[face_row, 0].max()),
        face_row_lift=float(X[face_row, 1][np.argmax(X[face_row, 0])]),
        wall_radius_last_contact=sol.wall_radius_last,
        max_radius=float(X[:, 0].max()),
        ep_max=float(sol.ep.max()), T_max=float(sol.T.max()),
        vz_mean=float(np.sum(sol.mn * sol.v[:, 1]) / np.sum(sol.mn)),
        t_last_contact=sol.t_last_contact,
        books=b,
        nodes_r=X[:, 0].tolist(), nodes_z=X[:, 1].tolist(),
    )
    res["max_diameter"] = 2.0 * res["max_radius"]
    return res


def check_jc(p, rate=1.0e3, strain=0.6, ramp=20e-6):
    """Proof 3: one axisymmetric element (1 mm x 1 mm) in uniaxial compression at a constant
    true strain rate (after a smooth ramp), free lateral face, frictionless wall below:
    after a 20 us ramp, its axial true stress against the Johnson-Cook curve at the element's own ep, the rate
    and the adiabatic temperature integrated from dT/dep = fwork sigma_y / (rho cp)."""
    mat = Material("jc", p)
    a = 1.0e-3
    mesh = Mesh(1, 1, a, a)
    top = np.nonzero(mesh.X[:, 1] == a)[0]

    def top_v(t, X):
        Lc = X[top, 1]
        f = min(t / ramp, 1.0)
        f = f * f * (3.0 - 2.0 * f)
        return -rate * f * Lc

    sol = Solver(mat, mesh, p, top_velocity=top_v, q_on=True)
    rows = []

    def hist(s, dt, D, dep):
        L = s.X[top, 1].mean()
        rows.append((s.t, -math.log(L / a), -(s.s[0, 1] - s.pres[0]), s.ep[0], s.T[0], dep[0] / dt))

    t_end = ramp / 2.0 + strain / rate
    sol.run(t_end, history=hist)
    rows = np.array(rows)
    # reference: sigma = JC(ep, rate, T(ep)), T(ep) by RK4 on dT/dep = fwork sigma / (rho cp)
    ep_fe = rows[:, 3]
    sel = rows[:, 0] > ramp  # after the ramp: the imposed true strain rate is constant
    epg = np.linspace(0.0, ep_fe.max(), 20001)
    T = np.empty_like(epg)
    T[0] = p["T0"]
    rho = p["rho"]

    def dT(e, Tv):
        return p["fwork"] * float(mat.yield_stress(np.array(e), np.array(rate), np.array(Tv))) / (rho * p["cp"])

    for i in range(len(epg) - 1):
        h = epg[i + 1] - epg[i]
        e, Tv = epg[i], T[i]
        k1 = dT(e, Tv)
        k2 = dT(e + h / 2, Tv + h / 2 * k1)
        k3 = dT(e + h / 2, Tv + h / 2 * k2)
        k4 = dT(e + h, Tv + h * k3)
        T[i + 1] = Tv + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    T_ref = np.interp(ep_fe[sel], epg, T)
    sig_ref = mat.yield_stress(ep_fe[sel], np.full(sel.sum(), rate), T_ref)
    err_sig = (rows[sel, 2] - sig_ref) / sig_ref
    err_T = rows[sel, 4] - T_ref
    rate_err = (rows[sel, 5] - rate) / rate
    return dict(
        rate=rate, strain_end=float(rows[-1, 1]), ep_end=float(ep_fe[-1]), steps=sol.steps,
        sigma_end=float(rows[-1, 2]), sigma_ref_end=float(sig_ref[-1]),
        T_end=float(rows[-1, 4]), T_ref_end=float(T_ref[-1]),
        max_rel_sigma_err=float(np.max(np.abs(err_sig))), max_T_err=float(np.max(np.abs(err_T))),
        max_rel_rate_err=float(np.max(np.abs(rate_err))),
    )


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--case", choices=sorted(CASES), default="bilinear")
    ap.add_argument("--nr", type=int, default=8)
    ap.add_argument("--nz", type=int, default=None)
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--json", default=None, help="write the result as json to this file")
    ap.add_argument("--check-jc", action="store_true", help="proof 3: one-element JC compression")
    ap.add_argument("--rate", type=float, default=1.0e3, help="--check-jc strain rate, 1/s")
    args = ap.parse_args()
    if args.nr < 1 or (args.nz is not None and args.nz < 1):
        bad_input("--nr and --nz: at least 1")
    sets = parse_sets(args.set)
    if args.check_jc:
        p = params_for("jc", sets)
        r = check_jc(p, rate=args.rate)
        print(
            f"jc one-element rate {r['rate']:.3g}/s: strain {r['strain_end']:.3f} ep {r['ep_end']:.4f} "
            f"sigma {r['sigma_end'] / 1e6:.3f} MPa vs JC {r['sigma_ref_end'] / 1e6:.3f} MPa, "
            f"T {r['T_end']:.2f} vs {r['T_ref_end']:.2f} K; max |dsigma|/sigma {r['max_rel_sigma_err']:.2e}, "
            f"max |dT| {r['max_T_err']:.3f} K, max |rate err| {r['max_rel_rate_err']:.2e} (after the ramp), "
            f"{r['steps']} steps"
        )
    else:
        p = params_for(args.case, sets)
        nz = args.nz if args.nz else max(1, round(args.nr * p["L0"] / p["R"]))
        r = bar(args.case, p, args.nr, nz)
        b = r["books"]
        print(
            f"{args.case} {args.nr}x{nz} {' '.join(args.set)}: length {r['length'] * 1e3:.3f} mm, "
            f"face radius {r['face_radius'] * 1e3:.3f} mm (the t = 0 face's nodes: out to "
            f"{r['face_row_radius'] * 1e3:.3f} mm, that node {r['face_row_lift'] * 1e3:.3f} mm off the wall; "
            f"on the wall at the last contact, {r['t_last_contact'] * 1e6:.2f} us: "
            f"{r['wall_radius_last_contact'] * 1e3:.3f} mm), largest radius {r['max_radius'] * 1e3:.3f} mm "
            f"(diameter {r['max_diameter'] * 1e3:.3f} mm), ep_max {r['ep_max']:.3f}, T_max {r['T_max']:.1f} K, "
            f"{r['steps']} steps; of KE0 {b['KE0']:.2f} J: KE {b['kinetic'] / b['KE0']:.4f} "
            f"plastic {b['plastic'] / b['KE0']:.4f} elastic {b['elastic'] / b['KE0']:.4f} "
            f"viscous {b['viscous'] / b['KE0']:.4f} hourglass {b['hourglass'] / b['KE0']:.4f} "
            f"wall {b['wall'] / b['KE0']:.4f} balance {b['balance_rel']:+.2e}; "
            f"mean v_z {r['vz_mean']:+.3f} m/s"
        )
    if args.json:
        with open(args.json, "w") as f:
            json.dump(r, f, indent=1)


if __name__ == "__main__":
    try:
        main()
    except RuntimeError as err:  # an inverted element or a return that did not converge
        print(f"taylor-fe.py: {err}", file=sys.stderr)
        sys.exit(3)
