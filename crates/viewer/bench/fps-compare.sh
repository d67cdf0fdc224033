#!/bin/sh
# Frame rate of spark-viewer's page with 22 robots in headless Chromium, for several versions
# of the page measured alternately (the machine is shared and noisy, so each round runs every
# version once, one after the other): the page built in, the page as of commit BEFORE, and
# bench/empty-page (draws nothing: the browser's own limit). Each run is the ignored test
# `frame_rate_with_22_robots` (tests/browser.rs) with `VIEWER_PAGE_DIR`; PACING=off adds
# Chromium's `--disable-gpu-vsync --disable-frame-rate-limit` (frames as fast as the page and
# the browser can draw them, not paced to 60 Hz).
#
#   crates/viewer/bench/fps-compare.sh [ROUNDS [BEFORE]]      # from the workspace root
set -eu
rounds=${1:-3}
before=${2:-0256e0e}
root=$(pwd)
dir=$root/target/page-$before
mkdir -p "$dir"
git show "$before:crates/viewer/static/viewer.js" >"$dir/viewer.js"
git show "$before:crates/viewer/static/index.html" >"$dir/index.html"
flags=""
if [ "${PACING:-on}" = off ]; then
  flags="--disable-gpu-vsync --disable-frame-rate-limit"
  export FPS_SCREENSHOT=0
fi
cargo build -q --release -p viewer --tests
for round in $(seq "$rounds"); do
  for page in built-in "$before" empty; do
    case $page in
      built-in) page_dir="" ;;
      empty) page_dir=$root/crates/viewer/bench/empty-page ;;
      *) page_dir=$dir ;;
    esac
    load=$(cut -d' ' -f1 /proc/loadavg)
    out=$(VIEWER_PAGE_DIR=$page_dir CHROMIUM_FLAGS=$flags \
      cargo test -q -p viewer --release --test browser frame_rate -- --ignored --nocapture 2>&1 || true)
    fps=$(echo "$out" | sed -n 's/.*with 22 robots: \([0-9.]*\) frames.*/\1/p')
    cpu=$(echo "$out" | sed -n 's/.*all its processes): \([0-9.]*\) ms.*/\1/p')
    calls=$(echo "$out" | sed -n 's/.*; \([0-9]*\) draw calls.*/\1/p')
    echo "round $round  page $page  load $load  draw calls ${calls:-?}  frames/s ${fps:-failed}  Chromium CPU ms/frame ${cpu:-?}"
  done
done
