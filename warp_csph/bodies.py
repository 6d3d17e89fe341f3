"""Rigid bodies made of particles: walls, obstacles and free bodies (scene.Body), SI units.

Host-side state per body (a few numbers; there are few bodies): centre X [m] (relative to the model
origin), rotation R, velocity V [m/s], angular velocity omega [rad/s], and for a free body its mass M [kg]
and body-frame inertia I [kg m^2] (per unit depth in 2D: kg/m, kg m). Each step the contact pass leaves
every body particle's reaction in dv; ``passes.body_sums`` reduces them to the body force F and torque T
about X; the body is advanced with the same Heun stages as the fluid,
    V1 = V0 + dt (F0 / M + g),  omega1 = omega0 + dt I_w^{-1} (T0 - omega0 x I_w omega0),  X1 = X0 + dt V0,
    R1 = exp(dt omega0) R0,     then the averages of both stages,
or with its leapfrog (``leapfrog_open`` / ``leapfrog_close``: drift to the step's end with the kept rates,
one evaluation there, closing kick with the mean of the two rates),
and ``passes.body_place`` puts its particles at X + R offset with velocity V + omega x (R offset).
'fixed' bodies never move (nothing is launched for them); 'prescribed' ones move with their constant V
and omega. Where every body is fixed nothing is integrated, so the sums stay on the device (no read-back
inside a step: such scenes run as captured graphs, batched) and ``force`` / ``torque`` read them when asked.
"""

import numpy as np
import warp as wp

FIXED, PRESCRIBED, FREE = 0, 1, 2
_MOTION = {"fixed": FIXED, "prescribed": PRESCRIBED, "free": FREE}


def rotation(theta: np.ndarray) -> np.ndarray:
    """Rotation matrix exp([theta]x) of the rotation vector theta [rad] (Rodrigues)."""
    angle = float(np.linalg.norm(theta))
    if angle < 1e-300:
        return np.eye(3)
    k = theta / angle
    kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + np.sin(angle) * kx + (1.0 - np.cos(angle)) * (kx @ kx)


