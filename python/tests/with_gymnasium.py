"""Runs the Python tests against a real Gymnasium: `with_gymnasium.py 1.3.0` puts
<repo>/../shared/vendor/gymnasium-1.3.0 on PYTHONPATH and runs gymnasium_checks.py and test_sapps.py in
a child interpreter (ctest: Python.Gymnasium-<version>). Gymnasium is not a Debian package, so the
sources lie beside the repository (../shared/vendor/README.md); where that folder is absent this exits
77, which ctest reports as skipped: not run, rather than passed as if tested."""
import os
import subprocess
import sys

SKIPPED = 77
HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
VENDOR = os.path.normpath(os.path.join(REPO, "..", "shared", "vendor"))


def main(version):
    folder = os.path.join(VENDOR, "gymnasium-" + version)
    if not os.path.isdir(os.path.join(folder, "gymnasium")):
        print(f"SKIPPED: no Gymnasium {version} at {folder} (see ../shared/vendor/README.md)", flush=True)
        return SKIPPED
    path = os.pathsep.join(p for p in [os.environ.get("PYTHONPATH", ""), folder] if p)
    env = dict(os.environ, PYTHONPATH=path, SAPPS_EXPECT_GYMNASIUM=version)
    command = [sys.executable, "-m", "unittest", "-v", "gymnasium_checks", "test_sapps"]
    return subprocess.run(command, cwd=HERE, env=env).returncode


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: with_gymnasium.py VERSION   (e.g. 1.3.0, 0.29.1)")
    sys.exit(main(sys.argv[1]))
