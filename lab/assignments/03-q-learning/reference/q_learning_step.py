"""The step of approximate Q-learning (Watkins 1989; Buşoniu et al. 2010, Sec. 4.4)."""


def q_learning_step(q, u, r, q_next, gamma, alpha):
    return alpha * (r + gamma * q_next.max() - q[u])
