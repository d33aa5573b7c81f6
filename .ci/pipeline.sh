#!/usr/bin/env bash
# End-to-end check of every example mission: `ltlcraft run` each spec in specs/ on a short horizon
# (two suffix cycles), then `ltlcraft verify --strict` its trace, writing one JUnit report per spec.
# All specs are tried (among them warehouse.yaml and office.yaml, the missions among obstacles, whose
# traces must pass the verifier's obstacles check too); the script fails (exit 1) if any run or
# verification did.
# Environment: LTLCRAFT_CI_OUT (default reports/ci), LTLCRAFT_CI_DURATION (default 900 s simulated;
# runs stop as soon as both agents completed their cycles).
set -euo pipefail
cd "$(dirname "$0")/.."

out=${LTLCRAFT_CI_OUT:-reports/ci}
duration=${LTLCRAFT_CI_DURATION:-900}
mkdir -p "$out/junit"
failed=()
shopt -s nullglob
specs=(specs/*.yaml)
if [ ${#specs[@]} -eq 0 ]; then
  echo "pipeline: no specs in specs/" >&2
  exit 1
fi
for spec in "${specs[@]}"; do
  name=$(basename "$spec" .yaml)
  start=$SECONDS
  echo "== $name: run"
  if ! ltlcraft run "$spec" -o "$out/$name" --cycles 2 --duration "$duration" --no-report; then
    failed+=("$name (run)")
    continue
  fi
  echo "== $name: verify"
  if ! ltlcraft verify "$out/$name/trace.jsonl" --spec "$spec" --strict --junit "$out/junit/$name.xml"; then
    failed+=("$name (verify)")
  fi
  echo "== $name: $((SECONDS - start)) s"
done
if [ ${#failed[@]} -gt 0 ]; then
  echo "pipeline: FAILED: ${failed[*]}" >&2
  exit 1
fi
echo "pipeline: ${#specs[@]} specs run and verified (JUnit reports in $out/junit/)"
