"""TSK elliptic type-2 fuzzy brain-imitated neural network (TET2FNN) of paper 003.

docs/controllers/decoupled_smc.md §6-§7 (the memberships: docs/controllers/fuzzy_systems.md
§7). Shapes are explicit: ``n_p`` inputs, ``n_q`` sets per input, ``n_k`` outputs; one
forward pass and one gradient cost O(n_k n_p n_q). The "firing units" are the
individual (p, q) memberships, summed over p and q with no
rule product, exactly as the printed amygdala/orbitofrontal formulas.

Forward pass, with ``A`` the inputs (each clipped to [-1, 1] by the caller)::

    Theta_pq = (A_p - m_pq) / v_pq
    mu_up_pq = (1 - |Theta|^lam_up)^(1/lam_up),  mu_lo_pq = (1 - |Theta|^lam_lo)^(1/lam_lo)   (0 outside |Theta| < 1)
    Z_up = (A_p - b_pq) / a_up_pq,  Z_lo = (A_p - b_pq) / a_lo_pq,   psi(z) = z exp(-z^2/2)
    V_pqk = psi(Z) omega_qk (sensory),  W_pqk = psi(Z) chi_qk (emotional), per branch
    alpha_k = (sum mu_lo V_lo / S_lo + sum mu_up V_up / S_up) / 2,   S = sum_pq mu
    o_k     = (sum mu_lo W_lo / S_lo + sum mu_up W_up / S_up) / 2
    u_k     = alpha_k - o_k

``u`` depends on ``omega`` and ``chi`` only through ``omega - chi`` (a property of the
printed network, decoupled_smc.md §6.4): their gradients are equal and opposite.

Learning (decoupled_smc.md §7): gradient descent on ``1/2 sum_k s_k^2`` with ``ds/du`` replaced
by its sign ``sigma_u``: ``theta <- theta - eta s sigma_u du/dtheta`` for every group,
with the gradients derived from this forward pass (the printed rules contain a
sigmoid factor of a network that has no sigmoid, and copies of the wavelet rules
for the exponents; they are not used). Batch-first: every parameter may carry a
leading batch shape.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from .._arrays import matvec

GROUPS = ("m", "v", "lam_up", "lam_lo", "b", "a_up", "a_lo", "omega", "chi")
_T_FLOOR, _GAP_FLOOR = 1e-9, 1e-12


@dataclass
class TET2FNNParameters:
    """The network's parameters: ``(…, n_p, n_q)`` for the sets and wavelets, ``(…, n_q, n_k)`` for the weights."""

    m: np.ndarray  # centres of the elliptic sets
    v: np.ndarray  # half-widths of their supports
    lam_up: np.ndarray  # exponents of the upper memberships (lam_up >= lam_lo)
    lam_lo: np.ndarray  # exponents of the lower memberships
    b: np.ndarray  # wavelet translations
    a_up: np.ndarray  # wavelet dilations of the upper branch
    a_lo: np.ndarray  # wavelet dilations of the lower branch
    omega: np.ndarray  # sensory (amygdala) weights
    chi: np.ndarray  # emotional (orbitofrontal) weights

    def copy(self) -> "TET2FNNParameters":
        return TET2FNNParameters(*(np.array(getattr(self, f.name), dtype=float) for f in fields(self)))

    @property
    def shape(self) -> tuple[int, int, int]:
        return self.m.shape[-2], self.m.shape[-1], self.omega.shape[-1]


def _sum_units(a):
    """Sum over every (p, q) unit, as one sum along a contiguous axis (same order in a batch as alone)."""
    return a.reshape(a.shape[:-2] + (-1,)).sum(axis=-1)


def _psi(z):
    return z * np.exp(-0.5 * z * z)


def _psi_prime(z):
    return (1.0 - z * z) * np.exp(-0.5 * z * z)


def elliptic(theta, lam):
    """Elliptic membership ``(1 - |Theta|^lam)^(1/lam)`` inside ``|Theta| < 1``, else 0.

    ``lam = 1`` is a triangle, ``lam = 2`` a semicircle, ``lam -> inf`` a box; the value
    grows with ``lam``, so an upper membership needs ``lam_up >= lam_lo`` (fuzzy_systems.md §7).
    """
    t = np.abs(theta)
    inside = t < 1.0
    gap = np.where(inside, 1.0 - np.where(inside, t, 0.0) ** lam, 1.0)
    return np.where(inside, gap ** (1.0 / lam), 0.0)


