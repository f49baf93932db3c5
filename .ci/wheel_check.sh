#!/usr/bin/env bash
# CI: build the wheel, install it into a fresh venv outside the checkout (pip resolves the
# dependencies; torch==2.13.0 must come out as the CPU wheel, as in the main install) and use it
# from a directory outside the checkout: the console scripts, the shipped problems by name, the
# shipped weights (learned sampler, the default) and the Drake models.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
t0=$SECONDS
step() { echo "wheel_check: $* (${SECONDS}s)"; }

step "build"
"$PY" -m pip wheel -q . --no-deps -w "$TMP/dist" >"$TMP/pip.log" 2>&1 || { cat "$TMP/pip.log"; exit 1; }
WHEEL=$(ls "$TMP"/dist/tamp_imagine-*.whl)
echo "wheel_check: $(basename "$WHEEL"): $(du -k "$WHEEL" | cut -f1) KiB, $("$PY" -m zipfile -l "$WHEEL" | tail -n +2 | wc -l) files"

step "install into a fresh venv"
"$PY" -m venv "$TMP/venv"
"$TMP/venv/bin/python" -m pip install -q "$WHEEL" >"$TMP/pip.log" 2>&1 || { cat "$TMP/pip.log"; exit 1; }

cd "$TMP"  # outside the checkout: only the installed package can be imported
export PATH="$TMP/venv/bin:$PATH"
unset PYTHONPATH VIRTUAL_ENV
python - <<'EOF'
import pathlib, sys, torch, tamp, learned
venv = pathlib.Path(sys.prefix).resolve()
for mod in (tamp, learned):
    assert venv in pathlib.Path(mod.__file__).resolve().parents, f"{mod.__name__} imported from {mod.__file__}"
assert torch.version.cuda is None, f"pip installed a CUDA torch ({torch.__version__}); want the 2.13.0 CPU wheel"
EOF

step "tamp-solve stack_obstacle --sampler geometric"
tamp-solve stack_obstacle --sampler geometric >solve_geometric.txt || { cat solve_geometric.txt; exit 1; }
tail -n 1 solve_geometric.txt
step "python -m tamp.solve stack_obstacle (learned sampler, shipped weights)"
python -m tamp.solve stack_obstacle >solve_learned.txt || { cat solve_learned.txt; exit 1; }
tail -n 1 solve_learned.txt
step "tamp-datagen stack_obstacle --trials 2"
tamp-datagen stack_obstacle --trials 2 --out "$TMP/ds" --workers 1 2>/dev/null
step "bad name, other scripts"
set +e
tamp-solve no_such_problem 2>err.txt; code=$?
set -e
[ "$code" = 2 ] && grep -q "shipped problems: .*stack_obstacle" err.txt || { echo "tamp-solve no_such_problem: exit $code"; cat err.txt; exit 1; }
tamp-train --help >/dev/null
tamp-evaluate --help >/dev/null
echo "wheel_check: OK in $((SECONDS - t0)) s"
