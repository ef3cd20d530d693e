<?xml version="1.0"?>
<package format="2">
  <name>nicol_description</name>
  <version>0.1.0</version>
  <description>NICOL robot (right 8-DOF arm, fixed left arm and head, frame and table plate)
    with primitive collision geometry, written for nicol_drake.</description>
  <maintainer email="nicol-drake@example.org">nicol_drake</maintainer>
  <license>BSD-3-Clause</license>
</package>
