#!/usr/bin/env bash
# Builds the browser version into dist/ and serves it on http://127.0.0.1:${PORT:-8080}/
# (loopback only; Ctrl-C stops it). Open that address in a browser; after loading, the page
# needs no network.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
bash web/build.sh
PORT=${PORT:-8080}
echo "serving dist/ on http://127.0.0.1:$PORT/"
exec python3 -m http.server "$PORT" --bind 127.0.0.1 --directory dist
