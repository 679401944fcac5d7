"""The mutation check: plant realistic bugs in the update rules, the rubric and the sandbox, one at a time, and
run the fast tests on each; every bug must be caught.

    python tests/mutations.py                 # all of them; exit 1 if any bug survives
    python tests/mutations.py 3 7 --no-control   # the 3rd and the 7th only, without the control run

The bugs are planted in a copy of the project in a temporary folder, one line at a time and put back after its
run (the checkout is never touched: a killed check leaves no bug behind). Its fast tests (`-m "not slow and not
browser"`) run with `-x`: the tests most likely to catch it alone first, then all of them, so that a caught bug
costs seconds and only a survivor costs the whole fast part. A control run first (no bug planted) must pass: a bug counts as caught when
a test fails, not when the copy cannot even collect its tests. CI runs it after the test suite (.ci/run).
"""

import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


@dataclass(frozen=True)
class Mutant:
    what: str  # the bug, in words
    path: str  # the file, from the project's root
    old: str  # the text replaced (it must occur exactly once)
    new: str
    first: tuple[str, ...]  # the test files run first


MUTANTS = [
    Mutant("DQN computes its targets with the online network instead of the target network", "lab/algorithms/dqn.py",
           "target(Xn[b] / q.scale)", "q.net(Xn[b] / q.scale)", ("tests/test_network.py",)),
    Mutant("the grading sandbox starts without its own network namespace", "lab/grading/sandbox.py",
           '"--net", ', "", ("tests/test_sandbox_walls.py",)),
    Mutant("the sandbox installs no seccomp filter", "lab/grading/confined.py", "            _install_seccomp()\n",
           "            pass\n", ("tests/test_sandbox_walls.py",)),
    Mutant("Q-learning's target reads Q(x, ·) instead of Q(x′, ·)", "lab/algorithms/update_rules.py",
           "return r + gamma * q_next.max() - q[u]", "return r + gamma * q.max() - q[u]",
           ("tests/test_update_rules.py",)),
    Mutant("SARSA's target takes the max instead of the next action", "lab/algorithms/update_rules.py",
           "return r + gamma * q_next[u_next] - q[u]", "return r + gamma * q_next.max() - q[u]",
           ("tests/test_update_rules.py",)),
    Mutant("the TD(0) error forgets the discount", "lab/algorithms/update_rules.py",
           "return r + gamma * v_next - v", "return r + v_next - v", ("tests/test_update_rules.py",)),
    Mutant("the readable SARSA loop calls Q-learning's rule", "lab/algorithms/td_control.py",
           "delta = sarsa_td(q, u, r, gamma, q_next, u_next)", "delta = q_learning_td(q, u, r, gamma, q_next)",
           ("tests/test_kernels.py", "tests/test_online.py")),
    Mutant("the readable Q-learning loop passes Q(x, ·) as the next values", "lab/algorithms/td_control.py",
           "step = q_learning_step(q, u, r, q_next, gamma, a_k)", "step = q_learning_step(q, u, r, q, gamma, a_k)",
           ("tests/test_kernels.py", "tests/test_online.py")),
    Mutant("the compiled Q-learning episode passes Q(x, ·) as the next values", "lab/compiled/online.py",
           "delta = q_learning_td(q, u, r, gamma, q_next)", "delta = q_learning_td(q, u, r, gamma, q)",
           ("tests/test_kernels.py", "tests/test_compiled.py")),
    Mutant("DQN bootstraps from a state where the episode ended", "lab/algorithms/update_rules.py",
           "return r + gamma * (1.0 - ended) * q_target_next.max(axis=1)",
           "return r + gamma * q_target_next.max(axis=1)", ("tests/test_update_rules.py",)),
    Mutant("NFQ's targets take the costliest next action", "lab/algorithms/update_rules.py",
           "c + gamma * q_next.min(axis=1)", "c + gamma * q_next.max(axis=1)", ("tests/test_update_rules.py",)),
    Mutant("the Bellman backup discounts twice", "lab/algorithms/q_iteration.py", "    q *= gamma\n",
           "    q *= gamma * gamma\n", ("tests/test_update_rules.py", "tests/test_fuzzy_q_iteration.py")),
    Mutant("the Riccati operator's correction term has γ instead of γ²", "lab/algorithms/lqr.py",
           "- gamma**2 * A.T @ P @ B", "- gamma * A.T @ P @ B", ("tests/test_update_rules.py", "tests/test_lqr.py")),
    Mutant("the discounted LQR gain drops its factor γ", "lab/algorithms/lqr.py",
           "return gamma * np.linalg.solve(R + gamma * B.T @ P @ B, B.T @ P @ A)",
           "return np.linalg.solve(R + gamma * B.T @ P @ B, B.T @ P @ A)",
           ("tests/test_update_rules.py", "tests/test_lqr.py")),
    Mutant("LSTD-Q adds the discounted next features instead of subtracting them", "lab/algorithms/lspi.py",
           "-= gamma * F[both].T @ F_next[both]", "+= gamma * F[both].T @ F_next[both]",
           ("tests/test_update_rules.py", "tests/test_batch_rl.py")),
    Mutant("the actor steps against its TD error", "lab/algorithms/update_rules.py",
           "return alpha_a * delta * du * phi", "return -alpha_a * delta * du * phi",
           ("tests/test_update_rules.py", "tests/test_compiled.py")),
    Mutant("the readable critic steps along φ(x′) instead of φ(x)", "lab/algorithms/actor_critic.py",
           "theta += critic_step(a_c, delta, phi)", "theta += critic_step(a_c, delta, phi_next)",
           ("tests/test_kernels.py", "tests/test_compiled.py")),
    Mutant("ε-greedy exploits the worst action", "lab/algorithms/online.py", "    return int(np.argmax(q))\n",
           "    return int(np.argmin(q))\n", ("tests/test_kernels.py", "tests/test_online.py")),
    Mutant("a rollout's return discounts from γ¹ instead of γ⁰", "lab/algorithms/evaluation.py",
           "r * gamma ** np.arange(r.shape[-1])", "r * gamma ** (np.arange(r.shape[-1]) + 1)",
           ("tests/test_evaluation.py",)),
    Mutant("the rubric's time-to-goal check accepts a later arrival", "lab/grading/rubric.py",
           "return None if ttg <= seconds + 1e-9 else", "return None if ttg <= 2 * seconds + 1e-9 else",
           ("tests/test_rubric.py",)),
    Mutant("the rubric's reference check lets any difference pass", "lab/grading/rubric.py",
           "        if not err <= tol:\n", "        if not err <= tol + 1.0:\n", ("tests/test_rubric.py",)),
    Mutant("the online episodes take any plant's compiled step (the acrobot's into the pendulum's kernel)",
           "lab/experiments/q.py", "if plant.compiled_step in ONLINE_STEPS and", "if plant.compiled_step and",
           ("tests/test_online.py",)),
    Mutant("normalized RBFs divide by a sum that underflowed to 0 far from every centre", "lab/approximators/rbf.py",
           "        if far.any():\n", "        if False:\n", ("tests/test_approximators.py",)),
]


