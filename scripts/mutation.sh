#!/usr/bin/env bash
# Mutation testing of ppbr/ and sim/perception.py against the fast tests (-m "not slow"),
# configured in pyproject.toml [tool.mutmut]; prints the score per module. Not part of CI.
#
#   scripts/mutation.sh            incremental: re-tests only what changed since the last run
#   scripts/mutation.sh --clean    from scratch (deletes mutants/)
#   scripts/mutation.sh --score    only print the score of the last run
#
# A full run (2782 mutants) takes hours on 2 cores: see docs/TESTING.md for running one module
# or a sample. MUTMUT_CHILDREN sets the number of parallel workers (default: the cores).
set -euo pipefail
cd "$(dirname "$0")/.."
if [[ "${1:-}" == "--clean" ]]; then
    rm -rf mutants
fi
if [[ "${1:-}" != "--score" ]]; then
    # mutmut imports the mutated copy from mutants/: PYTHONPATH must not point at this tree.
    unset PYTHONPATH
    export MUJOCO_GL="${MUJOCO_GL:-egl}"
    started=$(date +%s)
    mutmut run --max-children "${MUTMUT_CHILDREN:-$(nproc)}" || true
    echo "mutmut run took $(( $(date +%s) - started )) s"
fi
python scripts/mutation_score.py mutants
