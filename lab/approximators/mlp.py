"""A one-hidden-layer perceptron, f̂(x) = w₂ᵀ σ(W₁ x̃ + b₁) + b₂ (σ = tanh, or ReLU), trained by Levenberg–Marquardt.

Inputs are scaled to [−1, 1] over the box and the target is standardized. Each epoch
is one damped Gauss–Newton step, (JᵀJ + μI) Δw = −Jᵀe, with μ divided by 10 after a step
that lowers the error and multiplied by 10 otherwise (MATLAB's `trainlm`, which the
lecture's example uses). Source: Buşoniu, lecture notes Part II; Hagan & Menhaj (1994).
"""

import numpy as np


class MLP:
    """A one-hidden-layer perceptron regressor (tanh or ReLU) on the box scaled to [-1, 1], trained by
    Levenberg-Marquardt on the standardized targets (see the module)."""
    kind = "mlp"
    theta = None  # a nonlinear regressor has no linear weights θ (the lesson shows its values)

    def __init__(self, low, high, hidden: int = 10, epochs: int = 500, seed: int = 0, activation: str = "tanh"):
        if activation not in ("tanh", "relu"):
            raise ValueError(f"activation: tanh or relu, not {activation!r}")
        self.low, self.high = np.asarray(low, float), np.asarray(high, float)
        self.hidden, self.epochs, self.seed = int(hidden), int(epochs), int(seed)
        self.activation = activation

    def _unpack(self, w):
        h, d = self.hidden, self.low.size
        W1 = w[: h * d].reshape(h, d)
        b1 = w[h * d : h * d + h]
        w2 = w[h * d + h : h * d + 2 * h]
        return W1, b1, w2, w[-1]

    def _scale(self, x):
        return 2 * (np.atleast_2d(x) - self.low) / (self.high - self.low) - 1

    def _forward(self, w, s):
        W1, b1, w2, b2 = self._unpack(w)
        z = s @ W1.T + b1
        a = np.tanh(z) if self.activation == "tanh" else np.maximum(z, 0.0)
        return a @ w2 + b2, a

    def _jacobian(self, w, s, a):
        _, _, w2, _ = self._unpack(w)
        da = ((1 - a**2) if self.activation == "tanh" else (a > 0)) * w2  # ∂y/∂(pre-activation), (N, h)
        dW1 = (da[:, :, None] * s[:, None, :]).reshape(len(s), -1)
        return np.concatenate([dW1, da, a, np.ones((len(s), 1))], axis=1)

    def fit(self, x: np.ndarray, y: np.ndarray) -> "MLP":
        """Train the weights on (x, y) for `epochs` Levenberg-Marquardt steps from a seeded start; the loss per epoch
        is kept in `loss`."""
        rng = np.random.default_rng(self.seed)
        s = self._scale(x)
        self.y_mean, self.y_std = float(np.mean(y)), float(np.std(y)) or 1.0
        t = (y - self.y_mean) / self.y_std
        n_w = self.hidden * (self.low.size + 2) + 1
        w = rng.uniform(-1, 1, n_w)
        mu = 1e-3
        f, a = self._forward(w, s)
        err = np.sum((f - t) ** 2)
        self.loss = [err / len(t)]
        for _ in range(self.epochs):
            J = self._jacobian(w, s, a)
            g, H = J.T @ (f - t), J.T @ J
            while mu < 1e10:
                w_try = w - np.linalg.solve(H + mu * np.eye(n_w), g)
                f_try, a_try = self._forward(w_try, s)
                err_try = np.sum((f_try - t) ** 2)
                if err_try < err:
                    w, f, a, err, mu = w_try, f_try, a_try, err_try, max(mu / 10, 1e-12)
                    break
                mu *= 10
            self.loss.append(err / len(t))
        self.w = w
        return self

    def __call__(self, x: np.ndarray) -> np.ndarray:
        return self._forward(self.w, self._scale(x))[0] * self.y_std + self.y_mean
