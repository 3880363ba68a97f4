# CORAL on Debian 12, built by the same scripts/setup as the README's quick start.
#   docker build -f docker/Dockerfile -t coral .
#   docker run --rm --net=host --ipc=host coral coral-server --config configs/server.yaml
# --net=host lets DDS discovery (multicast) and UDP reach other hosts' robots; --ipc=host (or a
# shared /dev/shm) lets the shared-memory transport work between containers on one host: Fast DDS
# puts its segments in /dev/shm, and the default 64 MiB /dev/shm of a container is too small for
# several 32 MiB segments (use --shm-size=1g when not sharing the host's).
FROM debian:12

ENV DEBIAN_FRONTEND=noninteractive
RUN apt-get update -q && apt-get install -y -q --no-install-recommends sudo ca-certificates \
    && rm -rf /var/lib/apt/lists/*

WORKDIR /opt/coral
COPY . /opt/coral
# scripts/setup installs the Debian packages (only those missing) and builds build/.
RUN scripts/setup && rm -rf /var/lib/apt/lists/*

ENV PATH=/opt/coral/build/bin:$PATH
CMD ["coral-server", "--config", "configs/server.yaml"]