class RigidBodies:
    """The bodies of one model: host state, device arrays, force sums and Heun stages."""

    def __init__(self, bodies: list, arrays: dict, origin: np.ndarray, device, scalar, vec3, mat33):
        self.names = [b.name for b in bodies]
        self.motion = np.array([_MOTION[b.motion] for b in bodies], dtype=np.int32)
        n = len(bodies)
        x = arrays["x"] - origin
        vol = arrays["m"] / arrays["rho"]
        ids = arrays["body"]
        self.X = np.zeros((n, 3))
        self.V = np.array([b.velocity for b in bodies], dtype=np.float64).reshape(n, 3)
        self.W = np.array([b.omega for b in bodies], dtype=np.float64).reshape(n, 3)
        self.R = np.tile(np.eye(3), (n, 1, 1))
        self.M = np.zeros(n)
        self.I = np.zeros((n, 3, 3))
        for k, b in enumerate(bodies):
            sel = ids == k
            if b.center is not None:
                c = np.zeros(3)
                c[: len(b.center)] = np.asarray(b.center, dtype=np.float64)
                self.X[k] = c - origin
            else:
                self.X[k] = x[sel].mean(axis=0)
            if b.motion == "free":
                r = x[sel] - self.X[k]
                mass = b.density * vol[sel]
                self.M[k] = mass.sum() if b.mass is None else float(b.mass)
                self.I[k] = np.einsum("n,nij->ij", mass, np.einsum("ni,ni->n", r, r)[:, None, None] * np.eye(3)
                                      - np.einsum("ni,nj->nij", r, r))
                if b.inertia is not None:
                    self.I[k] = np.diag(np.asarray(b.inertia, dtype=np.float64))
        self.offset = np.where((ids >= 0)[:, None], x - self.X[np.maximum(ids, 0)], 0.0)
        self._dev = device
        self._types = (scalar, vec3, mat33)
        self.no_slip = wp.array(np.array([int(b.no_slip) for b in bodies] or [0], dtype=np.int32), dtype=int, device=device)
        # per-stage device sums (force, torque) of the two Heun stages
        self._stage = [tuple(wp.zeros(max(n, 1), dtype=vec3, device=device) for _ in range(2)) for _ in range(2)]
        self._zero = wp.zeros(max(n, 1), dtype=vec3, device=device)
        self._host = [np.zeros((n, 3)), np.zeros((n, 3))]  # moving bodies' mean force, torque of the step
        self._upload()

    @property
    def n(self) -> int:
        return len(self.names)

    @property
    def moving(self) -> bool:
        """Some body is not fixed (its particles must be placed every stage)."""
        return bool(np.any(self.motion != FIXED))

    def particle_velocities(self, ids: np.ndarray) -> np.ndarray:
        """Initial velocities [n, 3] of body particles (zero rows for fluid particles)."""
        b = np.maximum(ids, 0)
        v = self.V[b] + np.cross(self.W[b], self.offset)
        return np.where((ids >= 0)[:, None], v, 0.0)

    def _upload(self):
        scalar, vec3, mat33 = self._types
        dev = self._dev
        self.d_center = wp.array(self.X if self.n else np.zeros((1, 3)), dtype=vec3, device=dev)
        self.d_rot = wp.array(self.R if self.n else np.eye(3)[None], dtype=mat33, device=dev)
        self.d_vel = wp.array(self.V if self.n else np.zeros((1, 3)), dtype=vec3, device=dev)
        self.d_omega = wp.array(self.W if self.n else np.zeros((1, 3)), dtype=vec3, device=dev)

    def sums(self, kernels, state, dv, period, ctrl, stage: int = 0):
        """Force [N] and torque [N m] on every body from the contact pass's ``dv`` (zeroes the body rows)
        into the device sums of Heun ``stage`` (0, 1; stage 0 fills both, so that one evaluation alone reads
        as its own mean; 2: a leapfrog step's evaluation, whose mean with the previous one closes the step's
        kick); a step halted in the control block ``ctrl`` leaves them. Moving bodies read them
        back: (force, torque) on the host; where all are fixed they stay on the device (launches only,
        capturable) and None is returned."""
        n, dev = max(self.n, 1), self._dev
        if stage == 2:  # leapfrog: the previous evaluation's sums become stage 0, the new ones stage 1
            wp.launch(kernels.body_assign, n, [ctrl, *self._stage[1], *self._stage[0]], device=dev)
        f, t = self._stage[min(stage, 1)]
        wp.launch(kernels.body_assign, n, [ctrl, self._zero, self._zero, f, t], device=dev)
        wp.launch(kernels.body_sums, state.n, [ctrl, state.body, state.x, state.m, self.d_center, period, dv, f, t],
                  device=dev)
        if stage == 0:
            wp.launch(kernels.body_assign, n, [ctrl, f, t, *self._stage[1]], device=dev)
        if not self.moving:
            return None
        return self._read(f), self._read(t)

    def _read(self, a) -> np.ndarray:
        return a.numpy()[: self.n].astype(np.float64)

    def stage_sum(self, which: int) -> np.ndarray:
        """Force [N] (which = 0) or torque [N m] (1) of the latest evaluated stage, on the host."""
        return self._read(self._stage[1][which])

    def _get(self, which: int) -> np.ndarray:
        """The latest step's mean force (0) or torque (1): the host value of moving bodies, else the mean of
        the two device stages."""
        if self.moving:
            return self._host[which]
        return 0.5 * (self._read(self._stage[0][which]) + self._read(self._stage[1][which]))

    def _set(self, which: int, value):
        """Host value of the mean force (0) or torque (1); for fixed bodies both device stages hold it, so
        it reads back until the next evaluation (a restart)."""
        value = np.asarray(value, dtype=np.float64).reshape(self.n, 3)
        self._host[which] = value
        if not self.moving and self.n:
            src = wp.array(value, dtype=self._types[1], device=self._dev)
            for stage in self._stage:
                wp.copy(stage[which], src)

    force = property(lambda self: self._get(0), lambda self, value: self._set(0, value),
                     doc="The latest step's mean contact force on every body [N] (2D: N/m), shape (n, 3).")
    torque = property(lambda self: self._get(1), lambda self, value: self._set(1, value),
                      doc="The latest step's mean contact torque about each body's centre [N m] (2D: N), shape (n, 3).")

    def _advance(self, dt, v_rate, w_rate, v_move, w_move, base):
        X0, V0, W0, R0 = base
        free = self.motion == FREE
        moving = self.motion != FIXED
        for k in np.nonzero(moving)[0]:
            self.X[k] = X0[k] + dt * v_move[k]
            self.R[k] = rotation(dt * w_move[k]) @ R0[k]
            if free[k]:
                self.V[k] = V0[k] + dt * v_rate[k]
                self.W[k] = W0[k] + dt * w_rate[k]

    def _rates(self, force, torque, gravity):
        v_rate = np.zeros_like(self.V)
        w_rate = np.zeros_like(self.W)
        for k in np.nonzero(self.motion == FREE)[0]:
            v_rate[k] = force[k] / self.M[k] + gravity
            iw = self.R[k] @ self.I[k] @ self.R[k].T
            active = np.abs(np.diag(iw)) > 0.0  # a 2D body rotates about z only
            rhs = torque[k] - np.cross(self.W[k], iw @ self.W[k])
            w = np.zeros(3)
            sub = np.ix_(active, active)
            w[active] = np.linalg.solve(iw[sub], rhs[active])
            w_rate[k] = w
        return v_rate, w_rate

    def _open(self, dt: float, force, torque, gravity, kick: float):
        """A step's first move with the rates a0 of (force, torque): V, omega to V0 + dt a0, and the pose along
        the drift velocities V0 + kick dt a0, omega0 + kick dt alpha0 (kept for the step's close)."""
        self._base = (self.X.copy(), self.V.copy(), self.W.copy(), self.R.copy())
        self._rate0 = self._rates(force, torque, gravity)
        self._host = [force, torque]
        self._drift = (self._base[1] + kick * dt * self._rate0[0], self._base[2] + kick * dt * self._rate0[1])
        self._advance(dt, *self._rate0, *self._drift, self._base)
        self._upload()

    def predict(self, dt: float, force, torque, gravity):
        """Heun stage 1 from the forces at the start of the step (X1 = X0 + dt V0)."""
        self._open(dt, force, torque, gravity, 0.0)

    def correct(self, dt: float, force, torque, gravity):
        """Heun stage 2: the average of the two stages' rates; the step's mean force is kept for reports."""
        v1, w1 = self.V.copy(), self.W.copy()
        rate1 = self._rates(force, torque, gravity)
        v_rate = 0.5 * (self._rate0[0] + rate1[0])
        w_rate = 0.5 * (self._rate0[1] + rate1[1])
        X0, V0, W0, R0 = self._base
        self._advance(dt, v_rate, w_rate, 0.5 * (V0 + v1), 0.5 * (W0 + w1), self._base)
        self._host = [0.5 * (self._host[0] + force), 0.5 * (self._host[1] + torque)]
        self._upload()

    def leapfrog_open(self, dt: float, force, torque, gravity):
        """Leapfrog opening, as the fluid's (passes.leapfrog_open): with the rates a0 of the previous
        evaluation's force and torque, X = X0 + dt (V0 + dt/2 a0), R = exp(dt (omega0 + dt/2 alpha0)) R0 (the
        step's final pose) and V, omega predicted to the step's end, V0 + dt a0, for its one evaluation."""
        self._open(dt, force, torque, gravity, 0.5)

    def leapfrog_close(self, dt: float, force, torque, gravity):
        """Leapfrog closing kick: V = V0 + dt (a0 + a1) / 2 (omega alike) with a1 from this evaluation's force
        and torque; the pose stays where the opening drift put it. The step's mean force is kept for reports."""
        rate1 = self._rates(force, torque, gravity)
        v_rate = 0.5 * (self._rate0[0] + rate1[0])
        w_rate = 0.5 * (self._rate0[1] + rate1[1])
        self._advance(dt, v_rate, w_rate, *self._drift, self._base)
        self._host = [0.5 * (self._host[0] + force), 0.5 * (self._host[1] + torque)]
        self._upload()

    def place(self, kernels, state, period):
        """Put moving bodies' particles at their rigid positions and velocities."""
        if not self.moving:
            return
        wp.launch(kernels.body_place, state.n, [state.body, state.offset, state.normal0, self.d_center, self.d_rot,
                                                self.d_vel, self.d_omega, period, state.x, state.v, state.normal],
                  device=self._dev)