def _elliptic_derivatives(theta, lam, mu):
    """``d mu / d Theta`` and ``d mu / d lam`` (fuzzy_systems.md §7), zero outside the support."""
    t = np.abs(theta)
    inside = t < 1.0
    tc = np.clip(t, _T_FLOOR, 1.0)
    t_lam = tc**lam
    gap = np.maximum(1.0 - t_lam, _GAP_FLOOR)
    d_theta = -np.sign(theta) * tc ** (lam - 1.0) * gap ** (1.0 / lam - 1.0)
    d_lam = mu * (-np.log(gap) / lam**2 - t_lam * np.log(tc) / (lam * gap))
    return np.where(inside, d_theta, 0.0), np.where(inside, d_lam, 0.0)


@dataclass
class Forward:
    """Intermediate values of one forward pass, kept for the gradients."""

    A: np.ndarray
    theta: np.ndarray
    mu_up: np.ndarray
    mu_lo: np.ndarray
    z_up: np.ndarray
    z_lo: np.ndarray
    S_up: np.ndarray
    S_lo: np.ndarray
    u: np.ndarray


class TET2FNN:
    """The network: ``forward(A) -> u``, ``gradients(g) -> d(g . u)/d theta``, ``learn(...)``."""

    def __init__(self, parameters: TET2FNNParameters, clamp: bool = True):
        self.initial = parameters.copy()
        self.p = parameters.copy()
        self.clamp = clamp
        self.last: Forward | None = None

    def reset(self, batch_shape=()) -> None:
        self.p = TET2FNNParameters(*(
            np.broadcast_to(getattr(self.initial, f.name), tuple(batch_shape) + getattr(self.initial, f.name).shape[-2:]).copy()
            for f in fields(self.initial)))

    def forward(self, A) -> np.ndarray:
        """``u`` (``(…, n_k)``) for inputs ``A`` (``(…, n_p)``)."""
        p = self.p
        A = np.asarray(A, dtype=float)[..., :, None]  # (…, n_p, 1) against (…, n_p, n_q)
        theta = (A - p.m) / p.v
        mu_up, mu_lo = elliptic(theta, p.lam_up), elliptic(theta, p.lam_lo)
        z_up, z_lo = (A - p.b) / p.a_up, (A - p.b) / p.a_lo
        S_up, S_lo = _sum_units(mu_up), _sum_units(mu_lo)
        w = p.omega - p.chi  # u depends on the weights only through this difference
        u = 0.5 * (self._branch(mu_up, _psi(z_up), S_up, w) + self._branch(mu_lo, _psi(z_lo), S_lo, w))
        self.last = Forward(A[..., 0], theta, mu_up, mu_lo, z_up, z_lo, S_up, S_lo, u)
        return u

    @staticmethod
    def _safe_inverse(S):
        """``1/S``, and 0 where no unit fires: that branch then contributes nothing (decoupled_smc.md §6.4)."""
        return np.where(S > 0, 1.0 / np.where(S > 0, S, 1.0), 0.0)

    def _branch(self, mu, psi, S, w):
        # sum_pq mu_pq psi_pq w_qk / S  ->  (…, n_k)
        per_set = (mu * psi).sum(axis=-2)  # (…, n_q)
        return matvec(np.swapaxes(w, -1, -2), per_set) * self._safe_inverse(S)[..., None]

    def gradients(self, g=None) -> dict[str, np.ndarray]:
        """Gradients of ``sum_k g_k u_k`` with respect to every parameter group (§7.2), at the last forward pass.

        A vector-Jacobian product: one pass for any number of outputs.
        """
        f, p = self.last, self.p
        g = np.broadcast_to(np.ones(f.u.shape[-1]) if g is None else np.asarray(g, dtype=float), f.u.shape)
        wg = matvec(p.omega - p.chi, g)[..., None, :]  # sum_k w_qk g_k, as (…, 1, n_q)
        branch = {}
        for key, mu, z, lam, S in (("up", f.mu_up, f.z_up, p.lam_up, f.S_up), ("lo", f.mu_lo, f.z_lo, p.lam_lo, f.S_lo)):
            inverse = self._safe_inverse(S)[..., None, None]
            psi = _psi(z)
            mean = _sum_units(mu * psi * wg)[..., None, None] * inverse  # g . Y of this branch
            d_mu = 0.5 * (psi * wg - mean) * inverse  # d(g.u)/d mu_pq = (psi w g - g.Y) / (2 S)
            d_theta, d_lam = _elliptic_derivatives(f.theta, lam, mu)
            branch[key] = {
                "through_theta": d_mu * d_theta,
                "lam": d_mu * d_lam,
                "wavelet": 0.5 * mu * wg * _psi_prime(z) * inverse,  # d(g.u)/dZ_pq
                "unit": mu * psi * inverse,
            }
        up, lo = branch["up"], branch["lo"]
        through_theta = up["through_theta"] + lo["through_theta"]
        unit = 0.5 * (up["unit"] + lo["unit"]).sum(axis=-2)  # (…, n_q)
        omega = unit[..., :, None] * g[..., None, :]
        return {
            "m": through_theta * (-1.0 / p.v),  # dTheta/dm = -1/v
            "v": through_theta * (-f.theta / p.v),  # dTheta/dv = -Theta/v
            "lam_up": up["lam"],
            "lam_lo": lo["lam"],
            "b": up["wavelet"] * (-1.0 / p.a_up) + lo["wavelet"] * (-1.0 / p.a_lo),
            "a_up": up["wavelet"] * (-f.z_up / p.a_up),
            "a_lo": lo["wavelet"] * (-f.z_lo / p.a_lo),
            "omega": omega,
            "chi": -omega,
        }

    def learn(self, s, rates: dict[str, float], sign_of_ds_du: float = -1.0) -> None:
        """One gradient step on ``1/2 s^2``: ``theta <- theta - eta s sign(ds/du) du/dtheta`` (§7.1)."""
        g = np.broadcast_to(np.asarray(s, dtype=float)[..., None] * sign_of_ds_du, self.last.u.shape)
        grads = self.gradients(g)
        for name in GROUPS:
            setattr(self.p, name, getattr(self.p, name) - rates[name] * grads[name])
        if self.clamp:
            self.apply_bounds()

    def apply_bounds(self) -> None:
        """The bounds of decoupled_smc.md §7.3: without them large rates drive the centres to |m| ~ 100."""
        p = self.p
        p.lam_lo = np.clip(p.lam_lo, 0.3, 5.0)
        p.lam_up = np.clip(p.lam_up, p.lam_lo, 10.0)
        p.v = np.clip(p.v, 0.05, 2.0)
        p.a_up = np.maximum(p.a_up, 0.05)
        p.a_lo = np.maximum(p.a_lo, 0.05)
        p.m = np.clip(p.m, -1.5, 1.5)


