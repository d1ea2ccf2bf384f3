#!/usr/bin/env bash
# The main job: install what is missing, build, then run the stage's kinematics demo: joint
# angles for the paper's 24 test points under every control model, and the workspace picture.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo
cmake --build build -j"$(nproc)"

mkdir -p out
rrr=build/host/cli/rrr
points=$("$rrr" points --points paper | cut -d, -f2-)
for model in theoretical modified-1 modified-2 modified-3 modified-4; do
  echo "== joint angles for the 24 test points, control model $model"
  echo "$points" | "$rrr" ik --model "$model" | tee "out/ik-$model.csv"
done
echo "== workspace of the theoretical stage at phi = 0"
"$rrr" workspace --model theoretical --phi 0 --out out/workspace.png
echo "demo: wrote out/ik-*.csv, out/workspace.png and out/workspace.csv"
