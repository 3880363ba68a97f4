# Shared by scripts/bench-service and scripts/soak (sourced, not run): simulated robot data and a
# map for it, one coral-server in the background and its CPU and memory from /proc.
# Needs: ROOT (the repository), OUT (results), DOMAIN, CONFIG, MODEL, FRAMES.

BIN=${CORAL_BIN_DIR:-$ROOT/build/bin}
export PATH=$BIN:$PATH
SERVER_PID=""

service_stop() {
  if [ -n "$SERVER_PID" ] && kill -0 "$SERVER_PID" 2>/dev/null; then
    kill -INT "$SERVER_PID" 2>/dev/null || true
    wait "$SERVER_PID" 2>/dev/null || true
  fi
}

# Two runs of $FRAMES frames (HDL-64 at KITTI density, 640x480 camera) in $DATA and a map of the
# first in $MAP, unless they exist.
service_data() {
  DATA=${1:-$OUT/data}
  if [ ! -f "$DATA/dataset.json" ]; then
    echo "== simulating 2 runs x $FRAMES frames (HDL-64 at 2048 azimuth steps, 640x480 camera)"
    coral sim --out "$DATA" --seed 21 --conditions overcast,night --frames "$FRAMES" \
      --lidar hdl64 --azimuth-steps 2048 --camera 640x480 --force
  fi
  MAP=$OUT/map.map
  # Rebuilt when the model is newer (a map serves only the model it was built with).
  [ -f "$MAP" ] && [ "$MAP" -nt "$MODEL" ] || coral build-map --model "$MODEL" --dataset "$DATA" --runs 00 --out "$MAP"
}

# Starts coral-server on $MAP and waits until a client sees it; the log in $OUT/server.log.
service_start() {
  echo "== starting coral-server ($CONFIG) on DDS domain $DOMAIN"
  coral-server --config "$CONFIG" --model "$MODEL" --map "$MAP" --domain "$DOMAIN" \
    > "$OUT/server.log" 2>&1 &
  SERVER_PID=$!
  coral-client status --domain "$DOMAIN" --discovery-ms 60000 > /dev/null
}

TICKS=$(getconf CLK_TCK)
server_cpu_s() { awk -v t="$TICKS" '{print ($14 + $15) / t}' "/proc/$SERVER_PID/stat"; }
server_rss_mb() { awk '/VmRSS/ {print $2 / 1024}' "/proc/$SERVER_PID/status"; }
