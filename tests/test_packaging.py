"""The built wheel holds every lesson and MJCF: installed into a fresh venv outside the checkout, it runs a lesson."""

import json
import os
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.slow
def test_the_wheel_installed_outside_the_checkout_runs_a_lesson_and_loads_every_model(tmp_path):
    wheels = tmp_path / "wheels"
    source = tmp_path / "source"  # a copy: building writes build/ and *.egg-info into the tree it builds
    anywhere = shutil.ignore_patterns("__pycache__", ".*_cache", "*.egg-info")
    at_top = {".venv", ".git", "build", "runs", "test-artifacts"}  # the checkout's own folders (lab/runs is code)
    shutil.copytree(ROOT, source, ignore=lambda folder, names: set(anywhere(folder, names)) | (
        at_top & set(names) if Path(folder) == ROOT else set()))
    subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", str(source), "-w", str(wheels)],
                   check=True, capture_output=True, text=True, timeout=600)
    wheel = next(wheels.glob("bellman_lab-*.whl"))
    # A fresh venv whose only lab is the wheel's; the dependencies are this environment's, seen through a .pth
    # (a path in a .pth is not a site dir: the checkout's editable install is not loaded).
    fresh = tmp_path / "fresh"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(fresh)], check=True, timeout=120)
    python = fresh / "bin" / "python"
    site = Path(subprocess.run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                               check=True, capture_output=True, text=True).stdout.strip())
    (site / "dependencies.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--target", str(site), str(wheel)],
                   check=True, capture_output=True, text=True, timeout=300)
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    work = tmp_path / "elsewhere"
    work.mkdir()

    def lab(*args: str) -> subprocess.CompletedProcess:
        return subprocess.run([str(python), *args], cwd=work, env=env, capture_output=True, text=True, timeout=600)

    where = lab("-c", "import lab; print(lab.__file__)")
    assert where.returncode == 0, where.stderr
    assert where.stdout.strip().startswith(str(site)) and str(ROOT) not in where.stdout
    listing = lab("-m", "lab", "lessons")
    assert listing.returncode == 0 and len([line for line in listing.stdout.splitlines() if line.strip()]) >= 18
    models = lab("-c", "from lab.sim import MujocoPlant; from lab.systems import PLANTS\n"
                       "names = [n for n, c in PLANTS.items() if c.mujoco is not None]\n"
                       "[MujocoPlant(PLANTS[n]()) for n in names]; print(len(names))")
    from lab.systems import PLANTS

    animated = [name for name, cls in PLANTS.items() if cls.mujoco is not None]  # every MJCF ships in the wheel
    assert models.returncode == 0 and int(models.stdout) == len(animated) == 8, models.stderr
    run = lab("-m", "lab", "run", "cleaning-robot-q-iteration", "--out", str(work / "run"), "--quiet")
    assert run.returncode == 0, run.stderr
    summary = json.loads((work / "run" / "summary.json").read_text())
    assert summary["converged"] and (work / "run" / "run.rrd").stat().st_size > 0
