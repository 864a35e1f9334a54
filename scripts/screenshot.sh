#!/usr/bin/env bash
# Headless screenshot of a Rerun recording (no display, no GPU): Rerun's web viewer on
# localhost, the recording served over HTTP with CORS, Chromium driven by playwright-core.
# Needs Debian's chromium (apt-get install chromium) and node; installs playwright-core in a
# temporary folder. Usage: scripts/screenshot.sh [REC.rrd] [OUT.png]
set -euo pipefail
rec=$(realpath "${1:-recordings/example.rrd}")
out=$(realpath -m "${2:-docs/img/recording.png}")
here=$(cd "$(dirname "$0")" && pwd)
command -v chromium >/dev/null || { echo "needs chromium: apt-get install chromium" >&2; exit 2; }
work=$(mktemp -d)
(cd "$work" && npm install --silent playwright-core@1 >/dev/null && cp "$here/screenshot.mjs" .)
python3 - "$(dirname "$rec")" >/dev/null 2>&1 <<'PY' &
import functools, http.server, sys
class Handler(http.server.SimpleHTTPRequestHandler):
    def end_headers(self):
        self.send_header("Access-Control-Allow-Origin", "*")
        super().end_headers()
http.server.ThreadingHTTPServer(("127.0.0.1", 9092), functools.partial(Handler, directory=sys.argv[1])).serve_forever()
PY
files=$!
rerun --serve-web --web-viewer-port 9091 --port 9877 --bind 127.0.0.1 >/dev/null 2>&1 &
trap 'kill $files 2>/dev/null; pkill -f "rerun_cli/rerun --serve-web" 2>/dev/null; rm -rf "$work"' EXIT
sleep 4
name=$(basename "$rec")
(cd "$work" && node screenshot.mjs "http://127.0.0.1:9091/?url=http%3A%2F%2F127.0.0.1%3A9092%2F${name}&renderer=webgl" "$out" 25000)
