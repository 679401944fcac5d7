"""The learners' update rules, each a small pure function named after its formula.

The readable loops call them, and the compiled episodes (lab/compiled/online.py) compile these same functions
with numba, so that a rule is written once. The one-transition rules take Q̂(x, ·) and Q̂(x′, ·) as 1-D arrays
and an action's index (numba compiles them as they are); the batch rules take (n, m) arrays of a mini-batch.
tests/test_update_rules.py checks each on a transition small enough to work out by hand.
"""

import numpy as np


def q_learning_td(q, u, r, gamma, q_next):
    """Q-learning's temporal difference (Watkins 1989; Buşoniu et al. 2010, Sec. 4.4):

        δ = r + γ max_u′ Q̂(x′, u′) − Q̂(x, u),    q = Q̂(x, ·), q_next = Q̂(x′, ·)."""
    return r + gamma * q_next.max() - q[u]


def sarsa_td(q, u, r, gamma, q_next, u_next):
    """SARSA's temporal difference (Rummery and Niranjan 1994), u′ the action the policy takes at x′:

        δ = r + γ Q̂(x′, u′) − Q̂(x, u)."""
    return r + gamma * q_next[u_next] - q[u]


def td_error(v, r, gamma, v_next):
    """The TD(0) error of a value estimate, for one transition or a batch (the actor-critic's critic; a replayed
    transition's error once its next value is chosen):

        δ = r + γ V̂(x′) − V̂(x)."""
    return r + gamma * v_next - v


def critic_step(alpha_c, delta, phi):
    """The actor-critic's critic step on its weights θ, a TD(0) step along the features of x (Sutton 1988; Grondman
    et al. 2012):

        Δθ = α_c δ φ(x)."""
    return alpha_c * delta * phi


def actor_step(alpha_a, delta, du, phi):
    """The actor's step on ϑ: towards the explored action where it did better than the critic expected (δ > 0),
    away from it where worse (Grondman et al. 2012), Δu = u − ĥ(x) the exploration applied after saturation:

        Δϑ = α_a δ Δu φ(x)."""
    return alpha_a * delta * du * phi


def dqn_targets(r, gamma, ended, q_target_next):
    """DQN's regression targets for a mini-batch (Mnih et al. 2015), from the target network w⁻; an episode that
    ended at x′ does not bootstrap (one cut at its step limit does: `ended` is False there):

        y = r + γ (1 − e) max_u′ Q(x′, u′; w⁻),    q_target_next = Q(x′, ·; w⁻) of shape (n, m)."""
    return r + gamma * (1.0 - ended) * q_target_next.max(axis=1)


def nfq_targets(c, gamma, failed, q_next):
    """Neural fitted Q's targets for costs (Riedmiller 2005): 1, the largest cost, where x′ failed, else

        target = c + γ min_u′ Q(x′, u′),    q_next = Q_k(x′, ·) of shape (n, m)."""
    return np.where(failed, 1.0, c + gamma * q_next.min(axis=1))
