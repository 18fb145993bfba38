"""ArduPilot SITL harness (ROS-free): a real autopilot for MAVLink tests and benchmarks.

Modules:
``private_net`` (where the shared tools are, whether we are inside a loopback-only network
namespace, running a command in one) and ``ardupilot`` (the ArduPlane SITL process as a
context manager, plus deadline-bounded flight steps: ready, parameters, take-off to a loiter,
engine failure), ``px4`` (PX4 SITL with its SIH airplane as a context manager, for protocol
tests; ``docs/vehicle/dialects.md``). Measured behaviour of the SITL plane: ``docs/vehicle/arduplane_sitl.md``.
"""
