# miro_rl for hosts without ROS 1: Debian 12 with its ROS 1 packages and a Rust toolchain, set up
# by the same scripts/install-deps.sh and scripts/build.sh that CI runs.
#
#   docker build -f docker/Dockerfile -t miro_rl .
#   docker run --rm -it miro_rl                    # the main job: suite + mock robot, live summary
#   docker run --rm miro_rl scripts/test.sh        # all the tests
#   docker run --rm -it --net=host -e ROS_MASTER_URI=http://ROBOT:11311 -e ROS_HOSTNAME=$(hostname) \
#     miro_rl bash -c 'source scripts/env.sh && roslaunch miro_rl robot.launch run_bridge:=false'
FROM debian:12

ENV DEBIAN_FRONTEND=noninteractive
RUN apt-get update -qq \
 && apt-get install -y -qq --no-install-recommends ca-certificates curl build-essential pkg-config git \
 && rm -rf /var/lib/apt/lists/*
ENV RUSTUP_HOME=/usr/local/rustup CARGO_HOME=/usr/local/cargo PATH=/usr/local/cargo/bin:$PATH
RUN curl -sSf https://sh.rustup.rs | sh -s -- -y --profile minimal --default-toolchain stable \
 && rustup component add rustfmt clippy

WORKDIR /miro_rl
# Dependencies first, so a source change does not re-run apt.
COPY scripts/install-deps.sh scripts/
RUN bash scripts/install-deps.sh && rm -rf /var/lib/apt/lists/*
COPY . .
RUN bash scripts/build.sh

ENV ROS_HOME=/root/.ros
CMD ["bash", "scripts/demo.sh"]
