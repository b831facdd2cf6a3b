#!/usr/bin/env bash
# Renders the README's architecture picture: docs/architecture.dot -> docs/architecture.png.
# Usage: scripts/make-architecture.sh
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

if ! command -v dot >/dev/null 2>&1; then
  echo "make-architecture: 'dot' not found; install graphviz: scripts/install-deps.sh" >&2
  exit 1
fi

dot -Tpng -Gdpi=110 docs/architecture.dot -o docs/architecture.png
echo "make-architecture: wrote docs/architecture.png"