def copy_of_project(into: Path) -> None:
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", ".pytest_cache")
    for part in ("lab", "tests", "benchmarks", "scripts", "docs"):
        shutil.copytree(ROOT / part, into / part, ignore=ignore)
    for path in ROOT.iterdir():  # the top's files: pyproject.toml, README.md, CONTRIBUTING.md, server.py, …
        if path.is_file() and not path.name.startswith("."):
            shutil.copy2(path, into / path.name)


def plant(root: Path, m: Mutant) -> None:
    path = root / m.path
    text = path.read_text()
    if text.count(m.old) != 1:
        raise SystemExit(f"mutant {m.what!r}: {m.old!r} occurs {text.count(m.old)} times in {m.path}, not once")
    path.write_text(text.replace(m.old, m.new))


def fast_tests(root: Path, m: Mutant | None) -> tuple[int, float, str]:
    """The fast tests of the copy at `root` with the bug m planted (None: the control, no bug), the file put back
    afterwards: (pytest's exit code, seconds, the first test that failed). 1 is "tests failed", 0 "all passed";
    anything else (a test module that could not be collected, say) is neither."""
    original = (root / m.path).read_text() if m else ""
    if m is not None:
        plant(root, m)
    env = {**os.environ, "PYTHONPATH": str(root), "NUMBA_CACHE_DIR": str(root / ".numba")}
    t0 = time.monotonic()
    code, said = 0, ""
    try:
        for paths in ((m.first if m else ()), ("tests",)):  # its likely catchers alone first, then all of them
            if not paths:
                continue
            r = subprocess.run([sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", "-m",
                                "not slow and not browser", *paths], cwd=root, env=env, capture_output=True, text=True)
            summary = [line for line in r.stdout.splitlines() if line.startswith(("FAILED ", "ERROR "))]
            code, said = r.returncode, summary[0] if summary else r.stdout.strip()[-200:]
            if code == 5:  # no fast test in those files: on to all of them
                code = 0
            if code != 0:
                break
    finally:
        if m is not None:
            (root / m.path).write_text(original)
    return code, time.monotonic() - t0, said


def main(argv: list[str]) -> int:
    control = "--no-control" not in argv
    chosen = [MUTANTS[int(i) - 1] for i in argv if i.isdigit()] or MUTANTS
    for m in chosen:  # every mutant plants cleanly before any runs
        if (ROOT / m.path).read_text().count(m.old) != 1:
            raise SystemExit(f"mutant {m.what!r}: its line is not once in {m.path}")
    with tempfile.TemporaryDirectory(prefix="lab-mutants-") as tmp:
        root = Path(tmp)
        copy_of_project(root)  # one copy, each bug planted in turn and taken out (compiled code cached across)
        if control:  # the copy without a bug passes: a bug caught is the bug's doing
            code, seconds, said = fast_tests(root, None)
            print(f"control (no bug planted): exit {code} in {seconds:.0f} s", flush=True)
            if code != 0:
                print(f"the fast tests fail on the project's own copy: {said}")
                return 2
        survivors = []
        for i, m in enumerate(chosen, 1):
            code, seconds, said = fast_tests(root, m)
            verdict = "caught  " if code == 1 else "SURVIVED" if code == 0 else f"BROKE ({code})"
            print(f"{i:2d}/{len(chosen)} {verdict} in {seconds:5.1f} s: {m.what}  [{said}]", flush=True)
            if code != 1:
                survivors.append(m)
    print(f"{len(chosen) - len(survivors)} of {len(chosen)} planted bugs caught")
    return 1 if survivors else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
