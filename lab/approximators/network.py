"""A small multilayer perceptron and its trainers, in numpy: the Q-networks of NFQ and DQN.

    a₀ = x,    a_l = σ(W_l a_{l−1} + b_l)  (l < L),    f(x) = σ_out(W_L a_{L−1} + b_L),

with σ = tanh or ReLU and σ_out = identity or the logistic sigmoid. The weights live in one flat vector `w`
(the trainers update it in place); `gradient` back-propagates ∂loss/∂f through the layers. Trainers: Rprop
(Riedmiller & Braun 1993, the iRprop⁻ variant: full-batch, step sizes from gradient signs, NFQ's choice) and
Adam (Kingma & Ba 2015: mini-batches, DQN's). At the sizes of the course (a few hundred weights) numpy is enough;
no deep-learning library is needed.
"""

import numpy as np

ACTIVATIONS = ("tanh", "relu")
OUTPUTS = ("linear", "sigmoid")


class Network:
    """The perceptron with layer sizes `sizes` (inputs first), Glorot-uniform weights and zero biases."""

    def __init__(self, sizes, rng: np.random.Generator, hidden: str = "tanh", output: str = "linear",
                 dtype=np.float64):
        """`dtype=np.float32` halves the cost of large batches (NFQ refits ~10⁵ rows; tanh is most of it)."""
        if hidden not in ACTIVATIONS or output not in OUTPUTS:
            raise ValueError(f"hidden: one of {ACTIVATIONS}, output: one of {OUTPUTS} (got {hidden!r}, {output!r})")
        self.sizes, self.hidden, self.output = tuple(int(s) for s in sizes), hidden, output
        shapes = list(zip(self.sizes[1:], self.sizes[:-1], strict=True))
        self.w = np.zeros(sum(o * i + o for o, i in shapes), dtype)
        self.layers, at = [], 0  # views (W_l, b_l) into w
        for o, i in shapes:
            W, b = self.w[at : at + o * i].reshape(o, i), self.w[at + o * i : at + o * i + o]
            limit = np.sqrt(6.0 / (i + o))
            W[:] = rng.uniform(-limit, limit, (o, i))
            self.layers.append((W, b))
            at += o * i + o

    def copy(self) -> "Network":
        """A network with the same shape and a copy of the weights (DQN's target network)."""
        twin = object.__new__(Network)
        twin.sizes, twin.hidden, twin.output = self.sizes, self.hidden, self.output
        twin.w, twin.layers, at = self.w.copy(), [], 0
        for W, b in self.layers:
            o, i = W.shape
            twin.layers.append((twin.w[at : at + o * i].reshape(o, i), twin.w[at + o * i : at + o * i + o]))
            at += o * i + o
        return twin

    def load(self, other: "Network") -> None:
        """Copy another network's weights into this one (a target network's update)."""
        self.w[:] = other.w

    def forward(self, x: np.ndarray) -> tuple[np.ndarray, list[np.ndarray]]:
        """f(x) for rows x (N, d_in) → (N, d_out), and the activations back-propagation needs."""
        acts = [np.asarray(x, self.w.dtype)]
        for l, (W, b) in enumerate(self.layers):
            z = acts[-1] @ W.T + b
            if l < len(self.layers) - 1:
                acts.append(np.tanh(z) if self.hidden == "tanh" else np.maximum(z, 0.0))
            else:
                acts.append(z if self.output == "linear" else 1.0 / (1.0 + np.exp(-np.clip(z, -60, 60))))
        return acts[-1], acts

    def __call__(self, x: np.ndarray) -> np.ndarray:
        return self.forward(x)[0]

    def gradient(self, acts: list[np.ndarray], d_out: np.ndarray) -> np.ndarray:
        """∂loss/∂w (flat, as w) from the activations of `forward` and ∂loss/∂f (N, d_out)."""
        grad = np.empty_like(self.w)
        at = len(grad)
        out = acts[-1]
        delta = d_out if self.output == "linear" else d_out * out * (1 - out)  # ∂loss/∂z of the last layer
        for l in range(len(self.layers) - 1, -1, -1):
            W, _ = self.layers[l]
            o, i = W.shape
            at -= o * i + o
            grad[at : at + o * i] = (delta.T @ acts[l]).ravel()
            grad[at + o * i : at + o * i + o] = delta.sum(axis=0)
            if l:
                a = acts[l]
                delta = (delta @ W) * ((1 - a**2) if self.hidden == "tanh" else (a > 0))
        return grad


