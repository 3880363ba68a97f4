# coral-server plus one replaying robot (docker compose -f docker/compose.yaml up).
# Both use host networking (DDS multicast discovery and UDP to robots on other hosts) and the
# host's IPC namespace so that the shared-memory transport works between the two containers
# (Fast DDS keeps its segments in /dev/shm; see docker/Dockerfile).
# The dataset and maps are expected in ./out/demo on the host (scripts/demo makes them).
services:
  server:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    image: coral
    network_mode: host
    ipc: host
    volumes:
      - ../out:/opt/coral/out
    command: >
      coral-server --config configs/server.yaml --domain 42
      --map out/demo/maps/a.map --allow-map-dir out/demo/maps
    stop_signal: SIGINT
  robot:
    image: coral
    network_mode: host
    ipc: host
    depends_on: [server]
    volumes:
      - ../out:/opt/coral/out
    command: >
      coral-client replay --domain 42 --dataset out/demo/data --run 01 --robot r1
      --rate 5 --query-every 2 --discovery-ms 60000
