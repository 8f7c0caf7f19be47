"""Running the sapps binary from the tools: its last stdout line is the JSON result (or, on failure,
the JSON error on stderr)."""
import json
import subprocess
import sys


def run_json(cmd):
    """Runs `cmd` (the binary first) and returns its last line parsed; exits naming the failure."""
    done = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    last = done.stdout.strip().splitlines()[-1] if done.stdout.strip() else done.stderr.strip()
    if done.returncode != 0:
        sys.exit(f"sapps {cmd[1] if len(cmd) > 1 else ''} failed ({done.returncode}): {last}")
    return json.loads(last)
