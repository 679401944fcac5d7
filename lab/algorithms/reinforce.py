"""REINFORCE with a linear Gaussian policy and a baseline, one Iterate per batch of episodes.

    π(u | x) = N(−K x, σ² I),   ∇_K log π(u | x) = −ε xᵀ / σ   with u = −K x + σ ε

    ĝ = 1/M Σ_e (Σ_t ∇_K log π(u_t^e | x_t^e)) (R^e − b^e),   R^e = Σ_t γᵗ r_t^e,   K ← K + α ĝ

the return-weighted score-function (likelihood-ratio) gradient of the expected return, with the
leave-one-out baseline b^e = mean of the other episodes' returns (it keeps ĝ unbiased and cuts
its variance). The M episodes of a batch are simulated together: the only loop is over time.
Sources: R. J. Williams, "Simple statistical gradient-following algorithms for connectionist
reinforcement learning", Machine Learning 8, 1992; Sutton & Barto, 2nd ed., Sec. 13.3–13.4.
"""

from collections.abc import Callable, Iterator

import numpy as np

from lab.algorithms.errors import Diverged
from lab.algorithms.iterate import Iterate


def score_function_gradient(K: np.ndarray, step: Callable, reward: Callable, x0: np.ndarray, steps: int,
                            gamma: float, sigma: float, rng: np.random.Generator,
                            baseline: bool = True) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """ĝ (m, n) from len(x0) episodes, and the per-episode returns R and score sums (for statistics)."""
    M = len(x0)
    m, n = K.shape
    x = np.array(x0, float)
    R = np.zeros(M)
    score = np.zeros((M, m, n))
    with np.errstate(over="ignore", invalid="ignore"):  # a diverging closed loop is reported by `run`
        return _episodes(K, step, reward, x, steps, gamma, sigma, rng, baseline, R, score)


def _episodes(K, step, reward, x, steps, gamma, sigma, rng, baseline, R, score):
    M, m = len(x), K.shape[0]
    for t in range(steps):
        eps = rng.standard_normal((M, m))
        u = -x @ K.T + sigma * eps
        x_next = step(x, u)
        R += gamma**t * reward(x, u, x_next)
        score -= eps[:, :, None] * x[:, None, :] / sigma
        x = x_next
    b = (R.sum() - R) / (M - 1) if baseline else np.zeros(M)
    per_episode = score * (R - b)[:, None, None]
    return per_episode.mean(axis=0), R, per_episode


def run(step: Callable, reward: Callable, start: Callable[[np.random.Generator, int], np.ndarray], K0, steps: int,
        gamma: float, sigma: float, alpha: float, batch: int, rng: np.random.Generator,
        baseline: bool = True) -> Iterator[Iterate]:
    """Gradient ascent on the expected return; Iterate: K, delta = ||K_{j+1} − K_j||_F, the batch's mean return."""
    K = np.atleast_2d(np.array(K0, float))
    samples = 0
    for j in range(10**12):
        g, R, per_episode = score_function_gradient(K, step, reward, start(rng, batch), steps, gamma, sigma, rng,
                                                    baseline)
        K_next = K + alpha * g
        if not np.all(np.isfinite(K_next)) or np.abs(K_next).max() > 1e6:
            raise Diverged(f"REINFORCE diverged at iteration {j + 1}: lower online.alpha or start from a "
                           "stabilizing lqr.initial_gain", float(np.abs(K_next).max()), 1e6)
        samples += batch * steps
        stderr = float(np.linalg.norm(per_episode.std(axis=0)) / np.sqrt(batch))
        delta = float(np.linalg.norm(K_next - K))
        K = K_next
        yield Iterate(k=j + 1, delta=delta, K=K.copy(),
                      diagnostics={"batch_return": float(R.mean()), "gradient_norm": float(np.linalg.norm(g)),
                                   "gradient_stderr": stderr, "samples": samples, "alpha": alpha, "sigma": sigma})
