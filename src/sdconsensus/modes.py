"""Mode dynamics of the sampled-data consensus protocol.

Every non-consensus mode of the network obeys ``ẏ = A y + c B y(t_k)`` with
``y = [z, ż]`` and ``c = mode_parameter(variant, λ)``.  In the paper's protocol an agent
uses its own state continuously and only its neighbours' values are sampled (``c = λ``,
variants ``full`` and ``position``); in the self-sampled protocol it also uses its own
sampled state (``c = λ − 1``, variants ``self_sampled`` and ``self_sampled_position``).
This module holds the matrices ``A`` and ``B`` of every variant, the exact one-interval
map ``Φ(h)`` of a general sampled-data system ``ẏ = A y + B_d y(t_k)``, and the
consensus mode (λ = 1).

Time is in seconds throughout; ``h`` is a sampling interval length.
"""

from __future__ import annotations

import numpy as np

from sdconsensus.matexp import expm

#: the paper's protocol (own state used continuously), then the self-sampled protocol
PAPER_VARIANTS = ("full", "position")
SELF_SAMPLED_VARIANTS = ("self_sampled", "self_sampled_position")
VARIANTS = PAPER_VARIANTS + SELF_SAMPLED_VARIANTS
#: readable names of each variant: ``(label, prose name)``, the label for legends, titles
#: and tables, the prose name for running text (the article's sentences and tables)
VARIANT_LABELS = {"full": ("full", "full"),
                  "position": ("position", "position-only"),
                  "self_sampled": ("self-sampled (full)", "self-sampled"),
                  "self_sampled_position": ("self-sampled (position)",
                                            "self-sampled, position-only")}


def check_variant(variant: str) -> str:
    """``variant`` if it is one of :data:`VARIANTS`, else a one-line ``ValueError``."""
    if variant not in VARIANTS:
        raise ValueError(f"variant must be one of {', '.join(VARIANTS)}, got {variant!r}")
    return variant


def variant_label(variant: str) -> str:
    """The readable name of a variant, e.g. ``self-sampled (full)``."""
    return VARIANT_LABELS[check_variant(variant)][0]


def variant_prose_name(variant: str) -> str:
    """The name of a variant in running text, e.g. ``self-sampled, position-only``."""
    return VARIANT_LABELS[check_variant(variant)][1]


def system_matrices(kp: float, kd: float, variant: str = "full"):
    """Return ``(A, B)`` of the mode dynamics ``ẏ = A y + c B y(t_k)``.

    Parameters
    ----------
    kp, kd : float
        Proportional and derivative gains (both > 0).
    variant : {"full", "position", "self_sampled", "self_sampled_position"}
        ``full`` sends positions and velocities (``A = [[0, 1], [−kp, −kd]]``,
        ``B = [[0, 0], [kp, kd]]``); ``position`` sends positions only
        (``B' = [[0, 0], [kp, 0]]``).  ``self_sampled``: the agent's own position and
        velocity are sampled too, so nothing is fed back continuously
        (``A0 = [[0, 1], [0, 0]]``, ``K = [[0, 0], [kp, kd]]``);
        ``self_sampled_position``: positions sampled (the agent's own included), the own
        velocity damped continuously (``[[0, 1], [0, −kd]]``, ``[[0, 0], [kp, 0]]``).

    Returns
    -------
    A, B : ndarray, shape (2, 2)
    """
    check_variant(variant)
    sends_velocity = variant in ("full", "self_sampled")
    B = np.array([[0.0, 0.0], [kp, kd if sends_velocity else 0.0]])
    if variant in PAPER_VARIANTS:
        A = np.array([[0.0, 1.0], [-kp, -kd]])
    else:
        # the own position (and, for self_sampled, velocity) enters through the samples
        A = np.array([[0.0, 1.0], [0.0, 0.0 if sends_velocity else -kd]])
    return A, B


def mode_parameter(variant: str, lam):
    """The factor that multiplies ``B`` in the mode of eigenvalue ``λ``: ``ẏ = A y + c B y(t_k)``.

    ``c = λ`` for the paper's protocols; ``c = λ − 1`` for the self-sampled ones, whose
    input is ``(W − I)`` applied to the sampled states.  The map is increasing and
    affine, so an interval of λ maps to an interval of ``c`` with the same orientation;
    for the self-sampled variants ``c`` lies in ``[−2, 0]`` (not in ``[−1, 1]``), and the
    consensus mode λ = 1 has ``c = 0``.  Every caller that pairs :func:`system_matrices`
    with an eigenvalue goes through this function (``lam`` may be an array).
    """
    check_variant(variant)
    return lam - 1.0 if variant in SELF_SAMPLED_VARIANTS else lam


