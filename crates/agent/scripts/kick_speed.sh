#!/bin/sh
# The kick student's speed command (docs/kick.md, "Speed"), alternating two spark-agent binaries:
#   OLD=path/to/old/spark-agent NEW=target/release/spark-agent ROUNDS=2 crates/agent/scripts/kick_speed.sh
# Run from the repository's root; each run writes runs/speed-{old,new}-R/ and prints cycles/s,
# decisions/s (the last line of train.csv) and the process's CPU seconds; compare the checkpoints with
# cmp runs/speed-old-1/kick.ckpt runs/speed-new-1/kick.ckpt.
set -e
ROUNDS=${ROUNDS:-2}
OLD=${OLD:?set OLD to the first binary}
NEW=${NEW:-target/release/spark-agent}
mkdir -p runs
for r in $(seq 1 "$ROUNDS"); do
  for which in old new; do
    if [ "$which" = old ]; then bin=$OLD; else bin=$NEW; fi
    out=runs/speed-$which-$r
    load=$(cut -d' ' -f1 /proc/loadavg)
    "$bin" train-kick --episodes 15000 --threads 2 --seed 2 \
      --ppo crates/agent/configs/kick-ppo.toml --settings crates/agent/configs/kick-residual.toml \
      --envs 32 --quiet --out "$out" > "$out.log" 2>&1
    cpu=$(grep -o '[0-9.]* CPU s:' "$out.log" | head -1)
    tail -1 "$out/train.csv" | awk -F, -v w="$which" -v r="$r" -v l="$load" -v c="$cpu" \
      '{printf "%s round %s (load %s): wall %.1f s, %.0f cycles/s, %.0f decisions/s, %s\n", w, r, l, $5, $3/$5, $4/$5, c}'
  done
done
