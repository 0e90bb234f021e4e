"""The reduced simulator against an independent integration of the full (unreduced) FE model.

The reference below uses only the assembled matrices of ``fem.build_model`` (M, C, K, the free
mask): no modal basis, no integrator code of the package. On linear cases (no finite strain,
gyroscopic, contact or bit-rock forces) it integrates M x'' + C x' + K x = f on the free DOFs
of the excited families, the top θx prescribed by elimination (its column moved to the
right-hand side, its reaction recovered from its row), in two ways:

- ``exact``: the discrete propagator expm(A h) of the first-order system, the prescribed top
  motion and a constant force carried as extra states: exact up to round-off for a top
  acceleration that is constant between samples (``propagator``: a Taylor series, not
  scipy.linalg.expm, whose scipy 1.11 result for 448 states depends on what the heap held);
- ``newmark``: a plain Newmark (average acceleration) of the full system, for the checks that
  the reduced step, the projection and the Lagrange multiplier of the simulator reproduce
  the full scheme to round-off when every mode of a family is kept.

Measured figures (errors against the number of modes and dt): docs/verification.md.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

import drillstring_ros as ds
from drillstring_ros.config import replace
from drillstring_ros.model.assembly import build_model
from drillstring_ros.model.dofs import TX, TY, TZ, U, V, W, dof

LINEAR = {'finite_strain': False, 'gyroscopic': False, 'impacts': False, 'bit_rock': False}
DURATION = 10.0  # s
H = 0.01  # s, sampling interval of the comparisons
N_SAMPLES = round(DURATION / H)
SETPOINT = 5.0  # rad/s, top speed of the ramp case
TOP_ACCEL = 2.0  # rad/s^2, operation.max_top_accel of the defaults
RAMP_END = SETPOINT / TOP_ACCEL  # s
WOB0 = 100.0e3  # N
TOP_SPEED0 = 5.215  # rad/s


def propagator(a: np.ndarray, h: float) -> np.ndarray:
    """expm(a h) to round-off: the Taylor series of b = a h / 2**s, 1-norm at most 1/2, to
    b**18 / 18! (the first term left out is below 2e-23 in norm), squared s times.

    Not scipy.linalg.expm: scipy 1.11 (Ubuntu 24.04's) skips the power A^8 of its Pade 9 for
    matrices of 400 rows and more and reads that scratch slice uninitialised, so the lateral
    propagator (448 states) held whatever an earlier test had left on the heap; scipy 1.17
    does not. This agrees with scipy 1.17's expm to 4e-14 of the largest entry on the lateral
    and torsional propagators of this module (measured).
    """
    b = a * h
    s = max(0, int(np.ceil(np.log2(2.0 * np.abs(b).sum(axis=0).max()))))
    b /= 2.0**s
    term = np.eye(b.shape[0])
    total = term.copy()
    for k in range(1, 19):
        term = term @ b / k
        total += term
    for _ in range(s):
        total = total @ total
    return total


class LinearSystem:
    """M x'' + C x' + K x = f (SI units) with DOF ``top`` (an index or None) prescribed."""

    def __init__(self, M: np.ndarray, C: np.ndarray, K: np.ndarray, top: int | None = None):
        self.M, self.C, self.K = M, C, K
        self.n = M.shape[0]
        self.top = top
        self.u = np.array([i for i in range(self.n) if i != top])
        ix = np.ix_(self.u, self.u)
        self.Muu, self.Cuu, self.Kuu = M[ix], C[ix], K[ix]
        if top is None:
            zero = np.zeros(self.u.size)
            self.Mup = self.Cup = self.Kup = zero
        else:
            self.Mup, self.Cup, self.Kup = M[self.u, top], C[self.u, top], K[self.u, top]

    def exact(self, x0, v0, h: float, n: int, top_accel, force):
        """Samples every h (s) of x, v (n + 1, dofs) and the top reaction (n + 1,).

        ``top_accel(t)`` is the prescribed top acceleration, constant on [t, t + h); ``force``
        a constant load (n_dofs,).
        """
        u, m = self.u, self.u.size
        minv = np.linalg.inv(self.Muu)
        a = np.zeros((2 * m + 4, 2 * m + 4))  # state: x_u, v_u, θ, θ', θ'', 1
        a[:m, m : 2 * m] = np.eye(m)
        a[m : 2 * m, :m] = -minv @ self.Kuu
        a[m : 2 * m, m : 2 * m] = -minv @ self.Cuu
        a[m : 2 * m, 2 * m : 2 * m + 4] = minv @ np.column_stack(
            [-self.Kup, -self.Cup, -self.Mup, force[u]]
        )
        a[2 * m, 2 * m + 1] = a[2 * m + 1, 2 * m + 2] = 1.0
        prop = propagator(a, h)
        top = self.top
        start = [x0[top], v0[top]] if top is not None else [0.0, 0.0]
        y = np.concatenate([x0[u], v0[u], start, [top_accel(0.0), 1.0]])
        ys = np.empty((n + 1, y.size))
        for k in range(n + 1):
            y[2 * m + 2] = top_accel(k * h)
            ys[k] = y
            y = prop @ y
        x = np.zeros((n + 1, self.n))
        v = np.zeros((n + 1, self.n))
        x[:, u], v[:, u] = ys[:, :m], ys[:, m : 2 * m]
        if top is None:
            return x, v, np.zeros(n + 1)
        x[:, top], v[:, top] = ys[:, 2 * m], ys[:, 2 * m + 1]
        acc = np.zeros((n + 1, self.n))
        acc[:, u] = ys @ a[m : 2 * m].T
        acc[:, top] = ys[:, 2 * m + 2]
        reaction = acc @ self.M[top] + v @ self.C[top] + x @ self.K[top] - force[top]
        return x, v, reaction

    def newmark(self, x0, v0, dt: float, n: int, top_angle, force, initial_force=None):
        """Average-acceleration Newmark: x, v (n + 1, dofs) and the raw top reaction (n + 1,).

        The top follows ``top_angle(t)`` with its Newmark velocity and acceleration, starting
        at rest in acceleration (as the simulator's initial state). The initial acceleration
        balances ``initial_force`` (default ``force``), the steps ``force``.
        """
        beta, gamma = 0.25, 0.5
        c0, c1 = 1.0 / (beta * dt * dt), gamma / (beta * dt)
        u, top = self.u, self.top
        s = self.K + c0 * self.M + c1 * self.C
        lu = scipy.linalg.lu_factor(s[np.ix_(u, u)])
        s_up = s[u, top] if top is not None else np.zeros(u.size)
        f0 = force if initial_force is None else initial_force
        x, v = x0.astype(float), v0.astype(float)
        a = np.zeros(self.n)
        a[u] = np.linalg.solve(self.Muu, f0[u] - self.C[u] @ v - self.K[u] @ x)
        xs, vs, lam = [x], [v], [0.0]
        if top is not None:
            lam[0] = self.M[top] @ a + self.C[top] @ v + self.K[top] @ x - f0[top]
        for k in range(1, n + 1):
            rhs = (
                force
                + self.M @ (c0 * x + v / (beta * dt) + (0.5 / beta - 1.0) * a)
                + self.C
                @ (c1 * x + (gamma / beta - 1.0) * v + dt * (0.5 * gamma / beta - 1.0) * a)
            )
            xn = np.empty(self.n)
            theta = top_angle(k * dt) if top is not None else 0.0
            xn[u] = scipy.linalg.lu_solve(lu, rhs[u] - s_up * theta)
            if top is not None:
                xn[top] = theta
                lam.append(s[top] @ xn - rhs[top])
            an = c0 * (xn - x - dt * v) - (0.5 / beta - 1.0) * a
            v = v + dt * ((1.0 - gamma) * a + gamma * an)
            x, a = xn, an
            xs.append(x)
            vs.append(v)
        return np.array(xs), np.array(vs), np.array(lam)


def family_dofs(model, *locals_: int) -> np.ndarray:
    """Free global DOF indices of the given local DOFs (j of 6 i + j) at every node."""
    dofs = np.sort(np.concatenate([dof(np.arange(model.n_nodes), j) for j in locals_]))
    return dofs[model.free[dofs]]


def restricted(model, dofs: np.ndarray, top: int | None) -> LinearSystem:
    """The full matrices on ``dofs`` (global indices), ``top`` a global index or None."""
    ix = np.ix_(dofs, dofs)
    local = None if top is None else int(np.flatnonzero(dofs == top)[0])
    return LinearSystem(model.M[ix], model.C[ix], model.K[ix], local)


def ramp_accel(t: float) -> float:
    """Top acceleration of the speed ramp 0 -> SETPOINT (rad/s^2)."""
    return TOP_ACCEL if t < RAMP_END - 1e-9 else 0.0


def ramp_angle(t: float) -> float:
    """Top rotation of the speed ramp (rad)."""
    if t <= RAMP_END:
        return 0.5 * TOP_ACCEL * t * t
    return 0.5 * TOP_ACCEL * RAMP_END**2 + SETPOINT * (t - RAMP_END)


def lateral_config(n_lateral: int) -> ds.Config:
    return replace(
        ds.load_config(),
        physics=LINEAR,
        operation={
            'top_speed': 0.0,
            'initial_wob': 0.0,
            'initial_lateral_deflection': 0.01,
            'initial_lateral_shape': 'lowest_mode',
        },
        discretization={'modes': {'lateral': n_lateral}},
        integrator={'dt': 0.002},  # the step of the full-model Newmark reference
    )


def torsion_config(n_torsional: int, dt: float = 0.002) -> ds.Config:
    return replace(
        ds.load_config(),
        physics={**LINEAR, 'lateral': False},
        operation={'top_speed': 0.0, 'initial_wob': 0.0},
        discretization={'modes': {'torsional': n_torsional}},
        integrator={'dt': dt},
    )


def axial_config(n_axial: int, dt: float = 0.002) -> ds.Config:
    return replace(
        ds.load_config(),
        physics={**LINEAR, 'lateral': False},
        operation={'top_speed': TOP_SPEED0, 'initial_wob': WOB0},
        discretization={'modes': {'axial': n_axial}},
        integrator={'dt': dt},
    )


def run(sim: ds.Simulator, setpoint: float | None = None):
    """Samples at t = H, 2H, ..., DURATION and the nodal displacements, velocities (n, dofs)."""
    phi = sim.basis.phi
    samples, xs, vs = [], [], []
    for k in range(1, N_SAMPLES + 1):
        samples.append(sim.step(k * H, setpoint))
        xs.append(phi @ sim.state.q)
        vs.append(phi @ sim.state.v)
    return samples, np.array(xs), np.array(vs)


def test_full_matrices_decouple_by_family():
    # The reference integrates only the excited families: exact if M, C, K have no coupling.
    model = build_model(ds.load_config())
    families = [family_dofs(model, j) for j in (U, TX)]
    families += [family_dofs(model, V, TZ), family_dofs(model, W, TY)]
    for a in range(4):
        for b in range(a + 1, 4):
            ix = np.ix_(families[a], families[b])
            for mat in (model.M, model.C, model.K):
                assert np.abs(mat[ix]).max() == 0.0


def test_hook_load_and_prestress_without_initial_wob():
    cfg = lateral_config(158)
    sim = ds.Simulator(cfg)
    # Independent: buoyed weight minus the wall drag of the annular flow (continuity).
    g, fl, d_ch = cfg.gravity, cfg.fluid, cfg.geometry.borehole_diameter
    secs = cfg.geometry.sections
    flow = fl.inlet_speed * np.pi * secs[0].inner_diameter ** 2 / 4.0
    expected = 0.0
    for s in secs:
        a_i, a_o = np.pi * s.inner_diameter**2 / 4.0, np.pi * s.outer_diameter**2 / 4.0
        u_o = flow / (np.pi * (d_ch**2 - s.outer_diameter**2) / 4.0)
        drag = 0.5 * fl.drag_coefficient * fl.density * s.outer_diameter * u_o**2
        weight = (cfg.material.density * (a_o - a_i) + fl.density * (a_i - a_o)) * g
        expected += (weight - drag) * s.length
    assert sim.sample().hook_load == pytest.approx(expected, rel=1e-9)
    with_wob = build_model(replace(cfg, operation={'initial_wob': WOB0}))
    assert sim.hook_load - with_wob.hook_load == pytest.approx(WOB0, rel=1e-9)
    # No compression anywhere: every lateral mode is stable, the string hangs to the bit.
    assert sim.basis.omega.min() >= 0.0
    assert sim.basis.model.tension.min() > 0.0
    assert with_wob.tension.min() < 0.0


def lateral_solutions():
    """Exact and Newmark (dt = 2 ms) full-model solutions from the initial state of the sims."""
    sim = ds.Simulator(lateral_config(40))
    model = sim.basis.model
    dofs = family_dofs(model, V, TZ, W, TY)
    system = restricted(model, dofs, None)
    x0, v0 = sim.basis.phi @ sim.state.q, sim.basis.phi @ sim.state.v
    zero = np.zeros(dofs.size)
    x, _, _ = system.exact(x0[dofs], v0[dofs], H, N_SAMPLES, lambda t: 0.0, zero)
    xn, _, _ = system.newmark(x0[dofs], v0[dofs], 0.002, 5 * N_SAMPLES, None, zero)
    return model, dofs, x0, v0, x, xn[::5]


@pytest.fixture(scope='module')
def lateral_reference():
    return lateral_solutions()


def test_lateral_free_vibration_error_is_modal_truncation(lateral_reference):
    model, dofs, x0, v0, exact, newmark = lateral_reference
    nodes = np.array([14, 28, 42, 49, 53])
    cols = np.searchsorted(dofs, dof(nodes, V))
    ref = exact[1:, cols]
    scale = np.abs(ref).max()
    assert scale > 1e-3  # the initial 10 mm deflection is still there
    # The full model's own integration error at this dt, against the exact solution.
    integration = np.abs(newmark[1:, cols] - ref).max() / scale
    errors = {}
    for n in (40, 80, 158, 222):
        sim = ds.Simulator(lateral_config(n))
        phi = sim.basis.phi
        np.testing.assert_allclose(phi @ sim.state.q, x0, rtol=0, atol=1e-15)  # same initial state
        np.testing.assert_allclose(phi @ sim.state.v, v0, rtol=0, atol=1e-15)
        samples, xs, _ = run(sim)
        y = np.array([s.lateral_y[nodes] for s in samples])
        # The sample's displacements and phi @ q here are the same sums of products through
        # two BLAS kernels (a block of phi, all of phi): the summation order may differ between
        # BLAS builds, so they agree to a few ulps of the largest displacement, not bitwise.
        ulps = 16 * np.finfo(float).eps * np.abs(xs[:, dof(nodes, V)]).max()
        np.testing.assert_allclose(y, xs[:, dof(nodes, V)], rtol=0, atol=ulps)
        assert max(np.abs(s.lateral_z).max() for s in samples) == 0.0  # the xz plane stays
        assert max(abs(s.rop) + abs(s.bit_speed) for s in samples) == 0.0  # at rest
        errors[n] = np.abs(y - ref).max() / scale
        if n == 222:  # every lateral mode: the full Newmark scheme, to less than its error
            # The two differ by the rounding of the eigen solve (a frequency difference: the
            # difference grows linearly in time, 2e-9 to 2e-8 of the deflection at the end with
            # the BLAS of different machines), below the scheme's own error at this dt.
            full = newmark[1:, cols]
            assert np.abs(y - full).max() < integration * scale
    assert errors[40] > errors[80] > errors[158]
    # With all modes the error is the integration error of the full model at this dt.
    assert errors[222] < 2.0 * integration < 1e-7


def torsion_solutions():
    """Full torsional block, top θx prescribed, speed ramp: exact solution on a 0.5 ms grid."""
    model = build_model(torsion_config(56))
    dofs = family_dofs(model, TX)
    system = restricted(model, dofs, TX)
    zero = np.zeros(dofs.size)
    fine = 0.0005
    x, v, lam = system.exact(zero, zero, fine, round(DURATION / fine), ramp_accel, zero)
    return system, v, lam, fine


@pytest.fixture(scope='module')
def torsion_reference():
    return torsion_solutions()


def torsion_samples(n_torsional: int, dt: float = 0.002):
    samples, _, _ = run(ds.Simulator(torsion_config(n_torsional, dt)), SETPOINT)
    return np.array([(s.bit_speed, s.top_torque, s.top_speed) for s in samples])


def test_torsion_all_modes_reproduce_the_full_newmark(torsion_reference):
    system, _, _, _ = torsion_reference
    dt = 0.002
    zero = np.zeros(system.n)
    _, v, lam = system.newmark(zero, zero, dt, round(DURATION / dt), ramp_angle, zero)
    step = round(H / dt)
    got = torsion_samples(56, dt)
    published = 0.5 * (lam[step::step] + lam[step - 1 : -1 : step])  # mean of consecutive
    assert np.abs(got[:, 0] - v[step::step, -1]).max() < 1e-7  # rad/s, bit speed
    assert np.abs(got[:, 1] - published).max() < 1e-7 * np.abs(published).max()  # N m
    np.testing.assert_allclose(got[:, 2], v[step::step, 0], rtol=0, atol=1e-9)  # top speed


def test_torsion_integration_error_is_second_order(torsion_reference):
    _, v, lam, fine = torsion_reference
    speed_err, torque_err = [], []
    for dt in (0.002, 0.001):
        got = torsion_samples(56, dt)
        at = np.arange(1, N_SAMPLES + 1) * round(H / fine)
        speed_err.append(np.abs(got[:, 0] - v[at, -1]).max())
        # The published torque, the mean of two consecutive multipliers, is the top reaction
        # half a step earlier (docs/dynamics.md).
        torque_err.append(np.abs(got[:, 1] - lam[at - round(0.5 * dt / fine)]).max())
    assert speed_err[0] < 1e-3 and torque_err[0] < 1.0  # rad/s, N m
    assert 3.5 < speed_err[0] / speed_err[1] < 4.5
    assert 3.5 < torque_err[0] / torque_err[1] < 4.5


def test_top_torque_of_steady_rotation_from_the_first_sample():
    # Rigid rotation at constant speed against the mass-proportional damping alpha M, from the
    # static twist that carries it (initial_twist): the top torque is alpha J omega at all
    # times, J = rho sum(I_p L) (closed form). Fails while the initial multiplier has the
    # opposite sign (docs/verification.md, finding 2): -31.7 N m at t = 0, 0 at t = dt.
    cfg = replace(
        torsion_config(4),
        operation={'top_speed': TOP_SPEED0, 'initial_twist': True},
    )
    sim = ds.Simulator(cfg)
    polar = [
        np.pi * (s.outer_diameter**4 - s.inner_diameter**4) / 32.0 for s in cfg.geometry.sections
    ]
    inertia = cfg.material.density * sum(
        p * s.length for p, s in zip(polar, cfg.geometry.sections, strict=True)
    )
    expected = cfg.damping.alpha * inertia * TOP_SPEED0
    dt = cfg.integrator.dt
    samples = [sim.sample()] + [sim.step(k * dt) for k in range(1, 6)] + [sim.step(DURATION)]
    for s in samples:
        assert s.bit_speed == pytest.approx(TOP_SPEED0, rel=1e-8)
    torques = [s.top_torque for s in samples]
    np.testing.assert_allclose(torques, expected, rtol=1e-5)


def free_free_basis(model, n_elastic: int) -> np.ndarray:
    """Lowest n_elastic + 1 modes of the torsional block (rigid first), by scipy directly."""
    dofs = family_dofs(model, TX)
    ix = np.ix_(dofs, dofs)
    k, m = model.K[ix], model.M[ix]
    return scipy.linalg.eigh(0.5 * (k + k.T), 0.5 * (m + m.T))[1][:, : n_elastic + 1]


def test_torsion_default_basis_error_is_modal_truncation(torsion_reference):
    system, v, _, fine = torsion_reference
    at = np.arange(1, N_SAMPLES + 1) * round(H / fine)
    errors = {n: np.abs(torsion_samples(n)[:, 0] - v[at, -1]).max() for n in (4, 8, 16, 32)}
    assert errors[4] > errors[8] > errors[16] > errors[32]
    # The default 4 + 1 free-free modes with the top constraint, integrated by the reference
    # scheme in coordinates (top angle, null space of the constraint), give the simulator's
    # bit speed: its error against the full model is the truncation of that basis.
    model = build_model(torsion_config(4))
    phi = free_free_basis(model, 4)
    b = phi[0]
    basis = phi @ np.column_stack([b / (b @ b), scipy.linalg.null_space(b[None, :])])
    red = LinearSystem(
        basis.T @ system.M @ basis, basis.T @ system.C @ basis, basis.T @ system.K @ basis, top=0
    )
    zero = np.zeros(basis.shape[1])
    _, vr, _ = red.newmark(zero, zero, 0.002, 5 * N_SAMPLES, ramp_angle, zero)
    reduced_bit = vr[5::5] @ basis[-1]
    assert np.abs(torsion_samples(4)[:, 0] - reduced_bit).max() < 1e-6 * errors[4]


def axial_solutions():
    """Exact full axial block: uniform initial ROP, the bit force f_c from t = 0 (no rock)."""
    sim = ds.Simulator(axial_config(3))
    model = sim.basis.model
    dofs = family_dofs(model, U)
    system = restricted(model, dofs, None)
    rop0 = sim.sample().rop
    v0 = np.full(dofs.size, rop0)
    force = np.zeros(dofs.size)
    force[-1] = WOB0  # off bottom, the dynamic bit force is f_c (docs/dynamics.md)
    x, v, _ = system.exact(np.zeros(dofs.size), v0, H, N_SAMPLES, lambda t: 0.0, force)
    weights = system.M.sum(axis=0) / system.M.sum()  # mass-weighted mean displacement
    return model, dofs, rop0, weights, x, v


@pytest.fixture(scope='module')
def axial_reference():
    return axial_solutions()


def test_axial_rigid_body_motion_matches_closed_form(axial_reference):
    # Mean displacement of a free-free string under a constant bit force with the mass-
    # proportional damping alpha M: u'' + alpha u' = f_c / m, u(0) = 0, u'(0) = ROP0.
    model, dofs, rop0, weights, exact, _ = axial_reference
    m = model.M[np.ix_(dofs, dofs)].sum()
    alpha = axial_config(3).damping.alpha
    t = np.arange(N_SAMPLES + 1) * H
    decay = 1.0 - np.exp(-alpha * t)
    closed = rop0 * decay / alpha + WOB0 / (m * alpha) * (t - decay / alpha)
    assert np.abs(exact @ weights - closed).max() < 1e-9 * closed[-1]  # the reference itself
    _, xs, vs = run(ds.Simulator(axial_config(3)))
    mean = xs[:, dofs] @ weights
    speed = vs[:, dofs] @ weights
    rate = rop0 * np.exp(-alpha * t) + WOB0 / (m * alpha) * decay
    # Newmark is exact to 2nd order here; fails while the initial acceleration of a run without
    # bit-rock omits the off-bottom bit force f_c (docs/verification.md, finding 1).
    assert np.abs(mean - closed[1:]).max() < 1e-6  # m, out of 40.8 m
    assert np.abs(speed - rate[1:]).max() < 1e-6  # m/s, out of 8.0 m/s


def test_axial_wave_error_shrinks_with_modes(axial_reference):
    _, dofs, _, weights, exact, _ = axial_reference
    elastic_ref = exact[1:, -1] - exact[1:, :] @ weights  # bit displacement minus the mean
    errors = []
    for n in (3, 6, 12, 24, 56):
        _, xs, _ = run(ds.Simulator(axial_config(n)))
        elastic = xs[:, dofs[-1]] - xs[:, dofs] @ weights
        errors.append(np.abs(elastic - elastic_ref).max())
    assert all(a > b for a, b in zip(errors[:-1], errors[1:], strict=True))
    assert errors[-1] < 0.2 * errors[0]
    assert errors[0] < 0.1 * np.abs(elastic_ref).max()


def craig_bampton_basis(model, n_elastic: int) -> np.ndarray:
    """Rigid rotation and the lowest n_elastic modes with the top θx held (torsional block)."""
    dofs = family_dofs(model, TX)
    ix = np.ix_(dofs[1:], dofs[1:])
    held = scipy.linalg.eigh(model.K[ix], model.M[ix])[1][:, :n_elastic]
    basis = np.zeros((dofs.size, n_elastic + 1))
    basis[:, 0] = 1.0
    basis[1:, 1:] = held
    return basis


def print_figures() -> None:
    """The tables of docs/verification.md (about 1 min on one core)."""
    model, dofs, x0, v0, exact, newmark = lateral_solutions()
    nodes = np.array([14, 28, 42, 49, 53])
    cols = np.searchsorted(dofs, dof(nodes, V))
    ref = exact[1:, cols]
    scale = np.abs(ref).max()
    print('lateral: max |y_sim - y_exact| / max |y_exact| at nodes', nodes.tolist())
    for n in (20, 40, 80, 158, 222):
        _, xs, _ = run(ds.Simulator(lateral_config(n)))
        print(f'  {n:4d} modes: {np.abs(xs[:, dof(nodes, V)] - ref).max() / scale:.2e}')
    print(f'  full Newmark 2 ms: {np.abs(newmark[1:, cols] - ref).max() / scale:.2e}')

    system, v, lam, fine = torsion_solutions()
    at = np.arange(1, N_SAMPLES + 1) * round(H / fine)
    print('torsion ramp: max error of bit speed (rad/s), top torque vs lambda(t), (t - dt/2)')
    print(
        f'  exact: bit speed {v[at, -1].min():.3f} .. {v[at, -1].max():.3f} rad/s, '
        f'top torque {lam[at].min():.1f} .. {lam[at].max():.1f} N m'
    )
    for n, dt in [(n, 2e-3) for n in (4, 8, 16, 32)] + [(56, 2e-3), (56, 1e-3), (56, 5e-4)]:
        got = torsion_samples(n, dt)
        shift = round(0.5 * dt / fine)  # dt/2 on the reference grid, 0 if finer than it
        late = np.abs(got[:, 1] - lam[at - shift]).max() if shift else float('nan')
        print(
            f'  {n:2d} modes dt {dt * 1e3:.1f} ms: {np.abs(got[:, 0] - v[at, -1]).max():.2e}'
            f'  {np.abs(got[:, 1] - lam[at]).max():.3g}  {late:.3g}'
        )
    print('torsion ramp, same exact integration in a reduced basis (bit speed, top torque)')
    model_t = build_model(torsion_config(4))
    for name, make in (
        ('free-free + constraint', free_free_basis),
        ('Craig-Bampton', craig_bampton_basis),
    ):
        for n in (4, 8):
            phi = make(model_t, n)
            if name.startswith('free'):
                b = phi[0]
                phi = phi @ np.column_stack([b / (b @ b), scipy.linalg.null_space(b[None, :])])
            red = LinearSystem(
                phi.T @ system.M @ phi, phi.T @ system.C @ phi, phi.T @ system.K @ phi, top=0
            )
            zr = np.zeros(n + 1)
            _, vr, lr = red.exact(zr, zr, fine, round(DURATION / fine), ramp_accel, zr)
            keep = red.K[1:, 1:], red.M[1:, 1:]
            f1 = np.sqrt(scipy.linalg.eigh(*keep, eigvals_only=True)[0]) / (2 * np.pi)
            print(
                f'  {name} {n}+1: {np.abs(vr[at] @ phi[-1] - v[at, -1]).max():.2e} rad/s  '
                f'{np.abs(lr[at] - lam[at]).max():.3g} N m, first held-top mode {f1:.4f} Hz'
            )
    ix = np.ix_(family_dofs(model_t, TX)[1:], family_dofs(model_t, TX)[1:])
    f1 = np.sqrt(scipy.linalg.eigh(model_t.K[ix], model_t.M[ix], eigvals_only=True)[0])
    print(f'  full FE first held-top mode {f1 / (2 * np.pi):.4f} Hz')

    amodel, adofs, rop0, weights, ax, av = axial_solutions()
    el_ref = ax[1:, -1] - ax[1:] @ weights
    print(
        f'axial: elastic bit displacement up to {np.abs(el_ref).max() * 1e3:.2f} mm, '
        f'bit speed up to {av[:, -1].max():.3f} m/s'
    )
    for n, dt in [(n, 2e-3) for n in (3, 6, 12, 24)] + [(56, 2e-3), (56, 1e-3), (56, 5e-4)]:
        steps = round(H / dt)
        sim = ds.Simulator(axial_config(n, dt))
        _, xs, vs = run(sim)
        el = xs[:, adofs[-1]] - xs[:, adofs] @ weights
        system = restricted(amodel, adofs, None)
        force = np.zeros(adofs.size)
        force[-1] = WOB0
        v0 = np.full(adofs.size, rop0)
        zero = np.zeros(adofs.size)
        xn, _, _ = system.newmark(zero, v0, dt, N_SAMPLES * steps, None, force)
        mean_err = np.abs(xs[:, adofs] @ weights - ax[1:] @ weights).max()
        newmark_err = np.abs(xn[steps::steps] @ weights - ax[1:] @ weights).max()
        print(
            f'  {n:2d} modes dt {dt * 1e3:.1f} ms: elastic {np.abs(el - el_ref).max():.2e} m, '
            f'rop {np.abs(vs[:, adofs[-1]] - av[1:, -1]).max():.2e} m/s, mean displacement '
            f'{mean_err:.2e} m (consistent Newmark {newmark_err:.2e})'
        )


if __name__ == '__main__':
    print_figures()
