#!/usr/bin/env bash
# Fuzzes the policy loader (deploy/policy_model.cpp, deploy/policy.cpp): scripts/fuzz.sh's policy_file target.
#   scripts/fuzz-policy.sh SECONDS [WORK_DIR]     (e.g. 600 for the 10-minute run of BENCHMARKS.md)
exec "$(dirname "$0")/fuzz.sh" policy_file "$@"