def mse_grad(pred: np.ndarray, target: np.ndarray) -> tuple[float, np.ndarray]:
    """The mean squared error ½ mean (f − y)² and its derivative in f."""
    err = pred - target
    return float(0.5 * np.mean(err**2)), err / err.size


def huber_grad(pred: np.ndarray, target: np.ndarray, kappa: float = 1.0) -> tuple[float, np.ndarray]:
    """The Huber loss (quadratic within ±κ, linear beyond: DQN's clipped error term) and its derivative."""
    err = pred - target
    small = np.abs(err) <= kappa
    loss = np.where(small, 0.5 * err**2, kappa * (np.abs(err) - 0.5 * kappa))
    return float(np.mean(loss)), np.where(small, err, kappa * np.sign(err)) / err.size


class Rprop:
    """iRprop⁻: each weight's step Δᵢ grows by η⁺ while its gradient keeps its sign and shrinks by η⁻ when it
    flips (then that weight waits a step); w ← w − sign(g) Δ. Igel & Hüsken (2000); NFQ trains with it."""

    def __init__(self, net: Network, step0: float = 0.1, eta_plus: float = 1.2, eta_minus: float = 0.5,
                 step_min: float = 1e-6, step_max: float = 50.0):
        self.net, self.eta_plus, self.eta_minus, self.step_min, self.step_max = (net, eta_plus, eta_minus, step_min,
                                                                                 step_max)
        self.step_size = np.full_like(net.w, step0)
        self.last = np.zeros_like(net.w)

    def step(self, grad: np.ndarray) -> None:
        """One Rprop step on the gradient: each weight's step grows by eta_plus while its gradient keeps its sign and
        shrinks by eta_minus when it flips (that step then skipped); the weight moves by its step against
        the gradient's sign."""
        sign = np.sign(grad * self.last)
        self.step_size = np.clip(np.where(sign > 0, self.step_size * self.eta_plus,
                                          np.where(sign < 0, self.step_size * self.eta_minus, self.step_size)),
                                 self.step_min, self.step_max)
        grad = np.where(sign < 0, 0.0, grad)
        self.net.w -= np.sign(grad) * self.step_size
        self.last = grad


class Adam:
    """w ← w − α m̂ / (√v̂ + ε), m and v the bias-corrected running means of g and g² (Kingma & Ba 2015)."""

    def __init__(self, net: Network, lr: float = 1e-3, beta1: float = 0.9, beta2: float = 0.999, eps: float = 1e-8):
        self.net, self.lr, self.beta1, self.beta2, self.eps = net, lr, beta1, beta2, eps
        self.m, self.v, self.t = np.zeros_like(net.w), np.zeros_like(net.w), 0

    def step(self, grad: np.ndarray) -> None:
        """One Adam step: the bias-corrected first and second moments of the gradient, w -= lr m̂ / (√v̂ + eps)."""
        self.t += 1
        self.m = self.beta1 * self.m + (1 - self.beta1) * grad
        self.v = self.beta2 * self.v + (1 - self.beta2) * grad**2
        m_hat, v_hat = self.m / (1 - self.beta1**self.t), self.v / (1 - self.beta2**self.t)
        self.net.w -= self.lr * m_hat / (np.sqrt(v_hat) + self.eps)


def fit(net: Network, trainer, x: np.ndarray, y: np.ndarray, epochs: int, loss=mse_grad) -> list[float]:
    """Full-batch training: `epochs` steps of the trainer on the loss over all of (x, y); the loss per epoch."""
    losses = []
    x, y = np.asarray(x, net.w.dtype), np.asarray(y, net.w.dtype)
    for _ in range(epochs):
        pred, acts = net.forward(x)
        value, d_out = loss(pred, y)
        trainer.step(net.gradient(acts, d_out))
        losses.append(value)
    return losses


def fit_minibatches(net: Network, trainer, x: np.ndarray, y: np.ndarray, epochs: int, batch: int,
                    rng: np.random.Generator, loss=mse_grad) -> list[float]:
    """Mini-batch training: each epoch one pass over (x, y) in a random order, a trainer step per `batch` rows;
    the mean loss per epoch."""
    x, y = np.asarray(x, net.w.dtype), np.asarray(y, net.w.dtype)
    losses = []
    for _ in range(epochs):
        order, values = rng.permutation(len(x)), []
        for at in range(0, len(x), batch):
            rows = order[at : at + batch]
            pred, acts = net.forward(x[rows])
            value, d_out = loss(pred, y[rows])
            trainer.step(net.gradient(acts, d_out))
            values.append(value)
        losses.append(float(np.mean(values)))
    return losses
