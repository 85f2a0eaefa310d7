<?xml version="1.0"?>
<!-- Makes `package://catchthrow_models/...` URLs resolvable in Drake; register it
     with catchthrow.models.register_package(parser.package_map()). -->
<package format="2">
  <name>catchthrow_models</name>
  <version>0.1.0</version>
  <description>
    Offline, primitive-geometry robot models for catchthrow: KUKA LBR iiwa 14 R820
    (built from the MDH table in catchthrow/kinematics.py), Schunk WSG 50 gripper,
    and a tennis ball.
  </description>
  <maintainer email="catchthrow@example.com">catchthrow developers</maintainer>
  <license>BSD-3-Clause</license>
</package>
