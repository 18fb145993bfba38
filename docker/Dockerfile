# ACLM on a full ROS 2 Jazzy install (ros:jazzy-ros-base), for users who have a Docker engine.
# NOTE: this image has not been built in ACLM's own CI: the development machines have no Docker
# engine. It follows the same steps as scripts/setup.sh, with ROS from the base image instead of
# the PyPI wheels. Build from the repository root:
#   docker build -f docker/Dockerfile -t aclm:jazzy .
#   docker run --rm -it --net=host aclm:jazzy ros2 run aclm_planner planner_node
FROM ros:jazzy-ros-base

ENV ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST \
    PIP_BREAK_SYSTEM_PACKAGES=1 \
    DEBIAN_FRONTEND=noninteractive

RUN apt-get update && apt-get install -y --no-install-recommends \
        python3-pip python3-numpy python3-yaml python3-jsonschema python3-matplotlib \
        python3-colcon-common-extensions ros-jazzy-visualization-msgs ros-jazzy-diagnostic-msgs \
    && rm -rf /var/lib/apt/lists/*

WORKDIR /opt/aclm
COPY requirements.txt constraints.txt ./
# The ROS packages come from apt in this image; the remaining pure-Python/binary wheels from PyPI.
RUN grep -v -E '^(ros-|colcon-|setuptools)' requirements.txt > /tmp/req.txt \
    && pip3 install --no-cache-dir -r /tmp/req.txt -c constraints.txt || \
       pip3 install --no-cache-dir -r /tmp/req.txt

COPY aclm_msgs_json aclm_msgs_json
COPY aclm_airspace aclm_airspace
COPY aclm_planner aclm_planner
COPY launch_scripts launch_scripts
RUN mkdir -p ros2_ws/src && cd ros2_ws/src \
    && ln -s ../../aclm_msgs_json . && ln -s ../../aclm_airspace . && ln -s ../../aclm_planner . \
    && cd .. && . /opt/ros/jazzy/setup.sh && colcon build --symlink-install

RUN echo 'source /opt/ros/jazzy/setup.bash && source /opt/aclm/ros2_ws/install/setup.bash' >> /etc/bash.bashrc
SHELL ["/bin/bash", "-c"]
ENTRYPOINT ["/bin/bash", "-c", "source /opt/ros/jazzy/setup.bash && source /opt/aclm/ros2_ws/install/setup.bash && exec \"$@\"", "--"]
CMD ["ros2", "launch", "/opt/aclm/launch_scripts/aclm.launch.py"]
