"""The sliding-mode-trained neural network of the paper (eqs 15-25, Algorithm 1), for one axis.

Pure and deterministic: no I/O, no clock; the caller passes the sample period. numpy, which only the
seeded initial weights need, is imported when a network is built: it costs about 0.1 s, which a
flight spends while its vehicle starts (``annpd_cli.flight.fly``), not before.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from annpd_cli.control.gains import ANN_WEIGHT_INIT_MAX, ANN_XY_DEFAULT

if TYPE_CHECKING:
    import numpy as np

HIDDEN_LAYERS = ("code", "logistic")
"""The hidden-layer modes of ``SlidingModeANN`` (its docstring says what each is)."""


class SlidingModeANN:
    """One axis' ANN: u_ANN = Σ h̄_i·w_i, trained online so that u_PD → 0 (eqs 15-18, 23, 25).

    The controller applies u = u_PD − u_ANN (eq 18). Each ``update`` performs one step of
    Algorithm 1: learn (eq 25), then evaluate the output (eqs 15-17) with the new weights. How each
    ambiguity of the paper is resolved, and why (docs/controller.md, "The learning law (eqs 15-25)"):

    - **Hidden layer.** ``hidden="code"`` (default) is what the authors' ``ANN::update`` computes:
      every neuron is h_i = sat(sat(e) + sat(ė)), i.e. fixed input weights v_ji = 1 and a
      saturation to [−1, 1] as σ. All neurons are equal, so h̄_i = h_i/Σh = 1/n2 whatever the
      input (the code keeps the previous h̄, also 1/n2, when Σh = 0). Hence e and ė do not change
      u_ANN in this mode: the network is an adaptive-gain integral of sign(u_PD), which is exactly
      what was flown. ``hidden="logistic"`` is eq 17 taken literally: h_i = logistic(v_1i·sat(e) +
      v_2i·sat(ė)) with fixed v_ji ~ U[−1, 1] drawn once from the seed (the paper never updates v;
      only w and α learn, eq 25 and Algorithm 1). h_i > 0, so h̄ is always defined.
    - **Normalisation of eq 25.** The paper's Σx_j/(n2·|x|) is h̄_i written out for h_i = Σx_j
      (reading |x| as a norm gives a law that drifts one way and diverges). We use the
      canonical form of the authors' code, ẇ_i = −α·h̄_i/(h̄ᵀh̄)·sign(u_PD), which gives
      du_ANN/dt = −α·sign(u_PD) whatever h̄ (Σ h̄_i²/h̄ᵀh̄ = 1); the paper's literal factor would be
      n2 times slower. α̇ = 2γ|u_PD| as eq 25 and the code.
    - **sign(0) = 0**, as the code's ``ANN::sign``. ``boundary_layer_mps2`` > 0 replaces sign by
      sat(u_PD/φ) (off by default: the faithful law with the scaled α does not chatter visibly).
    - **Bounds (eq 21's B_W, and α).** Every weight is clipped to ±``weight_max_mps2`` (so
      |u_ANN| ≤ that) and α to [0, ``alpha_max_mps3``] after each step, as the code clips w to ±10
      and α to [0, 10]. ``alpha_leak_per_s`` > 0 adds the sibling FNN's σ-modification
      α̇ = 2γ|u_PD| − leak·α (off by default: the clip already bounds α).
    - **Integration step and time scaling.** Forward Euler with ``dt_s`` = the real time since the
      previous sample, in seconds (0 on the first sample: nothing is learnt from it). α and γ are
      continuous-time values (m/s³ and s⁻²); the authors' per-sample 1e-3 is folded into them
      (``gains.py``), so the behaviour does not depend on the sample rate.
    - **Initial weights** w_i ~ U[0, 1e-3) m/s² as the code's ``rand()``, from ``seed``.
      ``reset()`` = learn from scratch: α = α0 and the same initial weights again (same seed, same
      flight).

    u_PD, u_ANN and the weights are desired accelerations in m/s² on one NED axis; e in m, ė in m/s.
    """

    __slots__ = (
        "_alpha",
        "_alpha0",
        "_alpha_max",
        "_gamma",
        "_hidden",
        "_leak",
        "_n_hidden",
        "_phi",
        "_seed_sequence",
        "_u_ann",
        "_v1",
        "_v2",
        "_w",
        "_w_max",
        "_w_mean",
        "_w_min",
        "_w_shift",
        "_weight_max",
    )

    def __init__(
        self,
        n_hidden: int = ANN_XY_DEFAULT.n_hidden,
        alpha0: float = ANN_XY_DEFAULT.alpha0_mps3,
        gamma: float = ANN_XY_DEFAULT.gamma_per_s2,
        seed: int | np.random.SeedSequence | None = None,
        *,
        alpha_max: float = ANN_XY_DEFAULT.alpha_max_mps3,
        weight_max: float = ANN_XY_DEFAULT.weight_max_mps2,
        boundary_layer: float = ANN_XY_DEFAULT.boundary_layer_mps2,
        alpha_leak: float = ANN_XY_DEFAULT.alpha_leak_per_s,
        hidden: str = ANN_XY_DEFAULT.hidden,
    ) -> None:
        """Build the network; ``alpha0``/``alpha_max`` in m/s³, ``gamma`` in s⁻², ``weight_max``
        and ``boundary_layer`` in m/s², ``alpha_leak`` in 1/s. ``seed`` fixes the initial weights
        (and the logistic layer's v); None draws fresh entropy once, kept for ``reset()``."""
        if n_hidden < 1:
            raise ValueError(f"n_hidden must be >= 1, got {n_hidden}")
        if not 0.0 <= alpha0 <= alpha_max:
            raise ValueError(f"need 0 <= alpha0 <= alpha_max, got {alpha0}, {alpha_max}")
        if gamma < 0.0 or boundary_layer < 0.0 or alpha_leak < 0.0:
            raise ValueError("gamma, boundary_layer and alpha_leak must be >= 0")
        if weight_max < ANN_WEIGHT_INIT_MAX:
            raise ValueError(f"weight_max must be >= the initial weights' {ANN_WEIGHT_INIT_MAX}")
        if hidden not in HIDDEN_LAYERS:
            raise ValueError(f"hidden must be one of {HIDDEN_LAYERS}, got {hidden!r}")
        self._n_hidden = int(n_hidden)
        self._alpha0 = float(alpha0)
        self._gamma = float(gamma)
        self._alpha_max = float(alpha_max)
        self._weight_max = float(weight_max)
        self._phi = float(boundary_layer)
        self._leak = float(alpha_leak)
        self._hidden = hidden
        import numpy as np  # here, not at the top: see the module docstring

        self._seed_sequence = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
        # Two independent streams: the fixed hidden weights v and the initial output weights w.
        v_seed, self._seed_sequence = self._seed_sequence.spawn(2)
        v = np.random.default_rng(v_seed).uniform(-1.0, 1.0, size=(2, self._n_hidden))
        self._v1 = [float(x) for x in v[0]]
        self._v2 = [float(x) for x in v[1]]
        # Weights are w_i = _w[i] + _w_shift: in the "code" layer every weight moves by the same
        # step, so a step that clips nothing only moves the shift (O(1) instead of O(n2) per step;
        # _w_min/_w_max are the extremes of _w, to know when a clip may bite; _w_mean its mean).
        self._w: list[float] = []
        self._w_shift = 0.0
        self._w_min = 0.0
        self._w_max = 0.0
        self._w_mean = 0.0
        self._alpha = 0.0
        self._u_ann = 0.0
        self.reset()

    @property
    def weights(self) -> np.ndarray:
        """The output weights w (n_hidden,), m/s²; a read-only copy."""
        import numpy as np  # here, not at the top: see the module docstring

        w: np.ndarray = np.array(self._w) + self._w_shift  # numpy types the sum as Any
        w.flags.writeable = False
        return w

    @property
    def alpha(self) -> float:
        """The current learning rate α, m/s³."""
        return self._alpha

    @property
    def u_ann(self) -> float:
        """The last output u_ANN, m/s² (the initial weights' output before the first update)."""
        return self._u_ann

    def reset(self) -> None:
        """Learn from scratch: α = α0 and the seeded initial weights (identical on every reset)."""
        # A fresh generator from the same SeedSequence replays the same draws.
        import numpy as np  # here, not at the top: see the module docstring

        rng = np.random.default_rng(self._seed_sequence)
        self._set_weights([float(x) for x in rng.uniform(0.0, ANN_WEIGHT_INIT_MAX, self._n_hidden)])
        self._alpha = self._alpha0
        self._u_ann = self._output(self._hidden_normalised(0.0, 0.0))

    def update(self, e: float, e_dot: float, u_pd: float, dt_s: float) -> float:
        """One step of Algorithm 1; returns u_ANN in m/s².

        ``e`` = p_ref − p̂ (m), ``e_dot`` = v_ref − v̂ (m/s), ``u_pd`` the PD output (m/s²) of this
        sample, ``dt_s`` the time since the previous sample (s, ≥ 0). Inputs must be finite (the
        controllers check before calling); the state stays within its bounds for any finite input.
        """
        hbar = self._hidden_normalised(e, e_dot)
        if self._phi > 0.0:
            s = u_pd / self._phi
            sgn = min(max(s, -1.0), 1.0)
        else:
            sgn = 1.0 if u_pd > 0.0 else (-1.0 if u_pd < 0.0 else 0.0)
        alpha = self._alpha
        wm = self._weight_max
        if hbar is None:
            # "code" layer: h̄_i/(h̄ᵀh̄) = 1 for every i, so every weight moves by the same step.
            shift = self._w_shift - alpha * sgn * dt_s
            if self._w_max + shift <= wm and self._w_min + shift >= -wm:
                self._w_shift = shift
            else:
                self._set_weights([min(max(w + shift, -wm), wm) for w in self._w])
        else:
            k = -alpha * sgn * dt_s / sum(h * h for h in hbar)
            shift = self._w_shift
            self._set_weights([min(max(w + shift + k * h, -wm), wm) for w, h in zip(self._w, hbar, strict=True)])
        a = alpha + (2.0 * self._gamma * abs(u_pd) - self._leak * alpha) * dt_s
        self._alpha = min(max(a, 0.0), self._alpha_max)
        self._u_ann = self._output(hbar)
        return self._u_ann

    def _hidden_normalised(self, e: float, e_dot: float) -> list[float] | None:
        """h̄ (eqs 16-17) for the logistic layer; None for the "code" layer, where h̄ ≡ 1/n2."""
        if self._hidden == "code":
            return None
        x1 = min(max(e, -1.0), 1.0)
        x2 = min(max(e_dot, -1.0), 1.0)
        h = [1.0 / (1.0 + math.exp(-(a * x1 + b * x2))) for a, b in zip(self._v1, self._v2, strict=True)]
        total = sum(h)
        return [x / total for x in h]

    def _output(self, hbar: list[float] | None) -> float:
        """u_ANN = h̄ᵀw (eq 15)."""
        if hbar is None:
            return self._w_mean + self._w_shift
        return sum(h * w for h, w in zip(hbar, self._w, strict=True)) + self._w_shift

    def _set_weights(self, w: list[float]) -> None:
        """Store explicit weights (shift 0)."""
        self._w = w
        self._w_shift = 0.0
        self._w_min = min(w)
        self._w_max = max(w)
        self._w_mean = sum(w) / len(w)
