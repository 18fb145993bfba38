<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypelocation="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>aclm_planner</name>
  <version>0.1.0</version>
  <description>Contingency landing planner of ACLM: glide model, landing-site selection, gradient-guided search, Dubins baseline, validator, nodes and MAVLink bridge.</description>
  <maintainer email="aclm-dev@example.org">ACLM developers</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>ament_python</buildtool_depend>
  <exec_depend>aclm_msgs_json</exec_depend>
  <exec_depend>aclm_airspace</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>lifecycle_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-pyproj</exec_depend>
  <exec_depend>python3-aiohttp</exec_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
