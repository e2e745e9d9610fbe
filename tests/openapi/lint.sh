#!/usr/bin/env bash
# Lints api/openapi.yaml with the Redocly CLI pinned in tests/openapi/package-lock.json (installed
# by scripts/install-deps: npm ci here). Run by ctest as openapi_lint; exits non-zero on any problem.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
cd "$here"
if [ ! -x node_modules/.bin/redocly ]; then
  echo "lint.sh: $here/node_modules has no redocly; run scripts/install-deps (npm ci in tests/openapi)" >&2
  exit 1
fi
# No telemetry and no update check: the lint runs offline.
export REDOCLY_TELEMETRY=off REDOCLY_SUPPRESS_UPDATE_NOTICE=true
exec node_modules/.bin/redocly lint --config redocly.yaml ../../api/openapi.yaml