def sampled_generator(A, Bd):
    """``[[A, B_d], [0, 0]]``: its exponential at ``h`` is ``[[e^{Ah}, Γ(h)B_d], [0, I]]``."""
    A = np.asarray(A, dtype=float)
    m = A.shape[0]
    M = np.zeros((2 * m, 2 * m))
    M[:m, :m] = A
    M[:m, m:] = np.asarray(Bd, dtype=float)
    return M


def interval_map(A, Bd, h):
    """Exact state map of ``ẏ = A y + B_d y(t_k)`` over an interval of length ``h``.

    ``y(t_k + h) = Φ(h) y(t_k)`` with ``Φ(h) = e^{Ah} + Γ(h) B_d`` and
    ``Γ(h) = ∫_0^h e^{As} ds``, read off one matrix exponential of the block
    matrix ``[[A, B_d], [0, 0]] h``.

    Parameters
    ----------
    A, Bd : array_like, shape (m, m)
    h : float or array_like, shape (k,)
        Interval length(s) in seconds, ``h >= 0``.

    Returns
    -------
    ndarray, shape (m, m) for scalar ``h``, else (k, m, m)
    """
    m = np.asarray(A).shape[0]
    h_arr = np.asarray(h, dtype=float)
    E = expm(h_arr.reshape(-1, 1, 1) * sampled_generator(A, Bd))
    Phi = E[:, :m, :m] + E[:, :m, m:]
    return Phi[0] if h_arr.ndim == 0 else Phi


def consensus_mode_map(kp: float, kd: float, variant: str, h):
    """``(μ(h), β(h))`` of the consensus mode: ``Φ(h) = [[1, μ], [0, β]]`` at λ = 1.

    Computed from the exact interval map at the factor ``mode_parameter(variant, 1)``
    (no closed form is trusted here); :func:`beta_closed_form` gives the paper's
    expressions for comparison.  For ``self_sampled`` the factor is 0 and
    ``Φ(h) = [[1, h], [0, 1]]`` (the weighted average moves at a constant velocity);
    for ``self_sampled_position`` ``μ = (1 − e^{−k_d h})/k_d`` and ``β = e^{−k_d h}``.
    """
    A, B = system_matrices(kp, kd, variant)
    Phi = interval_map(A, mode_parameter(variant, 1.0) * B, h)
    return Phi[..., 0, 1], Phi[..., 1, 1]


def beta_closed_form(kp: float, kd: float, h):
    """β(h) of the full protocol's consensus mode from the characteristic roots.

    With ``s_{1,2} = -kd/2 ± sqrt(kd²/4 - kp)`` the velocity of the consensus mode
    obeys ``ż(t_k + h) = β(h) ż(t_k)`` where ``β`` solves ``z̈ + kd ż + kp z = kd ż_k +
    kp z_k`` with ``ż(0) = ż_k``.  Written here in real arithmetic for the three
    cases σ = kd²/4 − kp > 0, = 0, < 0 (an independent derivation used to audit the
    paper's Lemma 1 and Appendix A).
    """
    h = np.asarray(h, dtype=float)
    nu = kd / 2.0
    sigma = kd * kd / 4.0 - kp
    # w = ż obeys ẅ + kd ẇ + kp w = 0 with w(0) = ż_k and ẇ(0) = z̈(t_k) = 0,
    # because the held input cancels the state feedback at the sampling instant.
    if sigma > 0:
        w = np.sqrt(sigma)
        return np.exp(-nu * h) * (np.cosh(w * h) + nu / w * np.sinh(w * h))
    if sigma == 0:
        return np.exp(-nu * h) * (1.0 + nu * h)
    w = np.sqrt(-sigma)
    return np.exp(-nu * h) * (np.cos(w * h) + nu / w * np.sin(w * h))


def distinct_modes(eigenvalues, tol: float = 1e-9):
    """Distinct non-consensus eigenvalues λ_2..λ_n, largest first, with multiplicities.

    Parameters
    ----------
    eigenvalues : array_like, shape (n,)
        All eigenvalues of ``W`` including λ_1 = 1.
    tol : float
        Eigenvalues closer than ``tol`` are one mode (one certificate).

    Returns
    -------
    lambdas : ndarray, shape (k,)
    multiplicity : ndarray of int, shape (k,)
    """
    lam = np.sort(np.asarray(eigenvalues, dtype=float))[::-1][1:]
    out, mult = [], []
    for x in lam:
        if out and abs(out[-1] - x) <= tol:
            mult[-1] += 1
        else:
            out.append(float(x))
            mult.append(1)
    return np.array(out), np.array(mult, dtype=int)
