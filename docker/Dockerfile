# pldm on Debian 12 with the same steps as the README: scripts/install_deps.sh, then scripts/build.sh.
#   docker build -f docker/Dockerfile -t pldm .
#   docker run --rm pldm                      # runs the test suite (scripts/test.sh)
#   docker run --rm pldm bash scripts/main.sh # runs the main job
# On a cluster, every node runs this image (or the same build): the job scripts of `pldm_experiment --backend slurm`
# call the pldm_experiment that submitted them by its path (docs/scale.md). The image is CPU-only: Debian's
# libtorch is a CPU build. GPU nodes need a CUDA build of libtorch in its place (the user's to provide, matching the
# nodes' driver); nothing else in the build changes.
FROM debian:bookworm
ENV DEBIAN_FRONTEND=noninteractive
WORKDIR /pldm
COPY scripts/install_deps.sh scripts/install_deps.sh
RUN bash scripts/install_deps.sh && rm -rf /var/lib/apt/lists/*
COPY . /pldm
RUN bash scripts/build.sh --tests
CMD ["bash", "scripts/test.sh"]
