#!/usr/bin/env bash
# Checks the Kubernetes recipe (issue 16) without a cluster: the two Jobs against Kubernetes'
# own schemas (kubernetes-validate --strict, which ships them), the two Jobs and the Dockerfile
# against each other, and then each pod's and the merge's command run as written with the
# built binary on tools/cluster/demo-missions.toml, /data being a scratch folder. In a virtual
# environment made on first use (target/cluster-venv, or $SALTUS_CLUSTER_VENV).
#
#   tools/cluster/check-k8s.sh          # after cargo build --release --locked; builds nothing
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo="$(cd "$here/../.." && pwd)"
venv="${SALTUS_CLUSTER_VENV:-$repo/target/cluster-venv}"
# shellcheck source=../venv.sh
. "$repo/tools/venv.sh"
make_venv "$venv" "$here/requirements.txt"
"$venv/bin/kubernetes-validate" --strict --quiet "$here/k8s-batch.yaml" "$here/k8s-merge.yaml"
echo "ok: k8s-batch.yaml and k8s-merge.yaml are valid Jobs (kubernetes-validate --strict)"
exec "$venv/bin/python" "$here/check_k8s.py" --saltus "$repo/target/release/saltus"
