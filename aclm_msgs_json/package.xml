<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypelocation="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>aclm_msgs_json</name>
  <version>0.1.0</version>
  <description>JSON message contract of the ACLM suite: schemas, encode/decode with validation, error codes.</description>
  <maintainer email="aclm-dev@example.org">ACLM developers</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>ament_python</buildtool_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>python3-jsonschema</exec_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
