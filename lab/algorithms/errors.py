"""What can stop an algorithm that is not a bug: typed, with the quantity and the threshold it crossed.

The algorithms raise these; the CLI and the page (lab/errors.py's `explain`) name the config key
the learner can change. Anything else an algorithm raises is a programming error and is reported
as one, not as "the algorithm stopped".
"""


class AlgorithmError(ArithmeticError):
    """The algorithm cannot go on for this problem: `quantity` crossed `threshold`."""

    def __init__(self, message: str, quantity: float | None = None, threshold: float | None = None):
        super().__init__(message)
        self.quantity, self.threshold = quantity, threshold


class NotPersistentlyExciting(AlgorithmError):
    """The measured data do not excite every direction: the least-squares problem's condition number is too large."""


class Singular(AlgorithmError):
    """A least-squares or linear system is singular (condition number above the threshold)."""


class NotStabilizing(AlgorithmError):
    """A gain does not stabilize the plant (spectral radius ≥ 1, or a Q-function that is not convex in u)."""


class Diverged(AlgorithmError):
    """Iterates grew without bound (beyond `threshold`) or became non-finite."""


class NoData(AlgorithmError):
    """The samples hold nothing for some action (quantity: the action's index)."""


class MissingExtra(AlgorithmError):
    """The run needs an optional extra of the lab that is not installed (pip install -e '.[NAME]')."""