def preset(name: str, n_p: int = 3, n_q: int = 5, n_k: int = 1) -> TET2FNNParameters:
    """The two parameter sets of decoupled_smc.md §6.5: ``normalized`` (project default) and ``paper_table2``."""
    full = lambda value, shape=(n_p, n_q): np.full(shape, float(value))  # noqa: E731
    if name == "normalized":
        centres = np.broadcast_to(np.linspace(-1.0, 1.0, n_q), (n_p, n_q)).copy()
        return TET2FNNParameters(m=centres, v=full(0.75), lam_up=full(2.0), lam_lo=full(1.0), b=centres.copy(),
                                 a_up=full(0.6), a_lo=full(0.4), omega=full(0.005, (n_q, n_k)),
                                 chi=full(0.005, (n_q, n_k)))
    if name == "paper_table2":
        # Table 2 as printed: every set at 0.1 with support +-0.05 and exponents 0.01 / 0.005
        # (mu ~ 1e-216 at |Theta| = 0.5): kept so that this can be shown (decoupled_smc.md §6.5).
        return TET2FNNParameters(m=full(0.1), v=full(0.05), lam_up=full(0.01), lam_lo=full(0.005), b=full(0.01),
                                 a_up=full(0.05), a_lo=full(0.02), omega=full(0.005, (n_q, n_k)),
                                 chi=full(0.005, (n_q, n_k)))
    raise ValueError(f"unknown TET2FNN preset {name!r}; expected normalized or paper_table2")
