"""One sweep of fuzzy Q-iteration (Buşoniu et al. 2010, Alg. 4.3)."""


def bellman_backup(theta, phi_next, R, gamma):
    n, m = R.shape
    v = theta.max(axis=1)  # V(x_i') = max_j' θ[i', j']
    return R + gamma * (phi_next @ v).reshape(m, n).T
