# pldm on Debian 12 with the same steps as the README: scripts/install_deps.sh, then scripts/build.sh.
#   docker build -f docker/Dockerfile -t pldm .
#   docker run --rm pldm                      # runs the test suite (scripts/test.sh)
#   docker run --rm pldm bash scripts/main.sh # runs the main job
FROM debian:bookworm
ENV DEBIAN_FRONTEND=noninteractive
WORKDIR /pldm
COPY scripts/install_deps.sh scripts/install_deps.sh
RUN bash scripts/install_deps.sh && rm -rf /var/lib/apt/lists/*
COPY . /pldm
RUN bash scripts/build.sh --tests
CMD ["bash", "scripts/test.sh"]
