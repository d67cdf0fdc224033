#!/usr/bin/env bash
# A stand-in server for `spark-server bench --tcp --server-exe`: the same spark-server, with a
# spark-viewer attached to its monitor port, so that the benchmark measures the server's cost
# with a viewer watching. The bench starts it with `--server-port 0`; this script picks a fixed
# monitor port instead (VIEWER_BENCH_PORT, default 3299) so that the viewer knows where to go.
#
# Usage: spark-server bench --tcp --agents 11 --cycles 3000 \
#            --server-exe crates/viewer/bench/with-viewer.sh
# (expects target/release/spark-server and spark-viewer; the viewer's page is on a free port).
set -euo pipefail
bin="$(cd "$(dirname "$0")/../../.." && pwd)/target/release"
port="${VIEWER_BENCH_PORT:-3299}"
args=()
while (($#)); do
    if [[ "$1" == "--server-port" ]]; then
        args+=("--server-port" "$port")
        shift 2
    else
        args+=("$1")
        shift
    fi
done
# The viewer retries until the server listens. A watcher stops it when the server (this
# process, after the exec below) has ended.
server_pid=$$
(
    "$bin/spark-viewer" --server "127.0.0.1:$port" --port 0 --retry-seconds 0.05 >/dev/null 2>&1 &
    viewer_pid=$!
    while kill -0 "$server_pid" 2>/dev/null; do sleep 0.2; done
    kill "$viewer_pid" 2>/dev/null || true
) </dev/null >/dev/null 2>&1 &
# exec: the bench measures this process, so it must be the server itself.
exec "$bin/spark-server" "${args[@]}"
