<?xml version="1.0"?>
<!-- Makes `package://catchthrow_models/...` URLs resolvable in Drake; register it
     with catchthrow.robot.models.register_package(parser.package_map()). -->
<package format="2">
  <name>catchthrow_models</name>
  <version>0.1.0</version>
  <description>
    Offline, primitive-geometry robot models for catchthrow: KUKA LBR iiwa 14 R820
    (built from the MDH table in catchthrow/robot/kinematics.py) and Schunk WSG 50
    gripper. (The ball is generated from the scenario: catchthrow/robot/models/ball.py.)
  </description>
  <maintainer email="catchthrow@example.com">catchthrow developers</maintainer>
  <license>BSD-3-Clause</license>
</package>
