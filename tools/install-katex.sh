#!/usr/bin/env bash
# KaTeX, the math renderer of the documentation site, from the npm registry into
# .cache/katex/node_modules/katex (the docs build copies its dist/ into the site, so the built
# site renders equations without a network). Called by .ci/run and, when the files are
# missing and npm is available, by tools/docs_hooks.py.
set -euo pipefail
KATEX_VERSION=0.16.22
cd "$(dirname "$0")/.."
if [ -f .cache/katex/node_modules/katex/dist/katex.min.js ]; then
  exit 0
fi
mkdir -p .cache/katex
npm install --no-save --no-audit --no-fund --loglevel=error --prefix .cache/katex \
  "katex@${KATEX_VERSION}" >/dev/null
